"""The file readers the CLI uses: images as ``uint8``/``uint16`` arrays, disparity files
(PFM, KITTI PNG, Middlebury 2006 PNG ``mb2006:S``, ``.npy``, ``.exr``) as ``float32`` with NaN
where unknown."""

from ._fogbench import read_disparity, read_image

__all__ = ["read_image", "read_disparity"]
