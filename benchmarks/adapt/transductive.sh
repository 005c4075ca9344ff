#!/usr/bin/env bash
# Issue 35's transductive protocol on the real samples (datasets/samples/): the shipped student
# adapted on each sample's images with their ground truth withheld, then each benchmark scored
# with it. Run from the repository root; results/adapt/DATASET/ holds the adapted weights and
# their log, results/adapt/bench-DATASET/ the tables. Adaptation at half size (augment.scale
# = 2^-1), as the student is run (scale=0.5).
#   bash benchmarks/adapt/transductive.sh [fogbench binary]
set -euo pipefail
fogbench="${1:-target/release/fogbench}"
for ds in kitti2015 kitti2012 middlebury2014; do
    out="results/adapt/$ds"
    if [ ! -f "$out/model.cfd" ]; then
        resume=()
        [ -f "$out/checkpoint.cfd" ] && resume=(--resume)
        "$fogbench" adapt --model cfdnet --root "datasets/samples/$ds" --out "$out" \
            --set 'augment.scale=[-1.0, -1.0]' "${resume[@]}"
    fi
    "$fogbench" bench "benchmarks/adapt/transductive-$ds.toml" --out "results/adapt/bench-$ds"
done
