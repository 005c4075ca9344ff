#!/usr/bin/env bash
# Reproduces one artifact and prints the error and the stack frames inside this workspace:
#   tools/triage.sh <target> <artifact>            # reproduce, print top frames
#   MINIMIZE=1 tools/triage.sh <target> <artifact> # also minimise into regressions/<target>/
set -u
cd "$(dirname "$0")/.."
t=$1; a=$2
bin=target/x86_64-unknown-linux-gnu/release/$t
limits=(-rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10)
out=$(ASAN_OPTIONS=detect_odr_violation=0 timeout 120 "$bin" "${limits[@]}" "$a" 2>&1)
echo "$out" | grep -E "ERROR: |panicked at|^thread|ALARM|out-of-memory|malloc\(|timeout after|SUMMARY" | head -5
echo "$out" | grep -A1 "panicked at" | sed -n 2p
# The first frame outside std / the sanitizer runtime (a dependency or the workspace) ...
echo "$out" | grep -E "^ *#[0-9]+ 0x" | grep -vE "/rustc/|compiler-rt|libc|/library/" | head -1 \
    | sed -E 's/^ *#([0-9]+) 0x[0-9a-f]+ in /  first non-std: #\1 /; s/<[^ ]*>//g' | cut -c1-300
# ... and the workspace frames.
echo "$out" | grep -E "#[0-9]+ .* (/work/main/crates|/work/main/src)" | head -8 \
    | sed -E 's/^ *#([0-9]+) 0x[0-9a-f]+ in /  #\1 /; s/<[^ ]*>//g'
if [ -n "${MINIMIZE:-}" ]; then
    mkdir -p "regressions/$t"
    name=$(basename "$a")
    ASAN_OPTIONS=detect_odr_violation=0 "$bin" "${limits[@]}" -minimize_crash=1 \
        -max_total_time="${MIN_SECONDS:-60}" -exact_artifact_path="regressions/$t/$name" "$a" \
        > "logs/minimize-$t-$name.log" 2>&1
    [ -f "regressions/$t/$name" ] || cp "$a" "regressions/$t/$name"
    echo "  reproducer: regressions/$t/$name ($(stat -c %s "regressions/$t/$name") bytes, from $(stat -c %s "$a"))"
fi
