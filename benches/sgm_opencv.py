"""OpenCV StereoSGBM on a grey stereo pair, timed: writes the disparity (PFM, +inf invalid)
and prints the median seconds of `compute` over REPS runs, the process's peak memory and how
much of it `compute` added (MB).

usage: sgm_opencv.py LEFT RIGHT NUM_DISP MODE(sgbm|3way|hh) REPS OUT.pfm"""
import resource
import sys
import time
import cv2
import numpy as np

left, right, nd, mode, reps, out = sys.argv[1:7]
nd, reps = int(nd), int(reps)
nd = max(16, (nd // 16) * 16)  # OpenCV needs a multiple of 16
L = cv2.imread(left, cv2.IMREAD_GRAYSCALE)
R = cv2.imread(right, cv2.IMREAD_GRAYSCALE)
bs = 5
modes = {"sgbm": cv2.STEREO_SGBM_MODE_SGBM, "3way": cv2.STEREO_SGBM_MODE_SGBM_3WAY, "hh": cv2.STEREO_SGBM_MODE_HH}
sgbm = cv2.StereoSGBM_create(minDisparity=0, numDisparities=nd, blockSize=bs, P1=8 * bs * bs, P2=32 * bs * bs,
                             disp12MaxDiff=1, uniquenessRatio=10, speckleWindowSize=100, speckleRange=2,
                             mode=modes[mode])
def rss_mb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


before = rss_mb()
times = []
for _ in range(reps):
    t = time.perf_counter()
    d = sgbm.compute(L, R)
    times.append(time.perf_counter() - t)
d = d.astype(np.float32) / 16.0
d[d < 0] = np.inf
h, w = d.shape
with open(out, "wb") as f:
    f.write(f"Pf\n{w} {h}\n-1.0\n".encode())
    np.flipud(d).astype("<f4").tofile(f)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(f"median={np.median(times):.6f} threads={cv2.getNumThreads()} peak_mb={peak:.1f} work_mb={peak - before:.1f}")
