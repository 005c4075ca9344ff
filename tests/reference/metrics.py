"""Independent numpy implementations of fogbench's evaluation protocols, written from the
devkits' definitions (docs/metrics.md), to cross-check `fogbench eval` on real samples.

  metrics.py make-pred GT OUT.pfm            perturbed, partly invalid prediction from a GT map
  metrics.py score PROTOCOL PRED GT [k=v…]   JSON of the protocol's summary
      extra inputs: noc=FILE (KITTI disp_noc), mask=FILE (Middlebury mask0nocc.png),
      fb=F·B (depth protocols)
  metrics.py make-pixelaccurate ROOT PRED_DIR   a synthetic PixelAccurateDepth set
"""
import json
import os
import sys
import numpy as np
from pngio import read_png, read_pfm, write_pfm, write_png


def read_disp(p):
    if p.endswith(".pfm"):
        d = read_pfm(p).astype(np.float32)
        d[np.isinf(d)] = np.nan
        return d
    raw = read_png(p).astype(np.float32)
    return np.where(raw > 0, raw / 256.0, np.nan).astype(np.float32)


def kitti_ipol(d):
    """interpolateBackground of io_disp.h (invalid = NaN)."""
    d = d.copy()
    h, w = d.shape
    for v in range(h):
        row = d[v]
        valid = np.isfinite(row)
        u = 0
        while u < w:
            if valid[u]:
                u += 1
                continue
            s = u
            while u < w and not valid[u]:
                u += 1
            if s > 0 and u < w:
                row[s:u] = min(row[s - 1], row[u])
        idx = np.where(np.isfinite(row))[0]
        if len(idx):
            row[: idx[0]] = row[idx[0]]
            row[idx[-1] + 1:] = row[idx[-1]]
    for u in range(w):
        col = d[:, u]
        idx = np.where(np.isfinite(col))[0]
        if len(idx):
            col[: idx[0]] = col[idx[0]]
            col[idx[-1] + 1:] = col[idx[-1]]
    return d


def scored(p):
    return np.where(np.isfinite(p), p, 0.0)


def make_pred(gt_path, out):
    gt = read_disp(gt_path)
    dense = kitti_ipol(gt) if np.isnan(gt).mean() > 0.5 else np.where(np.isfinite(gt), gt, np.nanmean(gt))
    h, w = dense.shape
    y, x = np.mgrid[0:h, 0:w]
    pred = dense * (1 + 0.05 * np.sin(x / 7.0)) + 2.0 * np.cos(y / 11.0) + 0.3 * np.sin(x * y / 50.0)
    pred = pred.astype(np.float32)
    pred[(x * 7 + y * 13) % 37 == 0] = np.nan
    write_pfm(out, np.where(np.isnan(pred), np.inf, pred))


def pooled(pred, gt, keep):
    e = np.abs(scored(pred) - gt)[keep].astype(np.float64)
    g = gt[keep]
    r = {"epe": e.mean()}
    for t in range(1, 6):
        r[f"bad{t}"] = (e > t).mean()
    r["d1"] = ((e > 3) & (e / np.abs(g) > 0.05)).mean()
    r["rms"] = np.sqrt((e * e).mean())
    return r


def score(protocol, pred, gt, extra):
    fin = np.isfinite(gt)
    if protocol == "sceneflow":
        return pooled(pred, gt, fin & (gt > 0) & (gt < 192))
    if protocol == "all":
        return pooled(pred, gt, fin & (gt > 0))
    if protocol in ("dssmd", "dssmd-kitti"):
        g = np.where(fin, gt, 0.0).astype(np.float32)
        p = scored(pred)
        e = np.abs(p - g)
        m = (g > 0) & (g < (320 if protocol == "dssmd-kitti" else 192))
        v = g > 0
        return {
            "epe": e[m].astype(np.float64).sum() / (m.sum() + 1e-6),
            "p1": (e > 1).mean(),
            "p1_value": (v & (e > 1)).sum() / (v.sum() + 1e-6),
            "d1": (v & (e > 3) & (e / np.where(v, g, 1) > 0.05)).sum() / (v.sum() + 1e-6),
        }
    if protocol.startswith("kitti2015"):
        ok = np.isfinite(pred) & (pred >= 0)
        est = kitti_ipol(np.where(ok, pred, np.nan)) if protocol == "kitti2015" else np.where(ok, pred, 0.0)
        e = np.abs(gt - est)
        bad = fin & (e > 3) & (e / np.abs(np.where(fin, gt, 1)) > 0.05)
        return {
            "d1": bad.sum() / fin.sum(),
            "d1_result": (bad & ok).sum() / (fin & ok).sum(),
            "density": (fin & ok).sum() / fin.sum(),
            "epe": e[fin].astype(np.float64).mean(),
        }
    if protocol == "kitti2012":
        ok = np.isfinite(pred) & (pred >= 0)
        est = kitti_ipol(np.where(ok, pred, np.nan))
        out = {}
        for name, g in (("noc", read_disp(extra["noc"])), ("all", gt)):
            f = np.isfinite(g)
            e = np.abs(g - est)[f].astype(np.float64)
            for t in range(1, 6):
                out[f"bad{t}_{name}"] = (e > t).mean()
            out[f"epe_{name}"] = e.mean()
            out[f"density_{name}"] = (ok & f).sum() / f.sum()
        return out
    if protocol in ("middlebury", "eth3d"):
        m = read_png(extra["mask"])
        noc, allm = (m == 255) & fin, (m != 0) & fin
        e = np.abs(scored(pred) - gt)
        if protocol == "eth3d":
            return {"bad1": (e[noc] > 1).mean(), "bad2": (e[noc] > 2).mean(), "avgerr": e[noc].astype(np.float64).mean()}
        return {
            "bad2_nonocc": (e[noc] > 2).mean(),
            "avgerr_nonocc": e[noc].astype(np.float64).mean(),
            "bad2_all": (e[allm] > 2).mean(),
            "avgerr_all": e[allm].astype(np.float64).mean(),
        }
    if protocol.startswith("raft-stereo:"):
        which = protocol.split(":")[1]
        tau, key, valid = {
            "kitti": (3.0, "bad3", fin & (gt > 0)),  # its printout says D1: > 3 px only
            "things": (1.0, "bad1", fin & (np.abs(np.where(fin, gt, 0)) < 192)),
            "middlebury": (2.0, "bad2", fin),
            "eth3d": (1.0, "bad1", fin & (np.where(fin, gt, 1e9) < 512)),
        }[which]
        e = np.abs(scored(pred) - gt)[valid].astype(np.float64)
        return {"epe": e.mean(), key: (e > tau).mean()}
    if protocol == "depth":
        # Z = f·B/(d + doffs); invalid or non-positive depths are left out (mask > 0).
        fb, doffs = float(extra["fb"]), float(extra.get("doffs", 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            gz = np.where(fin & (gt + doffs > 0), fb / (gt + doffs), 0)
            pz = np.where(np.isfinite(pred), fb / (pred + doffs), 0)
        pz = np.where(np.isfinite(pz), pz, 0)
        return depth_metrics(pz, gz, (0.001, np.finfo(np.float32).max))
    raise SystemExit(f"unknown protocol {protocol}")


def depth_metrics(o, g, clip):
    m = (g > 0) & (o > 0)
    o = np.clip(o[m], *clip).astype(np.float64)
    g = np.clip(g[m], *clip).astype(np.float64)
    d = np.log(o) - np.log(g)
    ratio = np.maximum(o / g, g / o)
    return {
        "rmse": np.sqrt(np.mean((o - g) ** 2)),
        "trmse": np.sqrt(np.mean(np.minimum((o - g) ** 2, 25))),
        "mae": np.mean(np.abs(o - g)),
        "tmae": np.mean(np.minimum(np.abs(o - g), 5)),
        "rmselog": np.sqrt(np.mean(d ** 2)),
        "srd": np.mean((o - g) ** 2 / g),
        "ard": 100 * np.mean(np.abs(o - g) / g),
        "silog": 100 * np.sqrt(np.mean(d ** 2) - np.mean(d) ** 2),
        "delta1": 100 * np.mean(ratio < 1.25),
        "delta2": 100 * np.mean(ratio < 1.25 ** 2),
        "delta3": 100 * np.mean(ratio < 1.25 ** 3),
    }


def make_pixelaccurate(root, pred_dir):
    """Two scenes × (clear, fog45) frames; GT depth with holes; predictions are piecewise
    constant in 4×4 blocks with isolated holes, so nearest-neighbour filling has no ties."""
    h, w = 1024, 1920
    y, x = np.mgrid[0:h, 0:w]
    for d in ("rgb_left_8bit", "rgb_right_8bit", "intermetric_rgb_left"):
        os.makedirs(os.path.join(root, d), exist_ok=True)
    os.makedirs(pred_dir, exist_ok=True)
    scores = []
    for scene in (1, 2):
        gt = (3.0 + 24.0 * (y / h) * (0.6 + 0.4 * np.cos(x / 300.0 + scene))).astype(np.float32)
        gt[((x // 50 + y // 40 + scene) % 7) == 0] = 0.0
        np.savez_compressed(os.path.join(root, "intermetric_rgb_left", f"scene{scene}.npz"), gt)
        for weather in ("clear", "fog45"):
            sid = f"scene{scene}_day_{weather}_0"
            for d in ("rgb_left_8bit", "rgb_right_8bit"):
                write_png(os.path.join(root, d, sid + ".png"), np.zeros((1, 1, 3), np.uint8))
            k = 1.0 if weather == "clear" else 1.15
            pred = (gt * k + 0.7 * np.sin(x / 90.0)).astype(np.float32)
            block = pred[(y // 4) * 4, (x // 4) * 4]
            block[gt == 0] = 5.0
            block[(y % 4 == 1) & (x % 4 == 2) & ((x // 4 + y // 4) % 11 == 0)] = np.nan
            block[(y % 4 == 2) & (x % 4 == 1) & ((x // 4 + y // 4) % 13 == 0)] = np.inf
            np.savez_compressed(os.path.join(pred_dir, sid + ".npz"), block)
            filled = block.copy()
            filled[~np.isfinite(filled)] = 0.0
            # Holes are isolated inside constant 4×4 blocks: their nearest valid pixel holds the block value.
            yy, xx = np.where(filled == 0)
            filled[yy, xx] = filled[yy, xx - 1]
            t, r, b, l = 270, 20, 20, 170
            o, g = filled[t:h - b, l:w - r], gt[t:h - b, l:w - r]
            scores.append(depth_metrics(o, g, (0.001, 28.0)))
    keys = scores[0].keys()
    print(json.dumps({k: float(np.mean([s[k] for s in scores])) for k in keys}))


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "make-pred":
        make_pred(sys.argv[2], sys.argv[3])
    elif cmd == "make-pixelaccurate":
        make_pixelaccurate(sys.argv[2], sys.argv[3])
    else:
        protocol, pred, gt = sys.argv[2:5]
        extra = dict(a.split("=", 1) for a in sys.argv[5:])
        r = score(protocol, read_disp(pred), read_disp(gt), extra)
        print(json.dumps({k: float(v) for k, v in r.items()}))
