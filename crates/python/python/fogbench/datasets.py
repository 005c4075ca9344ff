"""Stereo datasets in their native layouts (SceneFlow, KITTI 2012/2015, Middlebury 2014/2006,
ETH3D, PixelAccurateDepth, DrivingStereo, FlyingShapes), read as fogbench reads them.

>>> ds = fogbench.datasets.open("data/kitti2015")          # layout detected
>>> len(ds), ds.layout
>>> s = ds[0]                                               # or ds["000046_10"]
>>> s["left"].dtype, s["disp_left"].shape, s["calibration"]["focal"]

A sample is a dict: ``id``, ``left`` and ``right`` (``uint8`` or ``uint16`` as the files are,
H×W×3 or H×W), ``disp_left``, ``disp_right`` and ``disp_left_noc`` (H×W ``float32``, NaN where
unknown, or None), ``noc_mask``, ``all_mask`` and ``foreground`` (H×W ``bool`` or None),
``depth_gt`` (metric depth, 0 where unknown, or None), ``calibration`` (a dict with ``focal``,
``baseline``, ``doffs``, ``cx``, ``cy``, ``source``, or None) and ``paths``.
"""

from ._fogbench import Dataset, open

__all__ = ["open", "Dataset"]
