"""Rewrites of trained networks into equivalent graphs with fewer operations, for export.

The training graphs (`nets`) are written for clarity; two of their patterns cost an inference
engine more than they need to:

- **Downsampling** (`Conv(k=4, stride=2)`): a 4x4 stride-2 convolution over the padded input is a
  2x2 stride-1 convolution over its space-to-depth rearrangement (every 2x2 block of pixels
  becomes 4 channels), with the same weights reordered. The products and sums are the same; the
  2x2 form is a dense matrix product where the strided one gathers.
- **Upsampling then convolving** (a `Decoder` level: nearest 2x, concatenation with the skip, 3x3
  convolution): a 3x3 convolution over a nearest-upsampled map is, for each of the four output
  phases (even/odd row, even/odd column), a 2x2 convolution over the low-resolution map whose
  taps are sums of the 3x3 taps (sub-pixel convolution, Shi et al. 2016). So the level becomes
  one 2x2 convolution at low resolution with 4x the output channels, a depth-to-space
  interleave, plus the 3x3 convolution of the skip alone: 2.25x fewer multiply-adds for the
  upsampled part, and no upsampled or concatenated full-resolution tensor.

Both rewrites keep the circular padding in width and the zero padding in height. The results
equal the training graphs' up to float rounding (the summed taps): `lower` returns a network
computing the same function, in the dtype of the one it is given, which `export` writes.
"""

import copy

import torch
import torch.nn.functional as F
from torch import nn

from . import nets

# Rows (or columns) of the 3x3 kernel each of the two 2x2 taps sums, for the even (0) and odd (1)
# output phase: an even output row 2i sees the upsampled rows 2i-1, 2i, 2i+1, that is the
# low-resolution rows i-1, i, i (taps {0}, {1, 2}); an odd one 2i+1 sees i, i, i+1 ({0, 1}, {2}).
PHASE_TAPS = torch.tensor([[[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]], [[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]])


def pad(x):
    """The panorama padding of one pixel: circular in width, zeros in height."""
    return F.pad(nets.wrap(x, 1), (0, 0, 1, 1))


class Down(nn.Module):
    """A 4x4 stride-2 `nets.Conv` (padding 1) as space-to-depth and a 2x2 convolution."""

    def __init__(self, conv):
        super().__init__()
        assert conv.conv.kernel_size == (4, 4) and conv.conv.stride == (2, 2) and conv.p == 1
        w = conv.conv.weight.detach()
        o, c = w.shape[:2]
        # w[o, c, 2a + dy, 2b + dx] -> w2[o, 4c + 2dy + dx, a, b] (pixel_unshuffle's channel order)
        w2 = w.reshape(o, c, 2, 2, 2, 2).permute(0, 1, 3, 5, 2, 4).reshape(o, 4 * c, 2, 2)
        self.conv = nn.Conv2d(4 * c, o, 2, dtype=w.dtype)
        self.conv.weight.data.copy_(w2)
        self.conv.bias.data.copy_(conv.conv.bias.detach())
        self.act = conv.act

    def forward(self, x):
        x = self.conv(F.pixel_unshuffle(pad(x), 2))
        return F.leaky_relu(x, 0.2) if self.act else x


class UpLevel(nn.Module):
    """A `Decoder` level, conv(cat(up(x), rest)), as the sub-pixel convolution of `x` (the four
    output phases of the upsampled part, at low resolution) plus the 3x3 convolution of `rest`."""

    def __init__(self, conv, upsampled_channels):
        super().__init__()
        k = conv.conv
        assert k.kernel_size == (3, 3) and k.stride == (1, 1) and k.dilation == (1, 1) and conv.p == 1
        w = k.weight.detach()
        o, cx = w.shape[0], upsampled_channels
        # phases[o, py, px, c, a, b] = sum_kl taps[py][a, k] w[o, c, k, l] taps[px][b, l]
        taps = PHASE_TAPS.to(w.dtype)
        phases = torch.einsum("pak,ockl,qbl->opqcab", taps, w[:, :cx], taps)
        self.up = nn.Conv2d(cx, 4 * o, 2, bias=False, dtype=w.dtype)
        self.up.weight.data.copy_(phases.reshape(4 * o, cx, 2, 2))
        self.rest = nn.Conv2d(w.shape[1] - cx, o, 3, dtype=w.dtype)
        self.rest.weight.data.copy_(w[:, cx:])
        self.rest.bias.data.copy_(k.bias.detach())
        self.out_channels = o
        self.act = conv.act

    def forward(self, x, rest):
        n, _, h, w = x.shape
        o = self.out_channels
        y = self.up(pad(x))  # (n, 4o, h + 1, w + 1): phase (py, px) starts at row py, column px
        y = y.reshape(n, o, 2, 2, h + 1, w + 1)
        phases = [y[:, :, py, px, py:py + h, px:px + w] for py in (0, 1) for px in (0, 1)]
        up = F.pixel_shuffle(torch.stack(phases, dim=2).reshape(n, 4 * o, h, w), 2)
        z = up + self.rest(pad(rest))
        return F.leaky_relu(z, 0.2) if self.act else z


class Decoder(nets.Decoder):
    """`nets.Decoder` with every level an `UpLevel` (the same `forward`)."""

    def __init__(self, decoder):
        nn.Module.__init__(self)
        self.widths = decoder.widths
        self.levels = nn.ModuleList(
            UpLevel(level, upsampled) for level, upsampled in zip(decoder.levels, decoder.widths[1:])
        )

    def level(self, i, x, rest):
        return self.levels[i](x, rest)


def lower(module):
    """A copy of `module` (any of `nets`' networks, or a module holding them) with every
    downsampling convolution a `Down` and every `nets.Decoder` a lowered `Decoder`."""
    module = copy.deepcopy(module)

    def visit(m):
        for name, child in m.named_children():
            if isinstance(child, nets.Decoder) and not isinstance(child, Decoder):
                setattr(m, name, Decoder(child))
            elif isinstance(child, nets.Encoder):
                for level in child.levels:
                    level[0] = Down(level[0])
            else:
                visit(child)

    visit(module)
    return module


def unlower(weights):
    """The training networks' weights (`name -> tensor`, as `init_from_onnx` reads them) from a
    lowered export's initializers: every 2x2 kernel (only `Down` has them) back to its 4x4
    stride-2 form, and every `UpLevel`'s `up` and `rest` back to the level's 3x3 convolution.
    The inverse of the sub-pixel taps is a least-squares solve of their 16 sums for the 9 taps,
    exact up to float rounding (every tap appears alone in one of the sums). Weights of the
    training form pass through unchanged."""
    out = {}
    sums = torch.einsum("pak,qbl->pqabkl", PHASE_TAPS, PHASE_TAPS).reshape(16, 9)
    for name, w in weights.items():
        if name.endswith(".up.weight"):
            base = name[: -len(".up.weight")]
            rest = weights[base + ".rest.weight"]
            o, c = rest.shape[0], w.shape[1]
            # w[4o', c, a, b] with o' = (o, py, px) -> rows (py, px, a, b), columns (o, c)
            rhs = w.reshape(o, 2, 2, c, 2, 2).permute(1, 2, 4, 5, 0, 3).reshape(16, o * c)
            taps = torch.linalg.lstsq(sums.to(w.dtype), rhs).solution
            out[base + ".conv.weight"] = torch.cat((taps.reshape(3, 3, o, c).permute(2, 3, 0, 1), rest), 1)
        elif name.endswith(".rest.weight"):
            continue
        elif name.endswith(".rest.bias"):
            out[name[: -len(".rest.bias")] + ".conv.bias"] = w
        elif w.dim() == 4 and w.shape[2:] == (2, 2):
            o, c4 = w.shape[:2]
            out[name] = w.reshape(o, c4 // 4, 2, 2, 2, 2).permute(0, 1, 4, 2, 5, 3).reshape(o, c4 // 4, 4, 4)
        else:
            out[name] = w
    return out
