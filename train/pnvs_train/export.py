"""ONNX export of trained models for tract (and any ONNX runtime).

    python -m pnvs_train.export --structure runs/structure/last.pt --synthesis runs/full/last.pt \
        --out ../models [--size 128x256]

writes `encoder.onnx` (image (1, 3, H, W) -> features (1, C, H, W), boundary (1, 3, H, W),
corner (1, 1, H, W): G_F and G_L), `depth.onnx` (image, layout depth (1, 1, H, W), metres ->
depth (1, 1, H, W), metres: G_D, which the pipeline re-runs alone when the room changes; a
free-floor model's encoder also outputs the free-floor mask (1, 1, H, W) and its G_D also reads
the free-floor depth, `model.json` says `"free_floor": true`; one that reads the room's trust
also reads `room_trust` (1, 1, H, W), 1 where the room is given and 0 where it is estimated,
`"room_trust": true`),
`upsample.onnx` (the nearest 2x upsampling of the features, which pnvs-core
computes, (1, C, 2H, 2W) -> (1, C, 2H, 2W): the convolution of Conv(Upsample(F_s)); omitted for a
model trained without upsampling; `model.json` says `"core_upsampling": true`) and `synth.onnx` (features (1, C, H, W), boundary,
corner -> image (1, 3, H, W)) with concrete sizes (tract runs symbolic shapes several times
slower), opset 17, weights inside the files.
"""

import argparse
import json
import os

import torch

from . import lowering, nets
from .train import depth_shape, parse_size

OPSET = 17


def load(structure, synthesis=None):
    """The models of a structure checkpoint and (optionally) a synthesis checkpoint, in eval mode."""
    s = torch.load(structure, map_location="cpu", weights_only=False)
    ff = bool(s["config"].get("free_floor", False))
    widths, blocks = depth_shape(s["config"])
    depth = nets.DepthNet(widths, free_floor=ff, blocks=blocks,
                          room_trust=bool(s["config"].get("room_trust", False)))
    layout = nets.LayoutNet(free_floor=ff)
    depth.load_state_dict(s["models"]["depth"])
    layout.load_state_dict(s["models"]["layout"])
    out = {"depth": depth.eval(), "layout": layout.eval(), "config": {"structure": s["config"]}}
    if synthesis:
        g = torch.load(synthesis, map_location="cpu", weights_only=False)
        cfg = g["config"]
        features, upsample = nets.FeatureNet(), nets.Upsample()
        synth = nets.SynthesisNet(layout=not cfg["no_prior"], blocks=cfg.get("synth_blocks", 4))
        features.load_state_dict(g["models"]["features"])
        upsample.load_state_dict(g["models"]["upsample"])
        synth.load_state_dict(g["models"]["synthesis"])
        out.update(features=features.eval(), upsample=upsample.eval(), synthesis=synth.eval())
        out["config"]["synthesis"] = cfg
        out["config"]["steps"] = {"structure": s["step"], "synthesis": g["step"]}
        out["config"]["seconds"] = {"structure": s["elapsed"], "synthesis": g["elapsed"]}
    return out


class KeepInputs(torch.nn.Module):
    """G_S with every input used, so the graph keeps the layout inputs even for the ablation that
    ignores them (the exporter drops unused inputs; every synth.onnx has the same interface)."""

    def __init__(self, synthesis):
        super().__init__()
        self.synthesis = synthesis

    def forward(self, features, boundary, corner):
        if self.synthesis.layout:
            return self.synthesis(features, boundary, corner)
        unused = (boundary.mean() + corner.mean()) * 0.0
        return self.synthesis(features, boundary, corner) + unused


def _export(module, inputs, names, outputs, path):
    torch.onnx.export(module, inputs, path, input_names=names, output_names=outputs,
                      opset_version=OPSET, dynamo=False, do_constant_folding=True)


def export(models, out, size):
    """Writes the ONNX files of `models` (from `load`) into `out`, the networks as
    `lowering.lower` rewrites them (the same functions in fewer operations); returns their
    paths."""
    os.makedirs(out, exist_ok=True)
    h, w = size
    c = models["features"].channels
    image = torch.rand(1, 3, h, w)
    paths = {}
    with torch.no_grad():
        enc = lowering.lower(nets.Encoders(models["layout"], models["features"])).eval()
        paths["encoder"] = os.path.join(out, "encoder.onnx")
        ff = models["depth"].free_floor
        _export(enc, (image,), ["image"], ["features", "boundary", "corner"] + ["free_floor"] * ff,
                paths["encoder"])
        paths["depth"] = os.path.join(out, "depth.onnx")
        rt = models["depth"].room_trust
        priors = tuple(1.0 + 4.0 * torch.rand(1, 1, h, w) for _ in range(1 + ff))
        trust = (torch.ones(1, 1, h, w),) * rt
        _export(lowering.lower(models["depth"]), (image, *priors, *trust),
                ["image", "layout_depth"] + ["free_floor_depth"] * ff + ["room_trust"] * rt,
                ["depth"], paths["depth"])
        if not models["config"]["synthesis"]["no_upsample"]:
            paths["upsample"] = os.path.join(out, "upsample.onnx")
            # Over features already upsampled: the nearest 2x upsampling is exact, so pnvs-core
            # does it (tract's Resize is several times slower than its convolutions).
            upsampled = nets.Upsample(c, upsampled=True).eval()
            upsampled.load_state_dict(models["upsample"].state_dict())
            _export(upsampled, (torch.rand(1, c, 2 * h, 2 * w),), ["features"], ["upsampled"],
                    paths["upsample"])
        paths["synth"] = os.path.join(out, "synth.onnx")
        _export(lowering.lower(KeepInputs(models["synthesis"])), (torch.rand(1, c, h, w), torch.rand(1, 3, h, w), torch.rand(1, 1, h, w)),
                ["features", "boundary", "corner"], ["image"], paths["synth"])
    meta = {"height": h, "width": w, "channels": c, "upsample": "upsample" in paths,
            "core_upsampling": "upsample" in paths,
            "layout_prior": not models["config"]["synthesis"]["no_prior"], "opset": OPSET,
            "free_floor": ff, "room_trust": rt,
            "training": models["config"]}
    with open(os.path.join(out, "model.json"), "w") as f:
        json.dump(meta, f, indent=2, sort_keys=True)
        f.write("\n")
    return paths


def main(argv=None):
    p = argparse.ArgumentParser(prog="pnvs_train.export", description=__doc__.split("\n\n")[0])
    p.add_argument("--structure", required=True)
    p.add_argument("--synthesis", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--size", type=parse_size, default=(128, 256))
    a = p.parse_args(argv)
    paths = export(load(a.structure, a.synthesis), a.out, a.size)
    for k, v in paths.items():
        print(f"{k}: {v} ({os.path.getsize(v) / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
