"""The lowered networks compute what the training ones do, and `unlower` gives their weights back."""

import torch

from pnvs_train import lowering, nets


def randomized(module, seed):
    """`module` with every parameter random (the heads start at zero, which would hide errors),
    scaled by its fan-in so that activations stay of order one: with larger weights they grow
    by layer and every clamped or sigmoid output saturates, which hides errors as well."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in module.parameters():
            fan_in = p[0].numel() if p.dim() > 1 else 100
            p.copy_(torch.randn(p.shape, generator=g) / fan_in**0.5)
    return module.eval()


def cases():
    g = torch.Generator().manual_seed(7)
    image = torch.rand(1, 3, 32, 64, generator=g)
    prior = 1.0 + 4.0 * torch.rand(1, 1, 32, 64, generator=g)
    feats, b, c = torch.rand(1, 16, 32, 64, generator=g), torch.rand(1, 3, 32, 64, generator=g), torch.rand(1, 1, 32, 64, generator=g)
    yield "depth", nets.DepthNet(), (image, prior)
    yield "encoder", nets.Encoders(nets.LayoutNet(), nets.FeatureNet()), (image,)
    yield "synthesis", nets.SynthesisNet(), (feats, b, c)


def test_lowered_networks_equal_the_training_ones():
    # In float64: the rewrite is exact algebra, so the two graphs agree to its rounding, whatever
    # order the CPU's kernels sum in (in float32 that order alone moves outputs by ~1e-5).
    for k, (name, module, inputs) in enumerate(cases()):
        module = randomized(module, k).double()
        inputs = tuple(x.double() for x in inputs)
        lowered = lowering.lower(module).eval()
        kinds = {type(m) for m in lowered.modules()}
        assert lowering.Down in kinds and lowering.UpLevel in kinds and nets.Decoder not in kinds
        with torch.no_grad():
            want, got = module(*inputs), lowered(*inputs)
        want = want if isinstance(want, tuple) else (want,)
        got = got if isinstance(got, tuple) else (got,)
        for w, g in zip(want, got):
            assert g.shape == w.shape
            scale = float(w.abs().max())
            assert g.dtype == torch.float64
            assert float((g - w).abs().max()) <= 1e-10 * max(scale, 1.0), name


def test_a_wrong_tap_is_seen():
    module = randomized(nets.SynthesisNet(), 3)
    lowered = lowering.lower(module).eval()
    with torch.no_grad():
        lowered.decoder.levels[0].up.weight[5, 2, 1, 0] += 0.01
    g = torch.Generator().manual_seed(5)
    feats, b, c = (torch.rand(1, n, 32, 64, generator=g) for n in (16, 3, 1))
    with torch.no_grad():
        assert float((module(feats, b, c) - lowered(feats, b, c)).abs().max()) > 1e-4


def test_unlower_gives_the_training_weights_back():
    for k, (name, module, _) in enumerate(cases()):
        module = randomized(module, 10 + k)
        lowered = lowering.lower(module)
        back = lowering.unlower(dict(lowered.state_dict()))
        want = module.state_dict()
        assert set(back) == set(want), name
        for key, w in want.items():
            assert back[key].shape == w.shape, key
            assert torch.allclose(back[key], w, rtol=0, atol=1e-6), key
