"""fogbench.metrics against `fogbench eval --json` on the shipped samples, every protocol."""
import math
import os

import numpy as np
import pytest

import fogbench
from conftest import SAMPLES, cli_json, pngio

# (dataset, protocols scored on it)
CASES = [
    ("kitti2015", ["kitti2015", "kitti2015-matlab", "dssmd-kitti", "raft-stereo:kitti",
                   "depth", "drivingstereo", "all"]),
    ("kitti2012", ["kitti2012", "raft-stereo:kitti", "all:max=64"]),
    ("sceneflow", ["sceneflow", "dssmd", "raft-stereo:things", "all"]),
    ("middlebury2014", ["middlebury", "eth3d", "raft-stereo:middlebury", "raft-stereo:eth3d"]),
]


def prediction(gt, seed):
    """GT with a smooth error, a few holes and a dense fill where GT is unknown."""
    h, w = gt.shape
    y, x = np.mgrid[0:h, 0:w]
    fill = np.where(np.isfinite(gt), gt, np.nanmedian(gt))
    pred = fill * (1 + 0.04 * np.sin(x / 9.0 + seed)) + 2.5 * np.cos(y / 13.0)
    pred = pred.astype(np.float32)
    pred[(x * 7 + y * 13 + seed) % 41 == 0] = np.nan
    return pred


def close(got, want, key):
    if want is None:
        assert got is None or (isinstance(got, float) and math.isnan(got)), key
    elif isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12), key
    else:
        assert got == want, key


@pytest.mark.parametrize("layout,protocols", CASES)
def test_evaluate_equals_eval_json(tmp_path, layout, protocols):
    root = os.path.join(SAMPLES, layout)
    ds = fogbench.datasets.open(root)
    preds = tmp_path / "pred"
    arrays = {}
    for i, s in enumerate(ds):
        pred = prediction(s["disp_left"], i)
        arrays[s["id"]] = pred
        out = preds / (s["id"] + ".pfm")
        out.parent.mkdir(parents=True, exist_ok=True)
        pngio.write_pfm(str(out), np.where(np.isnan(pred), np.inf, pred))
    for protocol in protocols:
        want = cli_json("eval", "--root", root, "--pred", preds, "--protocol", protocol,
                        "--json", "-")
        acc = fogbench.metrics.Accumulator(protocol)
        for s in ds:
            got = fogbench.metrics.evaluate(arrays[s["id"]], s, protocol=protocol)
            acc.add(arrays[s["id"]], s)
        if len(ds) == 1:
            assert set(got) == set(want), protocol
            for k in want:
                close(got[k], want[k], f"{protocol}: {k}")
        pooled = acc.result()
        for k in want:
            close(pooled[k], want[k], f"{protocol} (accumulated): {k}")


def test_accumulator_pools_as_the_devkit(tmp_path, flyingshapes):
    """Several frames: the accumulator equals eval over the folder, which differs from the
    mean of per-frame results for a pooled protocol."""
    ds = fogbench.datasets.open(flyingshapes)
    preds = tmp_path / "pred"
    preds.mkdir()
    acc = fogbench.metrics.Accumulator("sceneflow")

    for i, s in enumerate(ds):
        pred = prediction(s["disp_left"], i)
        pred[: 10 * (i + 1)] = 0.0  # frames differ in how wrong they are
        pngio.write_pfm(str(preds / (s["id"] + ".pfm")), np.where(np.isnan(pred), np.inf, pred))
        acc.add(pred, s)
    want = cli_json("eval", "--root", flyingshapes, "--pred", preds, "--protocol", "sceneflow",
                    "--json", "-")
    got = acc.result()
    assert len(acc) == len(ds) == 4
    for k in ("epe", "bad1", "bad3", "d1"):
        close(got[k], want[k], k)
    # Frames of different sizes: the pooled EPE weighs each by its pixels, not equally.
    s = ds[0]
    gt = s["disp_left"]
    full = np.where(np.isfinite(gt), gt + 1.0, 0).astype(np.float32)
    crop = full[:24].copy()
    crop[:] += 3.0
    pooled = fogbench.metrics.Accumulator("sceneflow")
    pooled.add(full, gt)
    pooled.add(crop, gt[:24])
    n_full = ((gt > 0) & (gt < 192)).sum()
    n_crop = ((gt[:24] > 0) & (gt[:24] < 192)).sum()
    assert pooled.result()["epe"] == pytest.approx((1.0 * n_full + 4.0 * n_crop) / (n_full + n_crop))
    assert abs(pooled.result()["epe"] - 2.5) > 0.5


def test_pixelaccurate_depth_submission(tmp_path):
    import subprocess
    import sys
    from conftest import REPO
    root, preds = tmp_path / "pad", tmp_path / "pred"
    subprocess.run([sys.executable, os.path.join(REPO, "tests", "reference", "metrics.py"),
                    "make-pixelaccurate", str(root), str(preds)], check=True,
                   capture_output=True)
    ds = fogbench.datasets.open(str(root), layout="pixelaccurate")
    for protocol in ("pixelaccurate", "pixelaccurate-binned", "pixelaccurate-binned-anchor"):
        want = cli_json("eval", "--root", root, "--pred", preds, "--protocol", protocol,
                        "--json", "-")
        acc = fogbench.metrics.Accumulator(protocol)
        for s in ds:
            depth = np.load(preds / (s["id"] + ".npz"))["arr_0"]
            acc.add(depth, s, pred_is_depth=True)
        got = acc.result()
        for k in want:
            close(got[k], want[k], f"{protocol}: {k}")


def test_kitti_zero_is_unknown_ground_truth():
    gt = np.array([[0.0, 10.0], [20.0, 30.0]], np.float32)
    pred = np.array([[50.0, 10.0], [20.0, 40.0]], np.float32)
    r = fogbench.metrics.evaluate(pred, gt, protocol="kitti2015")
    # Three known pixels; the 40 vs 30 one is off by 10 px and 33 %: an outlier.
    assert r["valid_pixels"] == 3 and r["d1"] == pytest.approx(1.0 / 3.0)
    # Every protocol reads the file convention: 0 is "no ground truth" (a KITTI PNG's 0).
    r = fogbench.metrics.evaluate(pred, gt, protocol="all")
    assert r["valid_pixels"] == 3 and r["epe"] == pytest.approx(10.0 / 3.0)


def test_metric_errors():
    gt = np.ones((4, 5), np.float32)
    with pytest.raises(ValueError, match="unknown protocol"):
        fogbench.metrics.evaluate(gt, gt, protocol="kitti2099")
    with pytest.raises(ValueError, match="sample: pred is 5x3 but gt is 5x4"):
        fogbench.metrics.evaluate(gt[:3], gt)
    with pytest.raises(TypeError, match="float32 or float64"):
        fogbench.metrics.evaluate(gt.astype(np.int16), gt)
    with pytest.raises(ValueError, match="0 valid ground-truth pixels"):
        fogbench.metrics.evaluate(gt, gt * np.nan, protocol="sceneflow")
    with pytest.raises(ValueError, match="noc_mask"):
        fogbench.metrics.evaluate(gt, gt, protocol="middlebury", noc_mask=np.ones((2, 2), bool))
    with pytest.raises(ValueError, match="no samples"):
        fogbench.metrics.Accumulator("sceneflow").result()
    with pytest.raises(ValueError, match="name the validator"):
        fogbench.metrics.evaluate(gt, gt, protocol="raft-stereo")
    acc = fogbench.metrics.Accumulator("sceneflow")
    with pytest.raises(ValueError, match="000123: pred is 5x3"):
        acc.add(gt[:3], gt, id="000123")
    with pytest.raises(ValueError, match="frame 0: pred is 5x3"):
        acc.add(gt[:3], gt)
    assert acc.add(gt, gt)["epe"] == 0.0 and len(acc) == 1
