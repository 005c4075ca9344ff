#!/bin/bash
# fogbench past one machine: a sharded run as a Slurm job array, and the merge step as a job
# that starts only once every shard has succeeded (docs/benchmark.md, "Sharding a run over a
# cluster"). Run it from the folder the paths are relative to (the repository root), on a
# shared file system that every node mounts at the same path.
#
#   benchmarks/slurm/run-arrays.sh bench CONFIG CACHE OUT
#       SHARDS tasks of `fogbench bench CONFIG --cache CACHE --shard I/SHARDS`, then
#       `fogbench bench CONFIG --cache CACHE --out OUT`, which finds every prediction in the
#       cache and only scores.
#   benchmarks/slurm/run-arrays.sh synth ROOT OUT [SYNTH FLAGS…]
#       SHARDS tasks of `fogbench synth --root ROOT --out OUT FLAGS… --shard I/SHARDS`, then
#       the same without --shard, which merges the shards' journals into fog_manifest.csv
#       (and refogs any sample a shard's manifest write missed).
#
# Environment: SHARDS (16), CPUS per task (8), TIME per task (04:00:00), FOGBENCH (the binary,
# fogbench), LOGS (the jobs' output folder, slurm-logs), SBATCH_ARGS (more sbatch options,
# e.g. "--partition=long --account=me"), DEPENDENCY (a job the array waits for, afterok).
# Prints the array's job id and the merge's on one line. A task killed mid-run (preempted,
# `scontrol requeue`, a node lost) is requeued and redone: shards write whole cache entries
# only, so the merge is the same as one process's.
set -euo pipefail
usage() {
    sed -n '2,24p' "$0" >&2
    exit 2
}
[ $# -ge 1 ] || usage
shards=${SHARDS:-16}
cpus=${CPUS:-8}
limit=${TIME:-04:00:00}
fogbench=${FOGBENCH:-fogbench}
logs=${LOGS:-slurm-logs}
what=$1
shift
# Words quoted for the job's shell.
quote() {
    local w out=""
    for w in "$@"; do
        out+="'${w//\'/\'\\\'\'}' "
    done
    printf '%s' "${out% }"
}
case $what in
bench)
    [ $# -eq 3 ] || usage
    config=$1 cache=$2 out=$3
    shard=$(quote "$fogbench" --threads "$cpus" bench "$config" --cache "$cache")
    merge=$(quote "$fogbench" --threads "$cpus" bench "$config" --cache "$cache" --out "$out")
    ;;
synth)
    [ $# -ge 2 ] || usage
    root=$1 out=$2
    shift 2
    shard=$(quote "$fogbench" synth --jobs "$cpus" --root "$root" --out "$out" "$@")
    merge=$shard
    ;;
*) usage ;;
esac
mkdir -p "$logs"
# shellcheck disable=SC2086 # SBATCH_ARGS is a list of options
array=$(sbatch --parsable --job-name="fogbench-$what" --array="1-$shards" \
    --cpus-per-task="$cpus" --time="$limit" --requeue --open-mode=append \
    --output="$logs/%x-%A_%a.out" ${DEPENDENCY:+--dependency=afterok:$DEPENDENCY} \
    ${SBATCH_ARGS:-} --wrap="$shard --shard \${SLURM_ARRAY_TASK_ID}/$shards")
array=${array%%;*}
# shellcheck disable=SC2086
merged=$(sbatch --parsable --job-name="fogbench-$what-merge" --dependency="afterok:$array" \
    --kill-on-invalid-dep=yes --cpus-per-task="$cpus" --time="$limit" \
    --output="$logs/%x-%j.out" ${SBATCH_ARGS:-} --wrap="$merge")
echo "$array ${merged%%;*}"
