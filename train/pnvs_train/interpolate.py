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


def interpolate(earlier, later, alpha):
    """The checkpoint `later` with its networks' weights moved back towards `earlier`'s."""
    if set(earlier["models"]) != set(later["models"]):
        raise SystemExit("the checkpoints hold different networks")
    out = dict(later)
    out["models"] = {}
    for name, state in later["models"].items():
        mixed = {}
        for key, value in state.items():
            old = earlier["models"][name][key]
            if old.shape != value.shape:
                raise SystemExit(f"{name}.{key}: shapes {tuple(old.shape)} and {tuple(value.shape)}")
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
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    if not 0.0 <= a.alpha <= 1.0:
        raise SystemExit("--alpha must lie in [0, 1]")
    earlier = torch.load(a.earlier, map_location="cpu", weights_only=False)
    later = torch.load(a.later, map_location="cpu", weights_only=False)
    torch.save(interpolate(earlier, later, a.alpha), a.out)
    print(f"{a.out}: {a.alpha} x step {later['step']} + {1 - a.alpha} x step {earlier['step']}")


if __name__ == "__main__":
    main()
