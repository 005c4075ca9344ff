#!/usr/bin/env bash
# The CPU convolution of the networks against burn's and against PyTorch, in one script so the
# ratios come from one sitting: speed cfdnet with Winograd F(2×2,3×3) (the default, inference
# and training) and with burn's conv2d, speed net (RAFT-Stereo at the paper's sizes) with the
# default, and with a checkout of zhilin007/FFA-Net speed dehaze (FFA-Net) both ways, each next
# to the official PyTorch code.
# Usage: benches/cpu_conv.sh RAFT_STEREO_CHECKOUT PYTHON_WITH_TORCH [FFA_NET_CHECKOUT]
set -euo pipefail
cd "$(dirname "$0")/.."
raft=${1:?a checkout of princeton-vl/RAFT-Stereo}
py=${2:?a python with torch, scipy, opt_einsum, pillow}
ffa=${3:-}
fb=target/release/fogbench
weights=crates/cfdnet/tests/fixtures/raft-stereo/raftstereo-random.pth
presets=cfdnet,realtime,raft-stereo
echo "## speed cfdnet, --cpu-conv winograd-f2 (default), with PyTorch"
"$fb" --threads 2 speed cfdnet --preset "$presets" --pytorch "$raft" --python "$py"
echo "## speed cfdnet, --cpu-conv burn"
"$fb" --threads 2 --cpu-conv burn speed cfdnet --preset "$presets"
echo "## speed net, --cpu-conv winograd-f2 (default), with PyTorch"
"$fb" --threads 2 speed net --model "raft-stereo:$weights,iters={iters}" --iters 12,32 \
    --reps 2 --pytorch "$raft" --python "$py"
if [ -n "$ffa" ]; then
    for conv in winograd-f2 burn; do
        echo "## speed dehaze, --cpu-conv $conv, with PyTorch"
        "$fb" --threads 2 --cpu-conv "$conv" speed dehaze --preset ffa-net --size 64x64 \
            --pytorch "$py" --ffa-dir "$ffa"
        "$fb" --threads 2 --cpu-conv "$conv" speed dehaze --preset ffa-net --blocks 2 \
            --size 128x128 --pytorch "$py" --ffa-dir "$ffa"
    done
fi
