"""Weight-space interpolation of two checkpoints of one run (WiSE-FT, Wortsman et al. 2022).

    python -m pnvs_train.interpolate EARLIER.pt LATER.pt --alpha 0.5 --out MIXED.pt

Every floating-point tensor of every network becomes (1 - alpha) * earlier + alpha * later; the
rest of the checkpoint (optimizer state, step, step time, history, configuration) is LATER's, so
training can resume from MIXED. Training on from a checkpoint on synthetic rooms alone fits them
better and the real panorama worse; the midpoint keeps most of the first and little of the second
(models/MODEL_CARD.md).
"""

import argparse

import torch


def as_started(old, value):
    """`old` as a run that grew from it started: the same tensor, or, for a convolution whose
    input channels grew (the free-floor G_D's third input), the old channels and zeros for the
    new (`train.copy_weights`); None for a shape no warm start produces."""
    if old.shape == value.shape:
        return old
    if old.dim() == 4 and old.shape[0] == value.shape[0] and old.shape[2:] == value.shape[2:] \
            and old.shape[1] < value.shape[1]:
        grown = torch.zeros_like(value)
        grown[:, :old.shape[1]] = old
        return grown
    return None


def interpolate(earlier, later, alpha, networks=None):
    """The checkpoint `later` with its networks' weights (those named in `networks`, default
    all) moved back towards `earlier`'s. Tensors `later` added (a new head) stay as they are."""
    if set(earlier["models"]) != set(later["models"]):
        raise SystemExit("the checkpoints hold different networks")
    out = dict(later)
    out["models"] = {}
    for name, state in later["models"].items():
        mixed = {}
        for key, value in state.items():
            if networks is not None and name not in networks:
                mixed[key] = value
                continue
            if key not in earlier["models"][name]:
                mixed[key] = value
                continue
            old = as_started(earlier["models"][name][key], value)
            if old is None:
                shape = tuple(earlier["models"][name][key].shape)
                raise SystemExit(f"{name}.{key}: shapes {shape} and {tuple(value.shape)}")
            if value.is_floating_point():
                value = ((1.0 - alpha) * old.double() + alpha * value.double()).to(value.dtype)
            mixed[key] = value
        out["models"][name] = mixed
    out["interpolated"] = {"alpha": alpha, "earlier_step": earlier["step"]}
    return out


def main(argv=None):
    p = argparse.ArgumentParser(prog="pnvs_train.interpolate", description=__doc__.split("\n\n")[0])
    p.add_argument("earlier")
    p.add_argument("later")
    p.add_argument("--alpha", type=float, default=0.5, help="weight of LATER (0: EARLIER, 1: LATER)")
    p.add_argument("--only", nargs="+", help="interpolate only these networks (e.g. layout)")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    if not 0.0 <= a.alpha <= 1.0:
        raise SystemExit("--alpha must lie in [0, 1]")
    earlier = torch.load(a.earlier, map_location="cpu", weights_only=False)
    later = torch.load(a.later, map_location="cpu", weights_only=False)
    torch.save(interpolate(earlier, later, a.alpha, a.only), a.out)
    print(f"{a.out}: {a.alpha} x step {later['step']} + {1 - a.alpha} x step {earlier['step']}")


if __name__ == "__main__":
    main()
