"""`onnx:` against onnxruntime: a small stereo network (SAD costs over 12 disparities, box
filtered, soft-argmin) built here with the `onnx` package (no committed model file), run by
onnxruntime and by fogbench, through the Python package and the CLI."""
import numpy as np
import pytest

import fogbench
from conftest import cli, pngio, write_png

onnx = pytest.importorskip("onnx")
ort = pytest.importorskip("onnxruntime")
from onnx import TensorProto, helper, numpy_helper  # noqa: E402

D = 12


def stereo_network(path):
    """left, right [1, 3, H, W] in 0–255 → disparity [1, 1, H, W]."""
    h = helper
    nodes, inits = [], []
    costs = []
    for d in range(D):
        shifted = "right"
        if d > 0:
            inits.append(numpy_helper.from_array(np.array([0, 0, 0, d, 0, 0, 0, 0], np.int64), f"pad{d}"))
            inits.append(numpy_helper.from_array(np.array([-d], np.int64), f"end{d}"))
            nodes.append(h.make_node("Pad", ["right", f"pad{d}"], [f"p{d}"], mode="edge"))
            nodes.append(h.make_node("Slice", [f"p{d}", "zero", f"end{d}", "three"], [f"s{d}"]))
            shifted = f"s{d}"
        nodes.append(h.make_node("Sub", ["left", shifted], [f"diff{d}"]))
        nodes.append(h.make_node("Abs", [f"diff{d}"], [f"abs{d}"]))
        nodes.append(h.make_node("ReduceMean", [f"abs{d}"], [f"m{d}"], axes=[1], keepdims=1))
        nodes.append(h.make_node("AveragePool", [f"m{d}"], [f"c{d}"], kernel_shape=[5, 5],
                                 pads=[2, 2, 2, 2], count_include_pad=0))
        costs.append(f"c{d}")
    inits += [numpy_helper.from_array(np.array([0], np.int64), "zero"),
              numpy_helper.from_array(np.array([3], np.int64), "three"),
              numpy_helper.from_array(np.array([1], np.int64), "one"),
              numpy_helper.from_array(np.array(-0.2, np.float32), "sharp"),
              numpy_helper.from_array(np.arange(D, dtype=np.float32).reshape(1, D, 1, 1), "dvals")]
    nodes += [h.make_node("Concat", costs, ["cost"], axis=1),
              h.make_node("Mul", ["cost", "sharp"], ["logits"]),
              h.make_node("Softmax", ["logits"], ["prob"], axis=1),
              h.make_node("Mul", ["prob", "dvals"], ["weighted"]),
              h.make_node("ReduceSum", ["weighted", "one"], ["disparity"], keepdims=1)]
    dims = ["N", 3, "H", "W"]
    graph = h.make_graph(nodes, "sad-softargmin",
                         [h.make_tensor_value_info("left", TensorProto.FLOAT, dims),
                          h.make_tensor_value_info("right", TensorProto.FLOAT, dims)],
                         [h.make_tensor_value_info("disparity", TensorProto.FLOAT, ["N", 1, "H", "W"])],
                         inits)
    model = h.make_model(graph, opset_imports=[h.make_opsetid("", 13)], producer_name="fogbench tests")
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def pair():
    """A textured 96×64 pair at disparity 5: right(x − 5) = left(x)."""
    rng = np.random.default_rng(4)
    wide = rng.integers(0, 256, (64, 101, 3)).astype(np.uint8)
    return np.ascontiguousarray(wide[:, :96]), np.ascontiguousarray(wide[:, 5:])


def reference(path, left, right):
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    nchw = lambda i: i.astype(np.float32).transpose(2, 0, 1)[None]
    return sess.run(["disparity"], {"left": nchw(left), "right": nchw(right)})[0][0, 0]


def test_onnx_model_equals_onnxruntime(tmp_path):
    net = tmp_path / "sad.onnx"
    stereo_network(net)
    left, right = pair()
    want = reference(net, left, right)
    # 96×64 is a multiple of 32: the default padding changes nothing.
    got = fogbench.models.load(f"onnx:{net}").predict(left, right)
    assert got.shape == (64, 96)
    np.testing.assert_allclose(got, want, atol=1e-4)
    # A matcher that works: the shift is found inside the image.
    assert np.abs(got[8:-8, 16:-8] - 5).mean() < 0.5
    lp, rp, out = tmp_path / "l.png", tmp_path / "r.png", tmp_path / "d.pfm"
    write_png(lp, left)
    write_png(rp, right)
    cli("predict", "--model", f"onnx:{net}", "--left", lp, "--right", rp, "--out", out)
    np.testing.assert_allclose(pngio.read_pfm(str(out)), want, atol=1e-4)


def test_onnx_padding_matches_onnxruntime_on_the_padded_pair(tmp_path):
    """A 90×60 pair is padded to 96×64 replicating the border (RAFT-Stereo's padder), then
    cropped: the same as onnxruntime on the pair padded that way."""
    net = tmp_path / "sad.onnx"
    stereo_network(net)
    left, right = pair()
    left, right = left[:60, :90], right[:60, :90]
    pad = lambda i: np.pad(i, ((2, 2), (3, 3), (0, 0)), mode="edge")
    want = reference(net, pad(left), pad(right))[2:62, 3:93]
    got = fogbench.models.load(f"onnx:{net}").predict(left, right)
    np.testing.assert_allclose(got, want, atol=1e-4)
    with pytest.raises(Exception, match="no input \"l\""):
        fogbench.models.load(f"onnx:{net},left=l,right=right")
