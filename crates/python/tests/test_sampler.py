"""FogSampler against `fogbench synth`: the same draws per sample id (the manifest) and the
same fogged pixels."""
import csv
import os

import numpy as np
import pytest

import fogbench
from conftest import cli, pngio


def synth(tmp_path, root, *flags):
    out = tmp_path / "foggy"
    cli("synth", "--root", root, "--out", out, *flags)
    with open(out / "fog_manifest.csv", newline="") as f:
        rows = {r["sample_id"]: r for r in csv.DictReader(f)}
    return out, rows


@pytest.mark.parametrize(
    "kwargs,flags",
    [
        (dict(preset="dssmd-sceneflow", seed=5),
         ["--preset", "dssmd-sceneflow", "--seed", "5"]),
        (dict(visibility=(20.0, 120.0), airlight="0.7:1.0", seed=123),
         ["--visibility-range", "20:120", "--airlight-range", "0.7:1.0", "--seed", "123"]),
    ],
)
def test_sampler_draws_and_fogs_as_synth(tmp_path, flyingshapes, kwargs, flags):
    out, rows = synth(tmp_path, flyingshapes, *flags)
    sampler = fogbench.FogSampler(**kwargs)
    ds = fogbench.datasets.open(flyingshapes)
    assert len(rows) == len(ds) == 4
    for s in ds:
        p = sampler.params(s["id"])
        row = rows[s["id"]]
        assert p["beta"] == float(row["beta"])
        assert p["airlight"] == (float(row["airlight_r"]), float(row["airlight_g"]),
                                 float(row["airlight_b"]))
        left, right = sampler(s["id"], s["left"], s["right"], s["disp_left"], s["disp_right"],
                              s["calibration"])
        want_l = pngio.read_png(str(out / row["out_left"]))
        want_r = pngio.read_png(str(out / row["out_right"]))
        np.testing.assert_array_equal(left, want_l)
        np.testing.assert_array_equal(right, want_r)
    # Different ids draw different fog (the comparison above is not of one repeated draw).
    assert len({sampler.params(i)["beta"] for i in ds.ids}) > 1


def test_preset_fixes_the_calibration_and_seed_changes_draws():
    a = fogbench.FogSampler("dssmd-kitti", seed=1)
    assert a.fixed_calibration == (721.277, 0.54)
    betas = [a.params(f"{i:06d}_10")["beta"] for i in range(40)]
    assert all(0.008 <= b <= 0.060 for b in betas)
    assert all(abs(b * 1000 - round(b * 1000)) < 1e-9 for b in betas)  # the list's 0.001 steps
    b = fogbench.FogSampler("dssmd-kitti", seed=2)
    assert betas != [b.params(f"{i:06d}_10")["beta"] for i in range(40)]
    assert a.params("x") == fogbench.FogSampler("dssmd-kitti", seed=1).params("x")


def test_sampler_errors():
    with pytest.raises(ValueError, match="unknown fog preset"):
        fogbench.FogSampler("dssmd-nowhere")
    with pytest.raises(ValueError, match="beta or visibility"):
        fogbench.FogSampler(beta=0.1, visibility=20)
    with pytest.raises(ValueError, match="needs preset, beta or visibility"):
        fogbench.FogSampler()
    with pytest.raises(FileNotFoundError, match="fitted fog /nonexistent/fitted.csv"):
        fogbench.FogSampler("fitted:/nonexistent/fitted.csv")
    s = fogbench.FogSampler(beta=0.1)
    img = np.zeros((8, 8, 3), np.uint8)
    with pytest.raises(ValueError, match="no calibration"):
        s("a", img, img, np.ones((8, 8), np.float32))
    with pytest.raises(ValueError, match="calibration needs"):
        s("a", img, img, np.ones((8, 8), np.float32), None, {"focal": 100.0})


def test_sampler_dataset_and_model_pickle(flyingshapes):
    """DataLoader workers started by spawn receive them pickled."""
    import pickle
    sampler = fogbench.FogSampler(visibility=(20.0, 80.0), airlight=(0.8, 0.9, 1.0), seed=4)
    again = pickle.loads(pickle.dumps(sampler))
    assert [again.params(str(i)) for i in range(5)] == [sampler.params(str(i)) for i in range(5)]
    ds = pickle.loads(pickle.dumps(fogbench.datasets.open(flyingshapes, split="first:2")))
    assert len(ds) == 2 and ds.ids == fogbench.datasets.open(flyingshapes).ids[:2]
    m = pickle.loads(pickle.dumps(fogbench.models.load("sgm:disp=16")))
    assert m.name == fogbench.models.load("sgm:disp=16").name
