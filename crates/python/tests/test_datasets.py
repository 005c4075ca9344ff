"""fogbench.datasets against `fogbench info --json` and the independent file readers."""
import os

import numpy as np
import pytest

import fogbench
from conftest import SAMPLES, cli_json, pngio

LAYOUTS = ["kitti2015", "kitti2012", "sceneflow", "middlebury2014"]


@pytest.mark.parametrize("layout", LAYOUTS)
def test_open_equals_info_json(layout):
    root = os.path.join(SAMPLES, layout)
    ds = fogbench.datasets.open(root)
    want = cli_json("info", root, "--json")
    got = ds.info()
    assert set(got) == set(want)
    for k, v in want.items():
        if isinstance(v, float):
            # The disparity range is float32: JSON prints its shortest decimal, Python holds it exactly.
            assert np.float32(got[k]) == np.float32(v), k
        else:
            assert got[k] == v, k
    assert len(ds) == want["samples"] and ds.layout == want["layout"]
    assert len(list(ds)) == len(ds)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_samples_are_the_files(layout):
    ds = fogbench.datasets.open(os.path.join(SAMPLES, layout))
    s = ds[0]
    assert s["id"] == ds.ids[0] and ds[s["id"]]["id"] == s["id"] and ds[-1]["id"] == ds.ids[-1]
    left = pngio.read_png(s["paths"]["left"])
    left = left[:, :, :3] if left.ndim == 3 else left
    np.testing.assert_array_equal(s["left"], left)
    gt_path = s["paths"]["disp_left"]
    if gt_path.endswith(".pfm"):
        raw = pngio.read_pfm(gt_path)
        want = np.where(np.isfinite(raw), raw, np.nan)
    else:
        raw = pngio.read_png(gt_path).astype(np.float32)
        want = np.where(raw > 0, raw / 256.0, np.nan)
    np.testing.assert_array_equal(s["disp_left"], want.astype(np.float32))
    c = s["calibration"]
    assert c["focal"] > 0 and c["baseline"] > 0


def test_masks_and_calibration(flyingshapes):
    ds = fogbench.datasets.open(flyingshapes)
    assert ds.layout == "flyingshapes" and len(ds) == 4
    s = ds[1]
    assert s["noc_mask"].dtype == np.bool_ and s["noc_mask"].shape == (96, 160)
    assert 0.5 < s["noc_mask"].mean() < 1.0  # some pixels are occluded, most are not
    assert s["disp_right"].shape == (96, 160)
    kitti12 = fogbench.datasets.open(os.path.join(SAMPLES, "kitti2012"))[0]
    assert kitti12["disp_left_noc"] is not None
    assert np.isfinite(kitti12["disp_left_noc"]).sum() < np.isfinite(kitti12["disp_left"]).sum()


def test_dataset_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such dataset folder"):
        fogbench.datasets.open(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="layout"):
        fogbench.datasets.open(os.path.join(SAMPLES, "kitti2015"), layout="kitti2099")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError):
        fogbench.datasets.open(tmp_path / "empty")
    ds = fogbench.datasets.open(os.path.join(SAMPLES, "kitti2015"))
    with pytest.raises(IndexError):
        ds[5]
    with pytest.raises(KeyError):
        ds["000000_10"]
    with pytest.raises(TypeError):
        ds[1.5]
    with pytest.raises(FileNotFoundError):
        fogbench.io.read_disparity(tmp_path / "missing.pfm")
    (tmp_path / "bad.pfm").write_bytes(b"PF\n2 2\n-1\n\x00")
    with pytest.raises(ValueError, match="bad.pfm"):
        fogbench.io.read_disparity(tmp_path / "bad.pfm")
