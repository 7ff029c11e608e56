"""The lowered networks compute what the training ones do, and `unlower` gives their weights back."""

import torch

from pnvs_train import lowering, nets


def randomized(module, seed):
    """`module` with every parameter random (the heads start at zero, which would hide errors)."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in module.parameters():
            p.copy_(0.2 * torch.randn(p.shape, generator=g))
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
    for k, (name, module, inputs) in enumerate(cases()):
        module = randomized(module, k)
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
            assert float((g - w).abs().max()) <= 1e-5 * max(scale, 1.0), name


def test_a_wrong_tap_is_seen():
    module = randomized(nets.SynthesisNet(), 3)
    lowered = lowering.lower(module).eval()
    with torch.no_grad():
        lowered.decoder.levels[0].up.weight[5, 2, 1, 0] += 0.01
    feats, b, c = torch.rand(1, 16, 32, 64), torch.rand(1, 3, 32, 64), torch.rand(1, 1, 32, 64)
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
