"""Disparity and depth metrics under the exact protocol of each devkit.

:func:`evaluate` scores one frame and returns the dict ``fogbench eval --json`` prints (the
same keys, the same values); :class:`Accumulator` scores frames one at a time and aggregates
them as the protocol does, so a validation loop gets KITTI's pooled D1 (counts summed over
frames, not rates averaged) without holding the frames. :func:`protocols` lists the names.

Ground truth uses NaN (or ±inf) for unknown pixels, as :mod:`fogbench.io` and
:mod:`fogbench.datasets` return it; under the KITTI and DrivingStereo protocols a 0 is unknown
as well (their devkits' ``D_gt > 0``), so a KITTI PNG divided by 256 can be passed as is.
"""

from ._fogbench import Accumulator, evaluate, protocols

__all__ = ["evaluate", "Accumulator", "protocols"]
