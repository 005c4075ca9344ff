"""The per-image numpy + OpenCV script researchers run today, timed the same way as
`fogbench speed synth`: read a stereo pair and its disparities, fog both views with
T = exp(−β·f·B/d), write both as PNG. Prints median seconds per pair for each stage.

usage: synth_numpy.py LEFT RIGHT DISP_LEFT DISP_RIGHT|- FOCAL BASELINE REPS"""
import sys
import time
import numpy as np


def fog_views(views, f, b, beta, a):
    """The fog of the first author's loaders: T = exp(−β·f·B/d) per view, I = J·T + A(1 − T),
    8-bit in and out. `views` is [(image uint8 H×W×3, disparity float32 H×W), …]."""
    out = []
    for img, d in views:
        with np.errstate(divide="ignore"):
            z = np.where(d > 0, f * b / d, np.inf)
        t = np.exp(-beta * z).astype(np.float32)[:, :, None]
        j = img.astype(np.float32) / 255.0
        i = j * t + a * (1 - t)
        out.append(np.clip(np.round(i * 255), 0, 255).astype(np.uint8))
    return out


def read_disp(p):
    import cv2

    if p.endswith(".pfm"):
        with open(p, "rb") as f:
            f.readline()
            w, h = map(int, f.readline().split())
            s = float(f.readline())
            d = np.fromfile(f, "<f4" if s < 0 else ">f4").reshape(h, w)[::-1]
        return d
    return cv2.imread(p, cv2.IMREAD_UNCHANGED).astype(np.float32) / 256.0


def main():
    import cv2

    left, right, dl, dr, f, b, reps = sys.argv[1:8]
    f, b, reps = float(f), float(b), int(reps)
    beta, a = 0.05, 0.9
    times = {"decode": [], "fog": [], "encode": [], "total": []}
    for _ in range(reps):
        t0 = time.perf_counter()
        L = cv2.imread(left, cv2.IMREAD_COLOR)
        R = cv2.imread(right, cv2.IMREAD_COLOR)
        DL = read_disp(dl)
        DR = read_disp(dr) if dr != "-" else DL
        t1 = time.perf_counter()
        out = fog_views([(L, DL), (R, DR)], f, b, beta, a)
        t2 = time.perf_counter()
        cv2.imwrite("/tmp/_fb_l.png", out[0])
        cv2.imwrite("/tmp/_fb_r.png", out[1])
        t3 = time.perf_counter()
        for k, v in zip(["decode", "fog", "encode", "total"], [t1 - t0, t2 - t1, t3 - t2, t3 - t0]):
            times[k].append(v)
    print(" ".join(f"{k}={np.median(v):.6f}" for k, v in times.items()))


if __name__ == "__main__":
    main()
