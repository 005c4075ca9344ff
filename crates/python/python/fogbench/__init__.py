"""fogbench on numpy arrays: physically based, stereo-consistent fog, devkit-exact disparity
metrics, stereo datasets in their native layouts and fogbench's models — the same code and the
same results as the ``fogbench`` command line.

>>> import fogbench
>>> foggy_left, foggy_right = fogbench.fog(left, right, disp_left, focal=721.5, baseline=0.54,
...                                        visibility=40)
>>> sampler = fogbench.FogSampler("dssmd-kitti", seed=7)        # as ``fogbench synth --seed 7``
>>> fogbench.metrics.evaluate(pred, gt, protocol="kitti2015")["d1"]

Submodules: :mod:`fogbench.metrics`, :mod:`fogbench.datasets`, :mod:`fogbench.models`,
:mod:`fogbench.io`. Every call releases the GIL while it works (a ``DataLoader``'s worker
threads fog in parallel) and raises ``ValueError``, ``TypeError``, ``FileNotFoundError`` or
``OSError`` with the library's message.
"""

from ._fogbench import FogSampler, __version__, fog, imagenet_c_fog
from . import datasets, io, metrics, models

__all__ = ["fog", "imagenet_c_fog", "FogSampler", "metrics", "datasets", "models", "io", "__version__"]
