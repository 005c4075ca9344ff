"""`fogbench export` against onnxruntime: RAFT-Stereo (the parity fixture's random weights, the
official architecture with random batch-norm statistics) and a CFDNet student (the shipped tiny
one) exported by the CLI, run by onnxruntime on the pair padded as fogbench pads it, equal to
fogbench's own predictions (CLI and Python) and to `onnx:` on the export."""
import os

import numpy as np
import pytest

import fogbench
from conftest import REPO, cli, pngio, write_png

ort = pytest.importorskip("onnxruntime")

NETWORKS = [
    "raft-stereo:" + os.path.join(REPO, "crates", "cfdnet", "tests", "fixtures", "raft-stereo",
                                  "raftstereo-random.pth") + ",iters=4",
    "cfdnet:" + os.path.join(REPO, "weights", "cfdnet-tiny-flyingshapes", "student.cfd"),
]


def pair(w, h):
    """A textured pair at disparity 4 (right(x − 4) = left(x)), smooth enough to match."""
    y, x = np.mgrid[0:h, 0:w + 4].astype(np.float32)
    img = np.stack([np.sin(x * 0.31 + y * 0.17 + c) * 0.3 + np.cos(x * 0.07 - y * 0.23 + 2 * c) * 0.2
                    + 0.5 for c in range(3)], axis=2)
    img = (np.clip(img, 0, 1) * 255).round().astype(np.uint8)
    return np.ascontiguousarray(img[:, :w]), np.ascontiguousarray(img[:, 4:])


def onnxruntime_disparity(model, left, right):
    """onnxruntime on the pair padded to a multiple of 32 (replicated border, split evenly,
    the extra pixel right and bottom), cropped back."""
    h, w = left.shape[:2]
    ph, pw = (-h) % 32, (-w) % 32
    pads = ((ph // 2, ph - ph // 2), (pw // 2, pw - pw // 2), (0, 0))
    nchw = lambda i: np.pad(i, pads, mode="edge").astype(np.float32).transpose(2, 0, 1)[None]
    sess = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    out = sess.run(["disparity"], {"left": nchw(left), "right": nchw(right)})[0]
    assert out.shape == (1, 1, h + ph, w + pw)
    return out[0, 0, ph // 2:ph // 2 + h, pw // 2:pw // 2 + w]


@pytest.mark.parametrize("spec", NETWORKS, ids=["raft-stereo", "cfdnet-tiny"])
@pytest.mark.parametrize("sides", [("--height", 64, "--width", 96), ("--dynamic",)],
                         ids=["fixed", "dynamic"])
def test_exports_run_by_onnxruntime_equal_fogbench(tmp_path, spec, sides):
    model = tmp_path / "net.onnx"
    cli("export", "--model", spec, "--out", model, *sides)
    sizes = [(96, 64)] if sides[0] == "--height" else [(96, 64), (90, 61)]
    for w, h in sizes:
        left, right = pair(w, h)
        want = fogbench.models.load(spec).predict(left, right)
        assert np.abs(want).max() > 1e-2, "a network predicting ~0 tests nothing"
        got = onnxruntime_disparity(model, left, right)
        np.testing.assert_allclose(got, want, atol=1e-4, rtol=0)
        np.testing.assert_allclose(fogbench.models.load(f"onnx:{model}").predict(left, right),
                                   want, atol=1e-4, rtol=0)
        lp, rp, out = tmp_path / "l.png", tmp_path / "r.png", tmp_path / "d.pfm"
        write_png(lp, left)
        write_png(rp, right)
        cli("predict", "--model", spec, "--left", lp, "--right", rp, "--out", out)
        np.testing.assert_allclose(pngio.read_pfm(str(out)), got, atol=1e-4, rtol=0)


def test_a_fixed_size_export_refuses_other_sizes(tmp_path):
    model = tmp_path / "net.onnx"
    cli("export", "--model", NETWORKS[1], "--out", model, "--height", 64, "--width", 96)
    left, right = pair(130, 64)  # pads to 160 × 64
    with pytest.raises(Exception, match=r"declared \[1, 3, 64, 96\]"):
        fogbench.models.load(f"onnx:{model}").predict(left, right)


@pytest.mark.parametrize("spec", ["ffa:tiny", "aod:realistic"])
def test_exported_dehazers_run_by_onnxruntime_equal_fogbench_dehaze(tmp_path, spec):
    """The dehazed image onnxruntime computes from the export, quantised to 8 bits, is the
    image `fogbench dehaze` writes (within one level: both round the same value)."""
    model = tmp_path / "dehazer.onnx"
    cli("export", "--model", spec, "--out", model)
    left, _ = pair(45, 30)
    hazy = (left.astype(np.float32) * 0.6 + 90).round().astype(np.uint8)
    src, out = tmp_path / "hazy.png", tmp_path / "dehazed.png"
    write_png(src, hazy)
    cli("dehaze", src, out, "--model", spec)
    want = pngio.read_png(str(out)).astype(np.float32)
    sess = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    x = (hazy.astype(np.float32) / 255.0).transpose(2, 0, 1)[None]
    got = sess.run(["dehazed"], {"hazy": x})[0][0].transpose(1, 2, 0) * 255.0
    assert np.abs(want - hazy).max() > 2, "the dehazer changes the image"
    assert np.abs(got - want).max() <= 0.51


@pytest.mark.parametrize("spec,multiple", [("sdnet", 64), ("ssmdnet", 64), ("foggystereo", 32)])
def test_exported_joint_networks_run_by_onnxruntime_equal_fogbench(tmp_path, spec, multiple):
    """The joint networks take 0–1 views padded to a multiple of 64 (FoggyStereo 32); their
    export's disparity under onnxruntime is fogbench's, and
    `onnx:…,range=1,pad=…,output=disparity` agrees (FoggyStereo's soft-argmin over 48
    candidates up to 188 px rounds to ~1e-4 px in float32: 2e-4 there)."""
    tol = 2e-4 if spec == "foggystereo" else 1e-4
    model = tmp_path / "joint.onnx"
    cli("export", "--model", spec, "--out", model)
    left, right = pair(117, 50)
    want = fogbench.models.load(spec).predict(left, right)
    assert np.abs(want).max() > 1e-2
    h, w = left.shape[:2]
    ph, pw = (-h) % multiple, (-w) % multiple
    pads = ((ph // 2, ph - ph // 2), (pw // 2, pw - pw // 2), (0, 0))
    nchw = lambda i: (np.pad(i, pads, mode="edge").astype(np.float32) / 255.0).transpose(2, 0, 1)[None]
    sess = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    disp, trans, air = sess.run(["disparity", "transmission", "airlight"],
                                {"left": nchw(left), "right": nchw(right)})
    assert trans.shape == disp.shape and air.shape == (1, 1) and 0 < air[0, 0] < 1
    got = disp[0, 0, ph // 2:ph // 2 + h, pw // 2:pw // 2 + w]
    np.testing.assert_allclose(got, want, atol=tol, rtol=0)
    via = fogbench.models.load(f"onnx:{model},range=1,pad={multiple},output=disparity")
    np.testing.assert_allclose(via.predict(left, right), want, atol=tol, rtol=0)
