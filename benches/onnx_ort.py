"""onnxruntime on one stereo pair, as `onnx:` feeds it: RGB 0-255, replicate padding to a
multiple of 32 split evenly (extra pixel right/bottom), [1, 3, H, W] float32.

Prints the median of REPS timed runs after one warm-up (session creation not counted) and,
with a PFM of fogbench's own prediction, the largest and mean difference from it.

    python benches/onnx_ort.py MODEL.onnx LEFT RIGHT REPS [OWN.pfm]
"""

import statistics
import sys
import time

import numpy as np
import onnxruntime as ort

import fogbench.io as fio


def padded(path):
    a = np.asarray(fio.read_image(path), dtype=np.float32)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    h, w = a.shape[:2]
    ph, pw = (-h) % 32, (-w) % 32
    top, left = ph // 2, pw // 2
    a = np.pad(a, ((top, ph - top), (left, pw - left), (0, 0)), mode="edge")
    return a.transpose(2, 0, 1)[None].copy(), (top, left, h, w)


def read_pfm(path):
    with open(path, "rb") as f:
        f.readline()
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        d = np.fromfile(f, "<f4" if scale < 0 else ">f4").reshape(h, w)
    return d[::-1]


def main():
    model, left, right, reps = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    l, (top, lft, h, w) = padded(left)
    r, _ = padded(right)
    session = ort.InferenceSession(model, providers=["CPUExecutionProvider"])
    feed = {"left": l, "right": r}
    out = session.run(None, feed)[0]
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        out = session.run(None, feed)[0]
        times.append(time.perf_counter() - t)
    print(f"onnxruntime {ort.__version__}: median {statistics.median(times):.3f} s over {reps} runs")
    if len(sys.argv) > 5:
        d = np.abs(out[0, 0, top : top + h, lft : lft + w] - read_pfm(sys.argv[5]))
        print(f"onnxruntime vs fogbench: max {d.max():.3e} px, mean {d.mean():.3e} px")


if __name__ == "__main__":
    main()
