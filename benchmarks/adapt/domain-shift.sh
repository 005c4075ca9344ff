#!/usr/bin/env bash
# Issue 35's domain-shift check on FlyingShapes: the shipped student (trained on floating
# shapes with procedural textures) adapted without labels on street and room scenes, against
# the same student fine-tuned with their labels (benchmarks/adapt/domain-shift-supervised.toml:
# same start, steps, crop, batch and rate), both scored on held-out street and room scenes.
# Run from the repository root; prints EPE and bad-3 of the three.
#   bash benchmarks/adapt/domain-shift.sh [fogbench binary] [steps, default 200]
set -euo pipefail
fogbench="${1:-target/release/fogbench}"
steps="${2:-200}"
out=results/adapt/shift
mkdir -p "$out"
gen() {
    [ -d "$out/$1" ] || "$fogbench" generate flyingshapes --out "$out/$1" --count "$2" \
        --size 320x192 --kinds street,indoor --seed "$3" >/dev/null
}
gen train 8 91
gen test 6 92
[ -f "$out/adapted/model.cfd" ] || "$fogbench" adapt --model cfdnet --root "$out/train" \
    --out "$out/adapted" --steps "$steps" --overwrite
[ -f "$out/supervised/model.cfd" ] || "$fogbench" train \
    --config benchmarks/adapt/domain-shift-supervised.toml --out "$out/supervised" \
    --set "steps=$steps" --overwrite
for m in source adapted supervised; do
    case $m in
        source) spec=cfdnet ;;
        *) spec="cfdnet:$out/$m/model.cfd" ;;
    esac
    rm -rf "$out/pred-$m"
    "$fogbench" predict --model "$spec" --root "$out/test" --out "$out/pred-$m" >/dev/null
    echo "$m: $("$fogbench" eval --pred "$out/pred-$m" --gt "$out/test/disparity/left" \
        --protocol sceneflow | tail -1)"
done
