#!/usr/bin/env bash
# Runs every fuzz target one after the other (one libFuzzer worker, one core) and writes
# results.tsv: target, seconds, executions, exec/s, corpus files, findings.
#
#   fuzz/campaign.sh                 # build, then the whole campaign (~2 h)
#   fuzz/campaign.sh pfm npy:300     # only these targets (npy for 300 s)
#   NO_BUILD=1 fuzz/campaign.sh ...  # use the binaries already built
#   SECONDS_OVERRIDE=60 fuzz/campaign.sh ...   # every target for 60 s (smoke run)
#
# Limits: -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 (see README.md).
# Fork mode with one worker (-fork=1 -ignore_crashes/-ooms/-timeouts) keeps a target fuzzing
# after a finding; each finding is saved under artifacts/<target>/.
set -u
cd "$(dirname "$0")"
FUZZ_DIR=$(pwd)
TRIPLE=x86_64-unknown-linux-gnu
BIN=target/$TRIPLE/release
RESULTS=${RESULTS:-$FUZZ_DIR/results.tsv}
LOGS=${LOGS:-$FUZZ_DIR/logs}
mkdir -p "$LOGS"

# target:seconds, in campaign order (burn-free targets first).
PLAN="pfm:600 disparity_png:900 npy:600 exr:600 image:600 calib:600 manifest:600
      pth:900 cfd:600 train_config:600 bench_config:600"
BURN_TARGETS=" pth cfd train_config bench_config "

# Arguments pick targets, optionally with their own duration: `pfm npy:300`.
want=""
declare -A ARG_SECS=()
for a in "$@"; do
    want+=" ${a%%:*} "
    [[ "$a" == *:* ]] && ARG_SECS[${a%%:*}]=${a##*:}
done

if [ -z "${NO_BUILD:-}" ]; then
    CARGO_BUILD_JOBS=1 cargo +nightly fuzz build || exit 1
    CARGO_BUILD_JOBS=1 cargo +nightly fuzz build --features burn || exit 1
fi

[ -f "$RESULTS" ] || printf 'target\tseconds\texecutions\texec_per_s\tcorpus_files\tcrashes\tooms\ttimeouts\tbuilt\n' > "$RESULTS"

for entry in $PLAN; do
    t=${entry%%:*}
    secs=${SECONDS_OVERRIDE:-${ARG_SECS[${entry%%:*}]:-${entry##*:}}}
    if [ -n "$want" ] && [[ "$want" != *" $t "* ]]; then continue; fi
    if [ ! -x "$BIN/$t" ]; then
        echo "== $t: not built, skipped" >&2
        continue
    fi
    mkdir -p "corpus/$t" "artifacts/$t"
    seeds=()
    [ -d "seeds/$t" ] && seeds=("seeds/$t")
    log="$LOGS/$t.log"
    # Run a copy, so that a rebuild during the run (the library changing under a campaign)
    # does not swap the binary between fork-mode jobs; the log records which build ran.
    snap=/dev/shm/fogbench-fuzzbin/$t
    mkdir -p "${snap%/*}" && cp "$BIN/$t" "$snap"
    built=$(date -u -r "$BIN/$t" +%FT%TZ)
    echo "== $t for ${secs}s ($(date -u +%H:%M:%S)), log $log" >&2
    stamp=$(mktemp); start=$(date +%s)
    echo "binary: $BIN/$t built $built sha256 $(sha256sum "$snap" | cut -c1-16)" > "$log"
    "$snap" "corpus/$t" "${seeds[@]}" \
        -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
        -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 \
        -max_total_time="$secs" -print_final_stats=1 \
        -artifact_prefix="artifacts/$t/" >> "$log" 2>&1
    rc=$?
    ran=$(( $(date +%s) - start ))
    # The fork-mode status lines: "#N: cov: C ft: F corp: K exec/s: E oom/timeout/crash: a/b/c time: T ..."
    last=$(grep -E '^#[0-9]+: cov:' "$log" | tail -1)
    execs=$(sed -nE 's/^#([0-9]+):.*/\1/p' <<<"$last")
    ftime=$(sed -nE 's/.* time: ([0-9]+)s.*/\1/p' <<<"$last")
    # libFuzzer's exec/s in these lines is the last job's; this is the run's average.
    eps=$([ -n "$execs" ] && [ "${ftime:-0}" -gt 0 ] && echo $(( execs / ftime )))
    # Findings: the artifacts this run wrote (the status lines miss one in the last job;
    # ASan's own out-of-memory reports are saved as crash-*).
    count() { find "artifacts/$t" -name "$1-*" -newer "$stamp" | wc -l; }
    crashes=$(count crash); ooms=$(count oom); touts=$(count timeout)
    rm -f "$stamp" "$snap"
    corpus=$(find "corpus/$t" -type f | wc -l)
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$t" "$ran" "${execs:-?}" "${eps:-?}" "$corpus" \
        "${crashes:-?}" "${ooms:-?}" "${touts:-?}" "$built" >> "$RESULTS"
    # Scratch folders of the finished fork-mode jobs (one per process; see src/lib.rs).
    for d in /dev/shm/fogbench-fuzz-*; do
        [ -d "$d" ] && ! kill -0 "${d##*-}" 2>/dev/null && rm -rf "$d"
    done
    echo "   rc=$rc ran=${ran}s execs=${execs:-?} exec/s=${eps:-?} corpus=$corpus crash/oom/timeout=${crashes:-?}/${ooms:-?}/${touts:-?}" >&2
done
