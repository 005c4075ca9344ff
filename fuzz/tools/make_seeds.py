#!/usr/bin/env python3
"""Hand-made seed variants (no numpy needed): PFM byte orders and channel counts, NumPy
dtypes / orders / shapes, .npz archives, calibration and manifest texts.
Usage: make_seeds.py <out-dir>   (writes <out>/<target>/...)"""
import os, struct, sys, zipfile, io

out = sys.argv[1]


def put(target, name, data):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


W, H = 5, 3
vals = [float(i) / 2 for i in range(W * H)]
vals[4] = float("inf")

# PFM: grey little-endian, grey big-endian, colour (flow-style), +inf marks invalid.
put("pfm", "grey-le.pfm", f"Pf\n{W} {H}\n-1.0\n".encode() + struct.pack(f"<{W*H}f", *vals))
put("pfm", "grey-be.pfm", f"Pf\n{W} {H}\n1.0\n".encode() + struct.pack(f">{W*H}f", *vals))
put("pfm", "rgb-le.pfm", f"PF\n{W} {H}\n-1.0\n".encode() + struct.pack(f"<{3*W*H}f", *(vals * 3)))
put("pfm", "comment.pfm", f"Pf\n# c\n{W} {H}\n-1\n".encode() + struct.pack(f"<{W*H}f", *vals))


def npy(descr, shape, payload, fortran=False, version=1):
    d = "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (
        descr, "True" if fortran else "False", repr(tuple(shape)))
    pre = 10 if version == 1 else 12
    pad = (64 - (pre + len(d) + 1) % 64) % 64
    d = d + " " * pad + "\n"
    head = b"\x93NUMPY" + bytes([version, 0])
    head += struct.pack("<H" if version == 1 else "<I", len(d))
    return head + d.encode("latin1") + payload


f4 = struct.pack(f"<{W*H}f", *vals)
arrays = {
    "f4.npy": npy("<f4", (H, W), f4),
    "f4-1hw.npy": npy("<f4", (1, H, W), f4),
    "f4-hw1.npy": npy("<f4", (H, W, 1), f4),
    "f4-be.npy": npy(">f4", (H, W), struct.pack(f">{W*H}f", *vals)),
    "f4-fortran.npy": npy("<f4", (W, H), f4, fortran=True),
    "f8.npy": npy("<f8", (H, W), struct.pack(f"<{W*H}d", *vals)),
    "f2.npy": npy("<f2", (H, W), struct.pack(f"<{W*H}e", *[1.0] * (W * H))),
    "u2.npy": npy("<u2", (H, W), struct.pack(f"<{W*H}H", *range(W * H))),
    "u1.npy": npy("|u1", (H, W), bytes(range(W * H))),
    "i4.npy": npy("<i4", (H, W), struct.pack(f"<{W*H}i", *range(W * H))),
    "b1.npy": npy("|b1", (H, W), bytes([0, 1] * 7 + [1])),
    "f4-1d.npy": npy("<f4", (W * H,), f4),
    "f4-v2.npy": npy("<f4", (H, W), f4, version=2),
}
for n, b in arrays.items():
    put("npy", n, b)
for n, comp in [("stored.npz", zipfile.ZIP_STORED), ("deflated.npz", zipfile.ZIP_DEFLATED)]:
    bio = io.BytesIO()
    with zipfile.ZipFile(bio, "w", comp) as z:
        z.writestr("arr_0.npy", arrays["f4.npy"])
        z.writestr("arr_1.npy", arrays["u2.npy"])
    put("npy", n, bio.getvalue())

# Calibration variants (the real files are copied by campaign seeding as well).
put("calib", "kitti2012-min.txt", "P0: 7.0e+02 0 6.0e+02 0 0 7.0e+02 1.8e+02 0 0 0 1 0\n"
    "P1: 7.0e+02 0 6.0e+02 -3.8e+02 0 7.0e+02 1.8e+02 0 0 0 1 0\n"
    "P2: 7.0e+02 0 6.0e+02 4.5e+01 0 7.0e+02 1.8e+02 -1e-01 0 0 1 3e-03\n"
    "P3: 7.0e+02 0 6.0e+02 -3.3e+02 0 7.0e+02 1.8e+02 2e+00 0 0 1 3e-03\n")
put("calib", "kitti2015-min.txt", "calib_time: 09-Jan-2012 13:57:47\n"
    "P_rect_00: 7.2e+02 0 6.0e+02 0 0 7.2e+02 1.7e+02 0 0 0 1 0\n"
    "P_rect_01: 7.2e+02 0 6.0e+02 -3.8e+02 0 7.2e+02 1.7e+02 0 0 0 1 0\n"
    "P_rect_02: 7.2e+02 0 6.0e+02 4.4e+01 0 7.2e+02 1.7e+02 2e-01 0 0 1 2e-03\n"
    "P_rect_03: 7.2e+02 0 6.0e+02 -3.3e+02 0 7.2e+02 1.7e+02 -3e+00 0 0 1 -4e-03\n")
put("calib", "middlebury-min.txt", "cam0=[1758.23 0 953.34; 0 1758.23 552.29; 0 0 1]\n"
    "cam1=[1758.23 0 953.34; 0 1758.23 552.29; 0 0 1]\n"
    "doffs=0\nbaseline=111.53\nwidth=1920\nheight=1080\nndisp=290\nisint=0\nvmin=75\nvmax=262\n")
put("calib", "eth3d-min.txt", "cam0=[541.764 0 553.869; 0 541.764 232.396; 0 0 1]\n"
    "cam1=[541.764 0 553.869; 0 541.764 232.396; 0 0 1]\nbaseline=59.9\nwidth=942\nheight=489\n")

# Manifest / journal rows (17 fields; 16 for older manifests).
hdr = ("sample_id,out_left,out_right,beta,visibility_m,airlight_r,airlight_g,airlight_b,sky,"
       "seed,options,right_disparity,focal,baseline,sha256_left,sha256_right,sha256_inputs\n")
sha = "ab" * 32
row = f"s0,left/s0.png,right/s0.png,0.05,60,0.8,0.8,0.8,far,7,\"ray,linear\",warp,721.5,0.54,{sha},{sha},{sha}\n"
row2 = f"\"a,\"\"b\nc\",l.png,r.png,0.1,30,1,1,1,far,1,x,none,1,1,{sha},{sha},{sha}\n"
put("manifest", "manifest.csv", hdr + row + row2)
put("manifest", "old.csv", hdr.rsplit(",", 1)[0] + "\n" + row.rsplit(",", 1)[0] + "\n")
put("manifest", "journal-torn.csv", row + row2 + row[:40])
