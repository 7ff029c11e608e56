"""The networks, at a size a browser runs at 256x512 in about a second.

All convolutions pad circularly in width (the panorama wraps at the seam; written as a `cat` of
edge columns, which tract runs) and with zeros in height. Downsampling is a 4x4 stride-2
convolution, upsampling nearest 2x followed by a 3x3 convolution.

- `DepthNet` (G_D): U-Net over the image and the layout depth of the fitted room (drawn by
  pnvs-core); it predicts a residual in log space over that prior, so walls, floor and ceiling
  come out exact where the layout is right and the net only has to put furniture in front of
  them (and correct the layout where it is off).
  With `free_floor` it also reads the free-floor depth (`free_floor_depth`): the room's depth
  with every column's visible floor ended where G_L sees it end, and an upright face standing on
  that contact line.
- `LayoutNet` (G_L): LayoutNet-style encoder with a boundary decoder (B: wall-wall,
  ceiling-wall, floor-wall) and a corner decoder (C) that reads the boundary decoder's features;
  with `free_floor`, a third head on the boundary decoder marks the free floor (the floor seen
  from the camera before anything stands on it, a step per column).
- `FeatureNet` (G_F): ResNet blocks; its output F_s starts with the image itself and a constant
  channel (after splatting they are the warped colours and the coverage), then learned channels.
- `Upsample`: the paper's Conv(Upsample(F_s)); the image and coverage channels pass through.
- `SynthesisNet` (G_S): EdgeConnect-like encoder, dilated residual blocks, decoder with skips;
  predicts a correction of a base image: the warped colours with their holes filled by a fixed,
  differentiable push-pull pyramid (`fill_holes`), so at the start it is already the classical
  geometric method and training only has to improve on it.
- `PatchDiscriminator`: a 70x70-style patch discriminator with spectral norm.
"""

import math

import torch
import torch.nn.functional as F
from torch import nn

PASSTHROUGH = 4  # image (3) and coverage (1) channels at the front of F_s


def wrap(x, p):
    """Circular padding in width."""
    if p == 0:
        return x
    return torch.cat((x[..., -p:], x, x[..., :p]), dim=-1)


class Conv(nn.Module):
    """Convolution with panorama padding (circular in width, zeros in height, which the
    convolution pads itself), optionally followed by LeakyReLU."""

    def __init__(self, cin, cout, k=3, stride=1, dilation=1, act=True):
        super().__init__()
        self.p = dilation * (k - 1) // 2 if stride == 1 else (k - stride) // 2
        self.conv = nn.Conv2d(cin, cout, k, stride=stride, dilation=dilation, padding=(self.p, 0))
        self.act = act

    def forward(self, x):
        x = self.conv(wrap(x, self.p))
        return F.leaky_relu(x, 0.2) if self.act else x


def up(x):
    return F.interpolate(x, scale_factor=2.0, mode="nearest")


class Encoder(nn.Module):
    """Stem at full resolution, then one 4x4 stride-2 conv and one 3x3 conv per level."""

    def __init__(self, cin, widths):
        super().__init__()
        self.stem = Conv(cin, widths[0])
        self.levels = nn.ModuleList(
            nn.Sequential(Conv(a, b, k=4, stride=2), Conv(b, b)) for a, b in zip(widths, widths[1:])
        )

    def forward(self, x):
        skips = [self.stem(x)]
        for level in self.levels:
            skips.append(level(skips[-1]))
        return skips


class Decoder(nn.Module):
    """Nearest 2x + 3x3 conv over the concatenated skip, level by level back to full resolution."""

    def __init__(self, widths, extra=None):
        super().__init__()
        extra = extra or [0] * len(widths)
        self.widths = list(widths)
        self.levels = nn.ModuleList(
            Conv(widths[i + 1] + widths[i] + extra[i], widths[i]) for i in range(len(widths) - 1)
        )

    def level(self, i, x, rest):
        """Level `i` over the coarser output `x` and the full-resolution `rest` (skip, extras)."""
        return self.levels[i](torch.cat((up(x), rest), dim=1))

    def forward(self, skips, extras=None):
        x = skips[-1]
        outs = []
        for i in reversed(range(len(self.levels))):
            rest = skips[i] if extras is None else torch.cat((skips[i], extras[i]), dim=1)
            x = self.level(i, x, rest)
            outs.append(x)
        return x, outs[::-1]


DEPTH_WIDTHS = (8, 16, 32, 64, 96)


class DepthNet(nn.Module):
    """G_D: image (N, 3, H, W) in [0, 1] and layout depth (N, 1, H, W), metres -> distance
    (N, 1, H, W), metres: `layout * exp(residual)`. The residual head starts at zero, so an
    untrained G_D returns the layout depth. `blocks` residual blocks at the coarsest level start
    as the identity (their last convolution at zero). With `room_trust` it also reads a map
    (N, 1, H, W) that is 1 where the room is given (a layout file, a person's correction) and
    to be followed, 0 where it is the estimate G_D corrects; it is the last input channel, so a
    G_D without it widens to one with it that computes the same function."""

    def __init__(self, widths=DEPTH_WIDTHS, free_floor=False, blocks=0, room_trust=False):
        super().__init__()
        self.free_floor = free_floor
        self.room_trust = room_trust
        self.encoder = Encoder(4 + int(free_floor) + int(room_trust), widths)
        self.blocks = nn.Sequential(*[ResBlock(widths[-1]) for _ in range(blocks)])
        for block in self.blocks:
            nn.init.zeros_(block.b.conv.weight)
            nn.init.zeros_(block.b.conv.bias)
        self.decoder = Decoder(widths)
        self.head = Conv(widths[0], 1, act=False)
        nn.init.zeros_(self.head.conv.weight)
        nn.init.zeros_(self.head.conv.bias)

    def forward(self, image, layout_depth, floor_depth=None, trust=None):
        log_prior = torch.log(layout_depth.clamp(0.05, 100.0))
        inputs = [image, log_prior - 1.0]
        if self.free_floor:
            inputs.append(torch.log(floor_depth.clamp(0.05, 100.0)) - 1.0)
        if self.room_trust:
            inputs.append(trust.to(image.dtype))
        skips = self.encoder(torch.cat(inputs, dim=1))
        skips[-1] = self.blocks(skips[-1])
        x, _ = self.decoder(skips)
        return torch.exp(log_prior + self.head(x).clamp(-3.0, 3.0))


def widen_depth(net, weights, widths):
    """Copies the state `weights` of a G_D with the level `widths` into the wider (or as wide)
    G_D `net`, so that `net` computes the same function: each convolution keeps the old weights
    for the old channels, its new input channels get zero weights and its new output channels
    keep their initialization (they feed only zero weights, and learn from there). A decoder
    level's input is [upsampled coarser level, skip], so the new channels of each part sit after
    that part's old ones. Weights `net` has and `weights` lacks (new residual blocks) keep their
    initialization. Returns how many tensors were copied."""
    new = net.decoder.widths
    if len(new) != len(widths) or any(a < b for a, b in zip(new, widths)):
        raise ValueError(f"G_D widths {tuple(new)} do not widen {tuple(widths)}")
    copied = 0
    with torch.no_grad():
        for key, param in net.state_dict().items():
            w = weights.get(key)
            if w is None:
                continue
            if w.dim() == 4:
                old_in = torch.arange(w.shape[1])
                if key.startswith("decoder.levels."):
                    i = int(key.split(".")[2])
                    coarse = torch.arange(widths[i + 1])
                    skip = torch.arange(widths[i]) + new[i + 1]
                    old_in = torch.cat((coarse, skip))
                fresh = param.clone()
                param.zero_()
                param[w.shape[0]:] = fresh[w.shape[0]:]
                param[: w.shape[0], old_in] = w
            else:
                param[: w.shape[0]] = w
            copied += 1
    return copied


class LayoutNet(nn.Module):
    """G_L: image -> boundary map B (N, 3, H, W) and corner map C (N, 1, H, W), both in (0, 1);
    with `free_floor` also the free-floor mask (N, 1, H, W) in (0, 1)."""

    def __init__(self, widths=(8, 16, 32, 64, 96), free_floor=False):
        super().__init__()
        self.free_floor = free_floor
        self.encoder = Encoder(3, widths)
        self.boundary = Decoder(widths)
        self.corner = Decoder(widths, extra=list(widths[:-1]) + [0])
        self.boundary_head = Conv(widths[0], 3, act=False)
        self.corner_head = Conv(widths[0], 1, act=False)
        for head in (self.boundary_head, self.corner_head):
            nn.init.constant_(head.conv.bias, -3.0)
        if free_floor:
            self.floor_head = Conv(widths[0], 1, act=False)

    def logits(self, image):
        """Logits of B, C and (with `free_floor`, else None) the free-floor mask."""
        skips = self.encoder(image)
        xb, outs = self.boundary(skips)
        xc, _ = self.corner(skips, outs)
        floor = self.floor_head(xb) if self.free_floor else None
        return self.boundary_head(xb), self.corner_head(xc), floor

    def forward(self, image, logits=False):
        b, c, f = self.logits(image)
        if not logits:
            b, c = torch.sigmoid(b), torch.sigmoid(c)
            f = None if f is None else torch.sigmoid(f)
        return (b, c) if f is None else (b, c, f)


class ResBlock(nn.Module):
    def __init__(self, c, dilation=1):
        super().__init__()
        self.a = Conv(c, c, dilation=dilation)
        self.b = Conv(c, c, dilation=dilation, act=False)

    def forward(self, x):
        return x + self.b(self.a(x))


class FeatureNet(nn.Module):
    """G_F: image -> F_s (N, C, H, W) = [image, 1, learned C - 4 channels]."""

    def __init__(self, channels=16, width=12, blocks=2):
        super().__init__()
        self.stem = Conv(3, width)
        self.blocks = nn.Sequential(*[ResBlock(width) for _ in range(blocks)])
        self.out = Conv(width, channels - PASSTHROUGH, act=False)
        self.channels = channels

    def forward(self, image):
        ones = torch.ones_like(image[:, :1])
        return torch.cat((image, ones, self.out(self.blocks(self.stem(image)))), dim=1)


class Upsample(nn.Module):
    """F_s' = Conv(Upsample(F_s)) at 2x; the image and coverage channels are upsampled only."""

    def __init__(self, channels=16, upsampled=False):
        """`upsampled`: the input is already the nearest 2x upsampling of F_s (the exported file:
        pnvs-core upsamples, exactly and faster than an ONNX Resize); the weights are the same."""
        super().__init__()
        self.upsampled = upsampled
        self.conv = Conv(channels, channels - PASSTHROUGH, act=False)

    def forward(self, features):
        x = features if self.upsampled else up(features)
        return torch.cat((x[:, :PASSTHROUGH], self.conv(x)), dim=1)


def fill_holes(colour, coverage, levels=6, eps=1e-6):
    """Push-pull hole filling of premultiplied colours (`colour` = coverage x colour, as the splat
    leaves the image channels): average-pool both down `levels` times, then from the coarsest
    level up replace each pixel by its own estimate where it is covered and by the coarser
    estimate where it is not (blend `clamp(2 coverage, 0, 1)`). Fixed (no weights)."""
    pyramid = [(colour, coverage)]
    for _ in range(levels):
        c, w = pyramid[-1]
        if c.shape[-2] < 2:
            break
        pyramid.append((F.avg_pool2d(c, 2), F.avg_pool2d(w, 2)))
    c, w = pyramid[-1]
    estimate = c / (w + eps)
    for c, w in reversed(pyramid[:-1]):
        a = torch.clamp(2.0 * w, 0.0, 1.0)
        estimate = a * (c / (w + eps)) + (1.0 - a) * up(estimate)
    return estimate


class SynthesisNet(nn.Module):
    """G_S: F_t (N, C, H, W), B_t (N, 3, H, W), C_t (N, 1, H, W) -> I_t (N, 3, H, W) in [0, 1].

    With `layout=False` the layout inputs are ignored (the ablation without the layout prior; the
    exported graph still takes them so every model has the same interface).
    """

    def __init__(self, channels=16, widths=(16, 32, 64, 96), blocks=4, layout=True):
        super().__init__()
        self.layout = layout
        self.encoder = Encoder(channels + (4 if layout else 0), widths)
        self.blocks = nn.Sequential(*[ResBlock(widths[-1], dilation=2) for _ in range(blocks)])
        self.decoder = Decoder(widths)
        self.head = Conv(widths[0], 3, act=False)
        nn.init.zeros_(self.head.conv.weight)
        nn.init.zeros_(self.head.conv.bias)

    def forward(self, features, boundary, corner):
        x = torch.cat((features, boundary, corner), dim=1) if self.layout else features
        skips = self.encoder(x)
        skips[-1] = self.blocks(skips[-1])
        y, _ = self.decoder(skips)
        base = fill_holes(features[:, :3], features[:, 3:PASSTHROUGH])
        return torch.clamp(base + self.head(y), 0.0, 1.0)


class PatchDiscriminator(nn.Module):
    """Patch discriminator on (image, B_t, C_t): real/fake logits per patch."""

    def __init__(self, cin=7, widths=(32, 64, 128)):
        super().__init__()
        layers = []
        for a, b in zip((cin,) + tuple(widths[:-1]), widths):
            layers.append(nn.utils.parametrizations.spectral_norm(nn.Conv2d(a, b, 4, stride=2, padding=1)))
            layers.append(nn.LeakyReLU(0.2))
        layers.append(nn.Conv2d(widths[-1], 1, 3, padding=1))
        self.net = nn.Sequential(*layers)

    def forward(self, x):
        return self.net(x)


class Encoders(nn.Module):
    """`encoder.onnx`: image (1, 3, H, W) -> features, boundary, corner and, with a free-floor
    G_L, the free-floor mask (G_F and G_L: what does not depend on the room)."""

    def __init__(self, layout, features):
        super().__init__()
        self.layout, self.features = layout, features

    def forward(self, image):
        return (self.features(image), *self.layout(image))


def free_floor_rows(mask):
    """Where each column's free floor ends, in continuous image rows: `H` less the mask's sum
    over the lower half (the mask is a step per column, floor below). (N, 1, H, W) -> (N, W).
    pnvs-core's `free_floor::rows` computes the same."""
    h = mask.shape[2]
    return h - torch.nan_to_num(mask[:, 0, h // 2:, :], nan=0.0).clamp(0.0, 1.0).sum(dim=1)


def free_floor_depth(layout_depth, rows, camera_height, min_floor=0.5):
    """The free-floor depth: `layout_depth` (N, 1, H, W) with, in each column whose free floor
    ends at row `rows` (N, W) below the horizon, an upright face at the floor distance of that
    row, `h / tan(-latitude)`, wherever it is nearer than the room; columns with less than
    `min_floor` rows of free floor keep the room (the object's foot is not seen).
    `camera_height` (N,), metres. pnvs-core's `free_floor::depth` computes the same."""
    n, _, h, w = layout_depth.shape
    dev = layout_depth.device
    v = torch.arange(h, device=dev, dtype=torch.float32) + 0.5
    lat = (0.5 - v / h) * math.pi
    lat_b = (0.5 - rows / h) * math.pi
    seen = (h - rows >= min_floor) & (lat_b < -1e-3)
    rho = camera_height.view(n, 1) / torch.tan(-lat_b).clamp(min=1e-3)
    face = rho.view(n, 1, 1, w) / torch.cos(lat).clamp(min=1e-3).view(1, 1, h, 1)
    above = (v.view(1, 1, h, 1) < rows.view(n, 1, 1, w)) & (v.view(1, 1, h, 1) > h / 2)
    stand = above & seen.view(n, 1, 1, w)
    return torch.where(stand, torch.minimum(layout_depth, face), layout_depth)


def flops(module, *inputs):
    """Multiply-accumulates x 2 of the convolutions in one forward pass."""
    total = [0]

    def hook(m, inp, out):
        k = m.weight[0].numel()
        total[0] += 2 * k * out.numel()

    handles = [m.register_forward_hook(hook) for m in module.modules() if isinstance(m, nn.Conv2d)]
    with torch.no_grad():
        module(*inputs)
    for h in handles:
        h.remove()
    return total[0]
