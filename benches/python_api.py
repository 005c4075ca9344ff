"""fogbench's Python package against the numpy code researchers run today, in one process on
the same arrays (issue: fog ≤ 1/4 of the numpy time, metrics ≤ 1/5):

  fog      fogbench.fog on a KITTI 2015 pair (8-bit, homogeneous, the first author's
           protocol) against synth_numpy.fog_views, the first author's numpy rendering;
  metrics  fogbench.metrics.evaluate(protocol="kitti2015") on one frame against the numpy
           reference of tests/reference/metrics.py (the same devkit definitions).

Prints medians over REPS and the ratios. Threads: fogbench's pool (all cores unless
RAYON_NUM_THREADS says otherwise); numpy as installed.

usage: python benches/python_api.py [REPS]"""
import os
import sys
import time

# numpy's BLAS threads spin after each call and take cores from both sides; neither fog uses BLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

import fogbench  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(REPO, "tests", "reference"))
import metrics as reference  # noqa: E402
from synth_numpy import fog_views  # noqa: E402


def median_s(fn, reps):
    fn()  # warm-up: page faults, the thread pool
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main():
    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    s = fogbench.datasets.open(os.path.join(REPO, "datasets", "samples", "kitti2015"))[0]
    left, right, disp = s["left"], s["right"], s["disp_left"]
    c = s["calibration"]
    f, b, beta, a = c["focal"], c["baseline"], 0.05, 0.9
    disp0 = np.where(np.isfinite(disp), disp, 0).astype(np.float32)  # numpy users' KITTI map

    ours = median_s(lambda: fogbench.fog(left, right, disp0, disp0, focal=f, baseline=b,
                                         beta=beta, airlight=a), reps)
    theirs = median_s(lambda: fog_views([(left, disp0), (right, disp0)], f, b, beta, a), reps)
    got = fogbench.fog(left, right, disp0, disp0, focal=f, baseline=b, beta=beta, airlight=a)
    want = fog_views([(left, disp0), (right, disp0)], f, b, beta, a)
    diff = max(int(np.abs(g.astype(int) - w.astype(int)).max()) for g, w in zip(got, want))

    h, w = disp.shape
    y, x = np.mgrid[0:h, 0:w]
    fill = np.where(np.isfinite(disp), disp, np.nanmedian(disp))
    pred = (fill * (1 + 0.05 * np.sin(x / 7.0)) + 2.0 * np.cos(y / 11.0)).astype(np.float32)
    m_ours = median_s(lambda: fogbench.metrics.evaluate(pred, disp, protocol="kitti2015"), reps)
    m_theirs = median_s(lambda: reference.score("kitti2015", pred, disp, {}), reps)
    d1_ours = fogbench.metrics.evaluate(pred, disp, protocol="kitti2015")["d1"]
    d1_ref = float(reference.score("kitti2015", pred, disp, {})["d1"])

    print(f"pair {w}x{h}, {reps} repetitions, medians")
    print(f"fog      fogbench.fog {ours * 1e3:8.2f} ms   numpy {theirs * 1e3:8.2f} ms   "
          f"ratio {ours / theirs:.3f}   (max pixel difference {diff})")
    print(f"metrics  evaluate     {m_ours * 1e3:8.2f} ms   numpy {m_theirs * 1e3:8.2f} ms   "
          f"ratio {m_ours / m_theirs:.3f}   (D1 {d1_ours:.6f} vs {d1_ref:.6f})")


if __name__ == "__main__":
    main()
