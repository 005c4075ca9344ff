"""fogbench.fog against the CLI (byte-identical pixels) and against the model written out by
hand."""
import math
import os

import numpy as np
import pytest

import fogbench
from conftest import SAMPLES, cli, pngio


def kitti():
    ds = fogbench.datasets.open(os.path.join(SAMPLES, "kitti2015"))
    return ds[0]


def cli_fog(tmp_path, s, *flags):
    ol, orr = tmp_path / "l.png", tmp_path / "r.png"
    args = ["fog", "--left", s["paths"]["left"], "--right", s["paths"]["right"],
            "--disp-left", s["paths"]["disp_left"], "--out-left", ol, "--out-right", orr]
    if s["paths"]["disp_right"]:
        args += ["--disp-right", s["paths"]["disp_right"]]
    cli(*args, *flags)
    return pngio.read_png(str(ol)), pngio.read_png(str(orr))


def as_hwc(a):
    return a if a.ndim == 3 else a[:, :, None]


@pytest.mark.parametrize(
    "layout,options,flags",
    [
        ("kitti2015", dict(visibility=40.0), ["--visibility", "40"]),
        ("kitti2015", dict(beta=0.03, airlight=(0.9, 0.85, 0.8), sky="clamp:0.1", linear=True),
         ["--beta", "0.03", "--airlight", "0.9,0.85,0.8", "--sky", "clamp:0.1", "--linear"]),
        ("kitti2015", dict(beta=0.05, guided=(8, 1e-3), distance="ray"),
         ["--beta", "0.05", "--guided", "8,1e-3", "--distance", "ray"]),
        ("kitti2015", dict(beta=0.04, profile="noise:scale=20,amp=0.5", seed=9),
         ["--beta", "0.04", "--beta-profile", "noise:scale=20,amp=0.5", "--seed", "9"]),
        ("sceneflow", dict(beta=0.1, airlight=0.8), ["--beta", "0.1", "--airlight", "0.8"]),
        ("middlebury2014", dict(visibility=600.0, sky="nearest"),
         ["--visibility", "600", "--sky", "nearest"]),
    ],
)
def test_fog_is_byte_identical_to_the_cli(tmp_path, layout, options, flags):
    s = fogbench.datasets.open(os.path.join(SAMPLES, layout))[0]
    c = s["calibration"]
    calib = ["--focal", repr(c["focal"]), "--baseline", repr(c["baseline"]),
             "--doffs", repr(c["doffs"])]
    want_l, want_r = cli_fog(tmp_path, s, *calib, *flags)
    got_l, got_r = fogbench.fog(
        s["left"], s["right"], s["disp_left"], s["disp_right"],
        focal=c["focal"], baseline=c["baseline"], doffs=c["doffs"], **options)
    assert got_l.dtype == np.uint8 and got_l.shape == s["left"].shape
    np.testing.assert_array_equal(as_hwc(got_l), as_hwc(want_l))
    np.testing.assert_array_equal(as_hwc(got_r), as_hwc(want_r))
    # Fog changed the pixels (the comparison is not between two untouched copies).
    assert (got_l != s["left"]).mean() > 0.5


def test_fog_follows_the_model_by_hand():
    h, w = 4, 6
    j = np.full((h, w, 3), 0.25, np.float32)
    d = np.full((h, w), 8.0, np.float32)
    d[0, 0] = np.nan  # invalid: infinitely far under sky="infinite"
    f, b, beta, a = 400.0, 0.5, 0.08, 0.9
    fl, fr, tl, tr = fogbench.fog(j, j, d, d, focal=f, baseline=b, beta=beta, airlight=a,
                                  return_transmission=True)
    t = math.exp(-beta * f * b / 8.0)
    assert fl.dtype == np.float32
    assert abs(tl[1, 1] - t) < 1e-6 and tr[2, 3] == pytest.approx(t, abs=1e-6)
    assert fl[1, 1, 0] == pytest.approx(0.25 * t + a * (1 - t), abs=1e-6)
    assert tl[0, 0] == 0.0 and fl[0, 0, 2] == pytest.approx(a, abs=1e-6)


def test_sixteen_bit_and_grey_pairs_keep_their_kind():
    rng = np.random.default_rng(3)
    j16 = rng.integers(0, 65536, (5, 7), dtype=np.uint16)
    d = np.full((5, 7), 4.0, np.float32)
    out, _ = fogbench.fog(j16, j16, d, focal=100.0, baseline=0.1, beta=0.2)
    assert out.dtype == np.uint16 and out.shape == (5, 7)
    t = math.exp(-0.2 * 100.0 * 0.1 / 4.0)
    want = np.round((j16 / 65535.0 * t + (1 - t)) * 65535.0)
    assert np.abs(out.astype(np.float64) - want).max() <= 1.0


def test_strided_arrays_give_the_contiguous_result():
    s = kitti()
    c = s["calibration"]
    left = np.asfortranarray(s["left"])
    wide = np.zeros((375, 1242 * 2, 3), np.uint8)
    wide[:, ::2] = s["right"]
    right = wide[:, ::2]
    wide_d = np.zeros((375, 1242 * 2), np.float32)
    wide_d[:, ::2] = s["disp_left"]
    disp = wide_d[:, ::2]
    for a in (left, right, disp):
        assert not a.flags["C_CONTIGUOUS"]
    a = fogbench.fog(left, right, disp, focal=c["focal"], baseline=c["baseline"], beta=0.02)
    b = fogbench.fog(s["left"], s["right"], s["disp_left"], focal=c["focal"],
                     baseline=c["baseline"], beta=0.02)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


@pytest.mark.parametrize("kind", ["uint16-rgb", "uint16-grey", "grey", "rgba", "grey-alpha"])
def test_every_pixel_kind_matches_the_cli(tmp_path, kind):
    from conftest import write_png
    s = kitti()
    rng = np.random.default_rng(5)
    h, w = 60, 90
    base = {
        "uint16-rgb": rng.integers(0, 65536, (h, w, 3), dtype=np.uint16),
        "uint16-grey": rng.integers(0, 65536, (h, w), dtype=np.uint16),
        "grey": rng.integers(0, 256, (h, w), dtype=np.uint8),
        "rgba": rng.integers(0, 256, (h, w, 4), dtype=np.uint8),
        "grey-alpha": rng.integers(0, 256, (h, w, 2), dtype=np.uint8),
    }[kind]
    disp = (s["disp_left"][:h, 400:400 + w]).copy()
    disp[np.isnan(disp)] = 20.0
    write_png(tmp_path / "l.png", base)
    write_png(tmp_path / "r.png", base[:, ::-1])
    pngio.write_pfm(str(tmp_path / "d.pfm"), disp)
    cli("fog", "--left", tmp_path / "l.png", "--right", tmp_path / "r.png", "--disp-left",
        tmp_path / "d.pfm", "--focal", "721.5", "--baseline", "0.54", "--beta", "0.03",
        "--airlight", "0.85", "--out-left", tmp_path / "ol.png", "--out-right", tmp_path / "or.png")
    want = pngio.read_png(str(tmp_path / "ol.png"))
    got, _ = fogbench.fog(base, base[:, ::-1], disp, focal=721.5, baseline=0.54, beta=0.03,
                          airlight=0.85)
    assert got.dtype == base.dtype
    np.testing.assert_array_equal(got.reshape(want.shape), want)
    assert got.shape[2:] == (() if kind in ("uint16-grey", "grey") else
                             (1,) if kind == "grey-alpha" else (3,))


def test_bad_inputs_raise_clear_errors():
    s = kitti()
    c = dict(focal=721.0, baseline=0.54)
    with pytest.raises(TypeError, match="uint8, uint16 or float32"):
        fogbench.fog(s["left"].astype(np.int32), s["right"], s["disp_left"], beta=0.1, **c)
    with pytest.raises(ValueError, match="right is 1242x10 but the left image is 1242x375"):
        fogbench.fog(s["left"], s["right"][:10], s["disp_left"], beta=0.1, **c)
    with pytest.raises(ValueError, match="disp_left is"):
        fogbench.fog(s["left"], s["right"], s["disp_left"][:, :5], beta=0.1, **c)
    with pytest.raises(ValueError, match="focal length must be positive, got NaN"):
        fogbench.fog(s["left"], s["right"], s["disp_left"], beta=0.1, focal=float("nan"),
                     baseline=0.54)
    with pytest.raises(ValueError, match="say how dense the fog is"):
        fogbench.fog(s["left"], s["right"], s["disp_left"], **c)
    with pytest.raises(ValueError, match="not both"):
        fogbench.fog(s["left"], s["right"], s["disp_left"], beta=0.1, visibility=20, **c)
    with pytest.raises(ValueError, match="sky"):
        fogbench.fog(s["left"], s["right"], s["disp_left"], beta=0.1, sky="sometimes", **c)
    with pytest.raises(ValueError, match="camera_height"):
        fogbench.fog(s["left"], s["right"], s["disp_left"], beta=0.1, profile="height:scale=50", **c)
    with pytest.raises(ValueError, match="finite"):
        bad = s["left"].astype(np.float32) / 255
        bad[0, 0, 0] = np.nan
        fogbench.fog(bad, bad, s["disp_left"], beta=0.1, **c)
    with pytest.raises(ValueError, match="shape"):
        fogbench.fog(np.zeros((4, 4, 5), np.uint8), np.zeros((4, 4, 5), np.uint8),
                     np.ones((4, 4), np.float32), beta=0.1, **c)
    with pytest.raises(ValueError, match="airlight"):
        fogbench.fog(s["left"], s["right"], s["disp_left"], beta=0.1, airlight=1.5, **c)


@pytest.mark.parametrize("severity,seed", [(1, 0), (3, 7), (5, 4294967295)])
def test_imagenet_c_fog_equals_the_cli(tmp_path, severity, seed):
    # The CLI is checked against the imagecorruptions package itself (tests/cli_imagenet_c.rs).
    src = os.path.join(SAMPLES, "kitti2015", "training", "image_2", "000046_10.png")
    out = tmp_path / "fog.png"
    cli("fog", "--imagenet-c", severity, "--seed", seed, "--left", src, "--out-left", out)
    want = pngio.read_png(str(out))
    image = pngio.read_png(src)
    got = fogbench.imagenet_c_fog(image, severity, seed)
    assert got.dtype == np.uint8 and got.shape == image.shape
    np.testing.assert_array_equal(got, want)
    assert (got != image).mean() > 0.5


def test_imagenet_c_fog_stacks_grey_and_refuses_what_the_package_refuses():
    grey = (np.arange(40 * 48) % 200).astype(np.uint8).reshape(40, 48)
    out = fogbench.imagenet_c_fog(grey, 2, 5)
    assert out.shape == (40, 48, 3)
    np.testing.assert_array_equal(out[..., 0], out[..., 2])
    np.testing.assert_array_equal(out, fogbench.imagenet_c_fog(np.stack([grey] * 3, -1), 2, 5))
    with pytest.raises(ValueError, match="severity 0"):
        fogbench.imagenet_c_fog(grey, 0)
    with pytest.raises(ValueError, match="32"):
        fogbench.imagenet_c_fog(grey[:20], 1)
    with pytest.raises(TypeError, match="uint8"):
        fogbench.imagenet_c_fog(grey.astype(np.float32), 1)
