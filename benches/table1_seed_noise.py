"""Seed-noise analysis of Table I: pooled within-row deviation of the multi-seed rows and a t test of every row against the best (and against Student+Dist+Cont). Usage: python3 benches/table1_seed_noise.py results/table1-small/table.csv"""
import csv, math, sys, statistics as st
from collections import defaultdict
path = sys.argv[1]
vals = defaultdict(list)  # (row, condition, metric) -> values over seeds
for r in csv.DictReader(open(path)):
    if r["table"] != "main" or r["status"] != "ok":
        continue
    row = r["method"].split(" · ")[0]
    vals[(row, r["condition"], r["metric"])].append(float(r["value"]))
rows = ["Student-C", "Student-F", "Student-Mix", "Teacher*", "Student+Dist", "Student+Cont", "Student+Dist+Cont"]
mixed = ["Student-Mix", "Student+Dist", "Student+Cont", "Student+Dist+Cont"]
cells = [("clean", "epe"), ("clean", "p1"), ("foggy", "epe"), ("foggy", "p1")]
T95 = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26, 10: 2.23}
for c, m in cells:
    # Pooled within-row standard deviation of the multi-seed rows.
    ss = sum(sum((v - st.mean(vals[(r, c, m)])) ** 2 for v in vals[(r, c, m)]) for r in mixed)
    df = sum(len(vals[(r, c, m)]) - 1 for r in mixed)
    sd = math.sqrt(ss / df) if df else float("nan")
    scale = 100 if m == "p1" else 1
    means = {r: st.mean(vals[(r, c, m)]) for r in rows if vals[(r, c, m)]}
    order = sorted(means, key=means.get)
    print(f"\n{c} {m}: pooled seed sd {sd*scale:.3f} (df {df}); order: " +
          ", ".join(f"{r} {means[r]*scale:.3f}" for r in order))
    best = order[0]
    for r in order[1:]:
        n1, n2 = len(vals[(best, c, m)]), len(vals[(r, c, m)])
        se = sd * math.sqrt(1 / n1 + 1 / n2)
        t = (means[r] - means[best]) / se
        print(f"  {best} vs {r}: diff {(means[r]-means[best])*scale:.3f}, t {t:.2f}, "
              f"{'beyond' if t > T95[df] else 'within'} seed noise (t95 {T95[df]})")
    for pair in [("Student+Dist+Cont", r) for r in rows if r != "Student+Dist+Cont"]:
        a, b = pair
        if a == best:
            continue
        n1, n2 = len(vals[(a, c, m)]), len(vals[(b, c, m)])
        t = (means[b] - means[a]) / (sd * math.sqrt(1 / n1 + 1 / n2))
        print(f"  DistCont vs {b}: diff {(means[b]-means[a])*scale:.3f}, t {t:.2f}")
