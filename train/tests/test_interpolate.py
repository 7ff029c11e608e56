"""Weight-space interpolation of two checkpoints."""

import pytest
import torch

from pnvs_train.interpolate import interpolate


def checkpoint(scale, step):
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Conv2d(3, 4, 3), torch.nn.BatchNorm2d(4))
    state = {k: (v * scale if v.is_floating_point() else v + step) for k, v in net.state_dict().items()}
    return {"models": {"depth": state}, "step": step, "optims": {"g": {"lr": step}}}


def test_ends_and_midpoint():
    a, b = checkpoint(1.0, 10), checkpoint(3.0, 20)
    for alpha, scale in ((0.0, 1.0), (1.0, 3.0), (0.5, 2.0), (0.25, 1.5)):
        mixed = interpolate(a, b, alpha)
        for key, value in mixed["models"]["depth"].items():
            if value.is_floating_point():
                assert torch.allclose(value, a["models"]["depth"][key] * scale), key
            else:
                # Counters (BatchNorm's num_batches_tracked) are the later run's.
                assert torch.equal(value, b["models"]["depth"][key]), key
        # Everything but the weights is the later checkpoint's: training resumes from it.
        assert mixed["step"] == 20 and mixed["optims"] == b["optims"]
        assert mixed["interpolated"] == {"alpha": alpha, "earlier_step": 10}


def test_refuses_different_networks():
    a, b = checkpoint(1.0, 1), checkpoint(1.0, 2)
    b["models"]["layout"] = b["models"]["depth"]
    with pytest.raises(SystemExit):
        interpolate(a, b, 0.5)
