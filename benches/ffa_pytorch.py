#!/usr/bin/env python3
"""Times the official FFA-Net (PyTorch, CPU), for `fogbench speed dehaze --pytorch`.

The network is imported unchanged from a checkout of zhilin007/FFA-Net (--ffa-dir,
net/models/FFA.py); it is not part of fogbench. Random initialisation under
torch.manual_seed(0), a random input in [0, 1]. Inference: forward under no_grad. A training
step: forward in train mode, L1 against a random target, backward and an AdamW update. Prints
one JSON line: median and every timed run (s) after one warm-up, peak resident memory
(ru_maxrss, the same measure as fogbench's VmHWM).
"""
import argparse
import json
import resource
import sys
import time


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--ffa-dir", required=True)
    p.add_argument("--blocks", type=int, default=19)
    p.add_argument("--size", default="256x256", help="HxW")
    p.add_argument("--batch", type=int, default=1)
    p.add_argument("--mode", default="inference", choices=["inference", "train-step"])
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args()
    sys.path.insert(0, a.ffa_dir + "/net/models")
    import torch
    from FFA import FFA

    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    h, w = (int(v) for v in a.size.split("x"))
    net = FFA(gps=3, blocks=a.blocks)
    x = torch.rand(a.batch, 3, h, w)
    times = []
    if a.mode == "inference":
        net.eval()
        with torch.no_grad():
            for i in range(a.reps + 1):
                t = time.perf_counter()
                net(x)
                if i:
                    times.append(time.perf_counter() - t)
    else:
        net.train()
        y = torch.rand(a.batch, 3, h, w)
        opt = torch.optim.AdamW(net.parameters(), lr=1e-4)
        for i in range(a.reps + 1):
            t = time.perf_counter()
            opt.zero_grad()
            loss = (net(x) - y).abs().mean()
            loss.item()
            loss.backward()
            opt.step()
            if i:
                times.append(time.perf_counter() - t)
    times.sort()
    print(json.dumps({
        "median_s": times[len(times) // 2],
        "times_s": times,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "padded": [h, w],
    }))


if __name__ == "__main__":
    main()
