"""Writes the PSNR / SSIM cross-check fixture of crates/metrics/tests/quality_reference.rs.

Two 8-bit RGB images (a textured "clean" one and a "dehazed" one: hazed, partly recovered,
noisy), and scikit-image's numbers for them:
    peak_signal_noise_ratio(clean, img, data_range=1)
    structural_similarity(clean, img, gaussian_weights=True, sigma=1.5, data_range=1,
                          channel_axis=-1)                       (sample covariances, the default)
    ... and the same with use_sample_covariance=False         (Wang et al. 2004)
Run: python3 quality_fixture.py OUTDIR   (needs numpy, scikit-image, imageio)
"""
import json
import sys

import imageio.v3 as iio
import numpy as np
import skimage
from skimage.metrics import peak_signal_noise_ratio, structural_similarity

out = sys.argv[1]
rng = np.random.default_rng(7)
h, w = 41, 57
y, x = np.mgrid[0:h, 0:w]
clean = np.stack(
    [
        0.5 + 0.4 * np.sin(x / 3.0) * np.cos(y / 5.0),
        0.5 + 0.3 * np.sign(np.sin(x / 4.0 + y / 6.0)),
        np.clip(rng.random((h, w)), 0, 1),
    ],
    axis=-1,
)
t = np.exp(-0.02 * (x + y))[..., None]
img = clean * (0.6 + 0.4 * t) + 0.3 * (1 - t) + 0.05 * rng.standard_normal((h, w, 3))
to8 = lambda a: np.round(np.clip(a, 0, 1) * 255).astype(np.uint8)
c8, i8 = to8(clean), to8(img)
iio.imwrite(f"{out}/clean.png", c8)
iio.imwrite(f"{out}/dehazed.png", i8)
cf, jf = c8 / 255.0, i8 / 255.0
kw = dict(gaussian_weights=True, sigma=1.5, data_range=1.0, channel_axis=-1)
res = {
    "skimage": skimage.__version__,
    "psnr": peak_signal_noise_ratio(cf, jf, data_range=1.0),
    "ssim_sample": structural_similarity(cf, jf, **kw),
    "ssim_population": structural_similarity(cf, jf, use_sample_covariance=False, **kw),
}
with open(f"{out}/quality.json", "w") as f:
    json.dump(res, f, indent=1)
print(res)
