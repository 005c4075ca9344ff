#!/usr/bin/env python3
"""Writes tiny torch.save-style .pth seeds (zip + pickle protocol 2) without PyTorch.

Fake `torch` modules stand in for the globals a state dict names, so `pickle` emits the same
opcodes torch.save does: GLOBAL torch._utils _rebuild_tensor_v2, persistent ids
('storage', torch.FloatStorage, key, 'cpu', numel), an OrderedDict at the top.
"""
import collections, io, pickle, struct, sys, types, zipfile, os

torch = types.ModuleType("torch")
utils = types.ModuleType("torch._utils")
sys.modules["torch"] = torch
sys.modules["torch._utils"] = utils


def _rebuild_tensor_v2(*a):
    pass


def _rebuild_parameter(*a):
    pass


for f in (_rebuild_tensor_v2, _rebuild_parameter):
    f.__module__ = "torch._utils"
    setattr(utils, f.__name__, f)
torch._utils = utils


def storage_cls(name):
    c = type(name, (), {})
    c.__module__ = "torch"
    setattr(torch, name, c)
    return c


FloatStorage = storage_cls("FloatStorage")
LongStorage = storage_cls("LongStorage")
HalfStorage = storage_cls("HalfStorage")


class Storage:
    def __init__(self, cls, key, numel):
        self.cls, self.key, self.numel = cls, key, numel


class Tensor:
    def __init__(self, storage, offset, shape, param=False):
        self.storage, self.offset, self.shape, self.param = storage, offset, shape, param

    def __reduce__(self):
        stride, s = [], 1
        for d in reversed(self.shape):
            stride.insert(0, s)
            s *= d
        t = (_rebuild_tensor_v2, (self.storage, self.offset, tuple(self.shape), tuple(stride),
                                  False, collections.OrderedDict()))
        return t


class Param:
    def __init__(self, t):
        self.t = t

    def __reduce__(self):
        return (_rebuild_parameter, (self.t, True, collections.OrderedDict()))


class P(pickle.Pickler):
    def persistent_id(self, obj):
        if isinstance(obj, Storage):
            return ("storage", obj.cls, obj.key, "cpu", obj.numel)
        return None


def write(path, top, blobs, compress=zipfile.ZIP_STORED):
    buf = io.BytesIO()
    P(buf, protocol=2).dump(top)
    with zipfile.ZipFile(path, "w", compress) as z:
        z.writestr("archive/data.pkl", buf.getvalue())
        for k, b in blobs.items():
            z.writestr(f"archive/data/{k}", b)
        z.writestr("archive/version", "3\n")


out = sys.argv[1]
os.makedirs(out, exist_ok=True)
s0 = Storage(FloatStorage, "0", 6)
s1 = Storage(LongStorage, "1", 1)
s2 = Storage(HalfStorage, "2", 4)
blobs = {
    "0": struct.pack("<6f", *[0.5, -1, 2, 3, 4, 5]),
    "1": struct.pack("<q", 7),
    "2": struct.pack("<4e", 1, 2, 3, 4),
}
sd = collections.OrderedDict()
sd["module.fnet.conv1.weight"] = Tensor(s0, 0, [2, 3])
sd["module.fnet.conv1.bias"] = Tensor(s0, 1, [2])
sd["module.bn.num_batches_tracked"] = Tensor(s1, 0, [])
sd["module.half"] = Tensor(s2, 0, [2, 2])
write(f"{out}/plain.pth", sd, blobs)
write(f"{out}/wrapped.pth", {"state_dict": sd, "epoch": 3, "name": "x", "lr": 0.1}, blobs,
      zipfile.ZIP_DEFLATED)
write(f"{out}/param.pth", {"model": collections.OrderedDict(w=Param(Tensor(s0, 0, [3, 2])))}, blobs)
for f in sorted(os.listdir(out)):
    print(f, os.path.getsize(f"{out}/{f}"))
