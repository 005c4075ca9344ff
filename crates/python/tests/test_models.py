"""fogbench.models against `fogbench predict` on the same pair."""
import os

import numpy as np
import pytest

import fogbench
from conftest import REPO, SAMPLES, cli, pngio


@pytest.mark.parametrize("spec", ["sgm:disp=64", "bm:disp=64",
                                  "cfdnet:" + os.path.join(REPO, "weights", "cfdnet-tiny-flyingshapes", "student.cfd")])
def test_predict_equals_the_cli(tmp_path, flyingshapes, spec):
    s = fogbench.datasets.open(flyingshapes)[0]
    out = tmp_path / "pred.pfm"
    cli("predict", "--model", spec, "--left", s["paths"]["left"], "--right", s["paths"]["right"],
        "--out", out)
    want = pngio.read_pfm(str(out))
    want = np.where(np.isfinite(want), want, np.nan)
    m = fogbench.models.load(spec)
    got = m.predict(s["left"], s["right"])
    assert got.dtype == np.float32 and got.shape == s["left"].shape[:2]
    np.testing.assert_array_equal(got, want)
    # A matcher that works: most pixels within 3 px of the exact disparity.
    valid = np.isfinite(got) & np.isfinite(s["disp_left"])
    assert (np.abs(got - s["disp_left"])[valid] < 3).mean() > 0.5


@pytest.mark.parametrize("network", ["cfdnet", "sdnet"])
def test_adapted_weights_load_like_any_other(tmp_path, flyingshapes, network):
    """`fogbench adapt` writes weights of the source's own family, which models.load reads as
    it reads trained ones: the same disparities as `fogbench predict` with them."""
    out = tmp_path / "adapted"
    cli("adapt", "--model", network, "--root", flyingshapes, "--out", out, "--steps", 2,
        "--set", "augment.crop=[64, 128]")
    spec = f"{network}:{out / 'model.cfd'}"
    s = fogbench.datasets.open(flyingshapes)[0]
    pred = tmp_path / "pred.pfm"
    cli("predict", "--model", spec, "--left", s["paths"]["left"], "--right", s["paths"]["right"],
        "--out", pred)
    want = pngio.read_pfm(str(pred))
    got = fogbench.models.load(spec).predict(s["left"], s["right"])
    np.testing.assert_array_equal(got, np.where(np.isfinite(want), want, np.nan))
    source = fogbench.models.load(network).predict(s["left"], s["right"])
    assert not np.array_equal(got, source), "adaptation changed nothing"


def test_model_errors():
    with pytest.raises(ValueError, match="unknown model"):
        fogbench.models.load("nosuchmodel")
    with pytest.raises(FileNotFoundError):
        fogbench.models.load("cfdnet:/nonexistent/weights.cfd")
    m = fogbench.models.load("sgm:disp=16")
    img = np.zeros((20, 30, 3), np.uint8)
    with pytest.raises(ValueError, match="left image is 30x20 but right image is 29x20"):
        m.predict(img, img[:, :29])
    names = [n for n, _ in fogbench.models.names()]
    assert any(n.startswith("sgm[") for n in names) and any(n.startswith("cfdnet:") for n in names)
