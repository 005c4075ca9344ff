#!/usr/bin/env python3
"""Times the official RAFT-Stereo (PyTorch, CPU), for `fogbench speed net` and
`fogbench speed cfdnet`.

The network code is imported from a checkout of princeton-vl/RAFT-Stereo (--raft-dir); it is
not part of fogbench. Inference follows its demo.py: a state dict in DataParallel format,
replicate padding to a multiple of 32, test_mode=True. A training step is forward in train
mode (every iteration's flow), the sequence loss with gamma 0.95 against a constant target,
backward and an AdamW update. Prints one JSON line: median and every timed run (s) after one
warm-up, peak resident memory (ru_maxrss, the same measure as fogbench's VmHWM).
"""
import argparse
import json
import resource
import sys
import time

CONFIGS = {
    # demo.py's argparse defaults.
    "raft-stereo": dict(shared_backbone=False, n_downsample=2, n_gru_layers=3, slow_fast_gru=False),
    # The README's realtime model.
    "realtime": dict(shared_backbone=True, n_downsample=3, n_gru_layers=2, slow_fast_gru=True),
    # fogbench's `cfdnet` preset without its feature converter (which this code has not).
    "cfdnet-backbone": dict(shared_backbone=False, n_downsample=2, n_gru_layers=2, slow_fast_gru=False),
}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--raft-dir", required=True)
    p.add_argument("--config", default="raft-stereo", choices=sorted(CONFIGS))
    p.add_argument("--weights", help="official .pth (default: random initialisation)")
    p.add_argument("--left")
    p.add_argument("--right")
    p.add_argument("--size", help="HxW of a synthetic pair instead of --left/--right")
    p.add_argument("--batch", type=int, default=1)
    p.add_argument("--mode", default="inference", choices=["inference", "train-step"])
    p.add_argument("--iters", type=int, default=12)
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", help="write the disparity (.npy, positive, unpadded)")
    a = p.parse_args()
    sys.path.insert(0, a.raft_dir)
    sys.path.insert(0, a.raft_dir + "/core")
    import numpy as np
    import torch

    from core.raft_stereo import RAFTStereo
    from core.utils.utils import InputPadder

    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    args = argparse.Namespace(hidden_dims=[128] * 3, corr_implementation="reg", corr_levels=4,
                              corr_radius=4, context_norm="batch", mixed_precision=False,
                              **CONFIGS[a.config])
    model = RAFTStereo(args)
    if a.weights:
        state = torch.load(a.weights, map_location="cpu")
        state = {k[len("module."):] if k.startswith("module.") else k: v for k, v in state.items()}
        model.load_state_dict(state)

    if a.size:
        h, w = (int(v) for v in a.size.lower().split("x"))
        y, x = torch.meshgrid(torch.arange(h).float(), torch.arange(w).float(), indexing="ij")
        def view(shift):
            v = 127.5 + 100.0 * torch.sin((x + shift) * 0.21) * torch.cos(y * 0.13)
            return v[None, None].expand(a.batch, 3, h, w).contiguous()
        i1, i2 = view(0.0), view(7.0)
    else:
        from PIL import Image
        def load(path):
            arr = np.array(Image.open(path).convert("RGB")).astype(np.uint8)
            return torch.from_numpy(arr).permute(2, 0, 1).float()[None]
        i1, i2 = load(a.left), load(a.right)
    padder = InputPadder(i1.shape, divis_by=32)
    i1, i2 = padder.pad(i1, i2)

    times = []
    flow = None
    if a.mode == "inference":
        model.eval()
        with torch.no_grad():
            for k in range(a.reps + 1):
                t = time.perf_counter()
                _, flow = model(i1, i2, iters=a.iters, test_mode=True)
                if k > 0:
                    times.append(time.perf_counter() - t)
    else:
        model.train()
        model.freeze_bn()
        opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
        target = torch.full((a.batch, 1, i1.shape[2], i1.shape[3]), -7.0)
        for k in range(a.reps + 1):
            t = time.perf_counter()
            preds = model(i1, i2, iters=a.iters)
            n = len(preds)
            loss = sum(0.95 ** (n - 1 - i) * (pr[:, :1] - target).abs().mean() for i, pr in enumerate(preds))
            opt.zero_grad()
            loss.backward()
            opt.step()
            if k > 0:
                times.append(time.perf_counter() - t)
    if a.out and flow is not None:
        np.save(a.out, (-padder.unpad(flow)[0, 0]).numpy().astype(np.float32))
    s = sorted(times)
    print(json.dumps({
        "median_s": s[len(s) // 2],
        "times_s": times,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "padded": [int(i1.shape[2]), int(i1.shape[3])],
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
    }))


if __name__ == "__main__":
    main()
