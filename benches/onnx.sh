#!/usr/bin/env bash
# An exported network run three ways on the KITTI 2015 sample (1242×375, padded to 1248×384):
# fogbench's own inference, `onnx:` (tract) on the export, and onnxruntime on it; medians of
# REPS runs after a warm-up (tract's plan and onnxruntime's session are made in the warm-up),
# then the ratios. Needs onnxruntime and the fogbench Python package in PYTHON. Usage:
#   benches/onnx.sh [SPEC] [ITERS] [REPS] [PYTHON]
# SPEC (a network and its weights, no iters=) default: RAFT-Stereo's parity fixture (random
# weights, the official architecture); ITERS default 12. Run it on an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
spec=${1:-raft-stereo:../shared/fixtures/raft-stereo/raftstereo-random.pth}
iters=${2:-12}
reps=${3:-3}
python=${4:-python3}
bin=${FOGBENCH:-target/release/fogbench}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
k=datasets/samples/kitti2015/training
left=$k/image_2/000046_10.png
right=$k/image_3/000046_10.png
"$bin" export --model "$spec,iters=$iters" --out "$work/net.onnx"
time_model() {
  # One warm-up, then REPS timed predictions in one process (`speed net` times the model only).
  "$bin" speed net --model "$1" --pair "$left,$right" --iters "$iters" --reps "$reps"
}
echo "== fogbench ($spec)"
time_model "$spec,iters={iters}"
echo "== onnx: (tract) on the export"
time_model "onnx:$work/net.onnx"
"$bin" predict --model "$spec,iters=$iters" --left "$left" --right "$right" --out "$work/own.pfm" >/dev/null
echo "== onnxruntime on the export"
"$python" benches/onnx_ort.py "$work/net.onnx" "$left" "$right" "$reps" "$work/own.pfm"
