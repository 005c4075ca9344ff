#!/usr/bin/env python3
"""Rebuilds a results table from libFuzzer fork-mode logs: summarize.py logs/*.log
(prints TSV: target, seconds, executions, exec_per_s, corpus_in_status, crashes, ooms, timeouts).
Findings are counted from the 'oom/timeout/crash' of the last status line plus the artifacts
the last job saved after it (lines 'artifact_prefix=...; Test unit written to ...')."""
import os, re, sys

print("target\tseconds\texecutions\texec_per_s\tcorpus_status\tcrashes\tooms\ttimeouts")
for path in sys.argv[1:]:
    t = os.path.basename(path)[:-4]
    text = open(path, errors="replace").read()
    st = re.findall(r"^#(\d+): cov: \d+ ft: \d+ corp: (\d+) exec/s: \d+ oom/timeout/crash: (\d+)/(\d+)/(\d+) time: (\d+)s", text, re.M)
    if not st:
        continue
    execs, corp, oom, to, cr, secs = map(int, st[-1])
    written = re.findall(r"Test unit written to \S*/(crash|oom|timeout|leak)-", text)
    cr2 = sum(1 for w in written if w in ("crash", "leak")); oom2 = written.count("oom"); to2 = written.count("timeout")
    m = re.search(r"INFO: exiting: \d+ time: (\d+)s", text)
    secs = int(m.group(1)) if m else secs
    print(f"{t}\t{secs}\t{execs}\t{execs // max(secs, 1)}\t{corp}\t{max(cr, cr2)}\t{max(oom, oom2)}\t{max(to, to2)}")
