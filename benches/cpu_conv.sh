#!/usr/bin/env bash
# The CPU convolution of the networks against burn's and against PyTorch, in one script so the
# ratios come from one sitting: bench-cfdnet with Winograd F(2×2,3×3) (the default) and with
# burn's conv2d, then bench-net (RAFT-Stereo at the paper's sizes) with the default, both next
# to the official PyTorch code. Usage: benches/cpu_conv.sh RAFT_STEREO_CHECKOUT PYTHON_WITH_TORCH
set -euo pipefail
cd "$(dirname "$0")/.."
raft=${1:?a checkout of princeton-vl/RAFT-Stereo}
py=${2:?a python with torch, scipy, opt_einsum, pillow}
fb=target/release/fogbench
weights=crates/cfdnet/tests/fixtures/raft-stereo/raftstereo-random.pth
presets=cfdnet,realtime,raft-stereo
echo "## bench-cfdnet, --cpu-conv winograd-f2 (default), with PyTorch"
"$fb" --threads 2 bench-cfdnet --preset "$presets" --pytorch "$raft" --python "$py"
echo "## bench-cfdnet, --cpu-conv burn"
"$fb" --threads 2 --cpu-conv burn bench-cfdnet --preset "$presets"
echo "## bench-net, --cpu-conv winograd-f2 (default), with PyTorch"
"$fb" --threads 2 bench-net --model "raft-stereo:$weights,iters={iters}" --iters 12,32 \
    --reps 2 --pytorch "$raft" --python "$py"
