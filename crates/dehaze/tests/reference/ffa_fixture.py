"""Writes the FFA-Net parity fixture of crates/dehaze/tests/ffa_parity.rs from the official code.

    python3 ffa_fixture.py FFA_NET_CHECKOUT OUTDIR

FFA_NET_CHECKOUT is a clone of zhilin007/FFA-Net (net/models/FFA.py is imported unchanged).
The network is FFA(gps=3, blocks=1) with PyTorch's default (random) initialisation under
torch.manual_seed(0); its state dict goes to ffa-random.pth, a random input in [0, 1] and the
network's output to input.f32 / output.f32 (little-endian float32, NCHW), their shapes to
shapes.txt.
"""
import sys

import torch

sys.path.insert(0, f"{sys.argv[1]}/net/models")
from FFA import FFA  # noqa: E402

out = sys.argv[2]
torch.manual_seed(0)
net = FFA(gps=3, blocks=1).eval()
x = torch.rand(1, 3, 20, 28)
with torch.no_grad():
    y = net(x)
torch.save(net.state_dict(), f"{out}/ffa-random.pth")
x.numpy().astype("<f4").tofile(f"{out}/input.f32")
y.numpy().astype("<f4").tofile(f"{out}/output.f32")
with open(f"{out}/shapes.txt", "w") as f:
    f.write(f"{list(x.shape)}\n{list(y.shape)}\ntorch {torch.__version__}\n")
print(y.abs().max().item(), y.mean().item())
