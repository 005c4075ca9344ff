#!/usr/bin/env bash
# fit-fog throughput at KITTI size: 40 FlyingShapes frames of 1242×375 fogged with known β and
# A, then `fogbench fit-fog` with the clean images and without, 3 runs each; prints the median
# frames per second (whole process: decoding, depth, fit, manifest). Usage:
#   benches/fit_fog.sh [THREADS]
set -euo pipefail
cd "$(dirname "$0")/.."
threads=${1:-2}
bin=${FOGBENCH:-target/release/fogbench}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" generate flyingshapes --out "$work/clean" --count 40 --size 1242x375 --seed 77 >/dev/null
"$bin" synth --root "$work/clean" --out "$work/fog" --beta 0.03 --airlight 0.9 >/dev/null
# The fogged views over the clean scenes' ground truth, for the fit without the clean image.
cp -r "$work/clean" "$work/fog-gt"
cp -r "$work/fog/RGB_cleanpass/." "$work/fog-gt/RGB_cleanpass/"
median() { sort -g | sed -n 2p; }
run() {
  for _ in 1 2 3; do
    s=$(date +%s.%N)
    "$bin" --threads "$threads" fit-fog "$@" --out "$work/fit" >/dev/null
    e=$(date +%s.%N)
    echo "40 / ($e - $s)" | bc -l
  done | median
}
printf 'with the clean images: %.1f frames/s\n' "$(run --root "$work/fog" --clean-root "$work/clean")"
printf 'foggy image only:      %.1f frames/s\n' "$(run --root "$work/fog-gt")"
