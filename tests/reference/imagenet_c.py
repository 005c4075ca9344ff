"""ImageNet-C fog by the `imagecorruptions` package (1.1.2, numpy < 2) against fogbench's:
`np.random.seed(SEED); corrupt(image, corruption_name='fog', severity=S)` on IN must equal
the image fogbench wrote to OURS, pixel for pixel. Prints the count of differing values."""
import sys

import numpy as np
from PIL import Image
from imagecorruptions import corrupt

src, ours, severity, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
image = np.array(Image.open(src))
if image.ndim == 3 and image.shape[2] == 4:
    image = image[..., :3]
np.random.seed(seed)
want = corrupt(image, corruption_name="fog", severity=severity)
got = np.array(Image.open(ours).convert("RGB"))
assert want.shape == got.shape, (want.shape, got.shape)
diff = int((want != got).sum())
print(f"differing {diff} of {want.size} max {int(np.abs(want.astype(int) - got.astype(int)).max())}")
