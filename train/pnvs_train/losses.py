"""Losses. The paper's perceptual and style losses need a pretrained VGG-19, which cannot be had
here; they are replaced by SSIM (trainable from scratch), next to L1, the adversarial loss and the
layout-consistency loss."""

import torch
import torch.nn.functional as F


def _gaussian(sigma=1.5, size=11, device=None):
    x = torch.arange(size, dtype=torch.float32, device=device) - (size - 1) / 2
    g = torch.exp(-(x * x) / (2 * sigma * sigma))
    return g / g.sum()


def ssim(a, b, data_range=1.0):
    """Mean SSIM with an 11x11 Gaussian window (sigma 1.5), K1 = 0.01, K2 = 0.03, per channel,
    over the valid (unpadded) window positions; differentiable."""
    c = a.shape[1]
    g = _gaussian(device=a.device).to(a.dtype)
    gx = g.view(1, 1, 1, -1).repeat(c, 1, 1, 1)
    gy = g.view(1, 1, -1, 1).repeat(c, 1, 1, 1)

    def blur(x):
        return F.conv2d(F.conv2d(x, gx, groups=c), gy, groups=c)

    c1 = (0.01 * data_range) ** 2
    c2 = (0.03 * data_range) ** 2
    mu_a, mu_b = blur(a), blur(b)
    saa = blur(a * a) - mu_a * mu_a
    sbb = blur(b * b) - mu_b * mu_b
    sab = blur(a * b) - mu_a * mu_b
    s = ((2 * mu_a * mu_b + c1) * (2 * sab + c2)) / ((mu_a * mu_a + mu_b * mu_b + c1) * (saa + sbb + c2))
    return s.mean()


OBJECT_MARGIN = 0.05
"""How far in front of the true room's layout depth a reading must be to be an object pixel (a
fraction of the layout depth; `pnvs eval-structure` counts object pixels by the same rule)."""


def depth_loss(pred, target, layout=None, w_objects=0.0, berhu=0.0):
    """L1 of log distance over pixels with a reading (target > 0). With `layout` (the true room's
    layout depth) and `w_objects` > 0, object pixels — furniture and clutter, the readings at least
    `OBJECT_MARGIN` in front of the room — weigh `1 + w_objects`: they are few, and they are where
    the layout prior is wrong and G_D has to do the work. With `berhu` > 0 the error is the
    reverse Huber of the log ratio: L1 up to `berhu`, quadratic beyond ((e² + c²) / 2c, continuous
    at c), so a whole object left on the wall behind it costs more than many small errors."""
    valid = target > 0
    if not valid.any():
        return pred.sum() * 0
    error = (torch.log(pred[valid]) - torch.log(target[valid])).abs()
    if berhu > 0.0:
        error = torch.where(error <= berhu, error, (error * error + berhu * berhu) / (2.0 * berhu))
    if layout is None or w_objects == 0.0:
        return error.mean()
    objects = (target < (1.0 - OBJECT_MARGIN) * layout) & (layout > 0)
    weight = 1.0 + w_objects * objects[valid].to(error.dtype)
    return (error * weight).sum() / weight.sum()


def layout_loss(boundary_logits, corner_logits, boundary, corner, corner_weight=10.0):
    """BCE of G_L's logits against boundary and corner maps (LayoutNet), corners up-weighted by
    `corner_weight` where the map is bright (they cover few pixels)."""
    lb = F.binary_cross_entropy_with_logits(boundary_logits, boundary)
    w = 1.0 + (corner_weight - 1.0) * corner
    lc = F.binary_cross_entropy_with_logits(corner_logits, corner, weight=w)
    return lb + lc


def hinge_d(real, fake):
    """Hinge loss of the discriminator."""
    return F.relu(1.0 - real).mean() + F.relu(1.0 + fake).mean()


def hinge_g(fake):
    """Hinge loss of the generator."""
    return -fake.mean()
