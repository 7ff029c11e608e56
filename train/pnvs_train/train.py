"""Training, the paper's two-stage schedule.

Stage `structure`: G_D and G_L, supervised by the rendered depth and the layout maps. G_D
refines a layout depth drawn by pnvs-core: per sample that of the true room, of a perturbed
room or of the room fitted to G_L's maps (`choose_prior`), so it stays right when the layout is
off. `--w-objects W` weighs the depth loss 1 + W on furniture (`losses.depth_loss`),
`--depth-berhu C` makes it quadratic beyond a log error of C; `--depth-only` trains G_D alone,
G_L kept as its checkpoint has it, and `--layout-only` G_L alone (its maps and free floor), G_D
kept. With `--room-trust` G_D also reads whether its room is given
(a layout file, a person's correction: followed) or estimated (corrected), and a share of the
samples is given, their target the scene moved to that room (`trust_room`).
Stage `synthesis`: G_D and G_L frozen; G_F, the upsampling conv, G_S and the discriminator,
trained with L1 (weighted up in the holes of the splat) + SSIM + adversarial + layout
consistency (BCE of G_L on the synthesized view against the target layout maps drawn by
pnvs-core). The splat uses, per sample, the rendered depth or G_D's estimate
(`--gt-depth-fraction`), so G_S sees both kinds of depth.

`--init-onnx DIR` starts from the weights of an exported model (parameters are matched by name;
a convolution that gained input channels keeps its old ones and starts the new ones at zero, one
that lost some keeps the leading ones).

Adam (0.9, 0.999), learning rate `--lr` dropped 10x after `--drop` of the budget; the budget is
`--steps` or `--minutes`, whichever ends first. Checkpoints (`last.pt`, every `--save-every`
steps and at the end) resume exactly with `--resume`; `log.csv` and `loss.png` record the run.
Several processes: `torchrun --nproc_per_node=K -m pnvs_train.train ...` (DDP; gloo on CPU,
NCCL on GPUs).

    python -m pnvs_train.train structure --data D1 D2 --out runs/structure --minutes 20
    python -m pnvs_train.train synthesis --data D1 D2 --structure runs/structure/last.pt \
        --out runs/full --minutes 30 [--no-upsample] [--no-prior] [--no-consistency]
"""

import argparse
import contextlib
import csv
import math
import os
import time

import torch
import torch.distributed as dist
import torch.nn.functional as F
from tqdm import tqdm

from . import data, losses, nets
from .splat import splat


def parse_size(text):
    h, w = (int(x) for x in text.lower().split("x"))
    if w != 2 * h or h <= 0:
        raise argparse.ArgumentTypeError(f"{text}: expected HxW with W = 2H")
    return h, w


def arguments(argv=None):
    p = argparse.ArgumentParser(prog="pnvs_train.train", description=__doc__.split("\n\n")[0])
    p.add_argument("stage", choices=("structure", "synthesis"))
    p.add_argument("--data", nargs="+", required=True, help="PNVS set folders (with layout maps)")
    p.add_argument("--out", required=True, help="run folder: checkpoints, log, loss curve")
    p.add_argument("--size", type=parse_size, default=(128, 256), help="network input HxW")
    p.add_argument("--axes", default="x,y,z", help="world-to-camera axis mapping of the cameras")
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--lr", type=float, default=1e-4)
    p.add_argument("--drop", type=float, default=0.6, help="fraction of the budget before the 10x drop")
    p.add_argument("--steps", type=int, default=10**9)
    p.add_argument("--minutes", type=float, default=math.inf)
    p.add_argument("--save-every", type=int, default=100)
    p.add_argument("--resume", action="store_true")
    p.add_argument("--limit", type=int, default=None, help="at most this many samples per set")
    p.add_argument("--threads", type=int, default=0, help="torch threads (0: PyTorch's default)")
    p.add_argument("--bf16", action="store_true", help="bfloat16 autocast (CPU and GPU)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--structure", help="stage 1 checkpoint (synthesis stage)")
    p.add_argument("--no-upsample", action="store_true", help="ablation: splat F_s without 2x upsampling")
    p.add_argument("--no-prior", action="store_true", help="ablation: G_S without the layout maps")
    p.add_argument("--no-consistency", action="store_true", help="ablation: no layout-consistency loss")
    p.add_argument("--gt-depth", action="store_true", help="splat with the rendered depth instead of G_D's")
    p.add_argument("--gt-depth-fraction", type=float, default=0.5,
                   help="fraction of samples splatted with the rendered depth (the rest: G_D's)")
    p.add_argument("--w-holes", type=float, default=2.0, help="extra L1 weight in the splat's holes")
    p.add_argument("--init-onnx", help="exported model folder to start from")
    p.add_argument("--synth-blocks", type=int, default=4,
                   help="G_S's dilated residual blocks (from --init-onnx, the first ones are kept)")
    p.add_argument("--init-structure", help="stage 1 checkpoint to start G_D and G_L from (a fresh optimizer)")
    p.add_argument("--w-ssim", type=float, default=1.0)
    p.add_argument("--w-adv", type=float, default=0.01)
    p.add_argument("--w-layout", type=float, default=0.1)
    p.add_argument("--depth-widths", type=parse_widths, default=nets.DEPTH_WIDTHS,
                   help="G_D's level widths, comma-separated (a wider G_D starts from a narrower "
                        "--init-structure computing the same function)")
    p.add_argument("--depth-blocks", type=int, default=0,
                   help="residual blocks at G_D's coarsest level (new ones start as the identity)")
    p.add_argument("--free-floor", action="store_true",
                   help="structure stage: G_L marks the free floor and G_D reads its depth")
    p.add_argument("--depth-only", action="store_true",
                   help="structure stage: G_L frozen (weights and normalization statistics), G_D trained")
    p.add_argument("--layout-only", action="store_true",
                   help="structure stage: G_D frozen, G_L trained (no depth loss, no G_D forward)")
    p.add_argument("--w-objects", type=float, default=0.0,
                   help="structure stage: extra depth-loss weight on object pixels (true depth "
                        f"{losses.OBJECT_MARGIN:.0%} or more in front of the true layout depth)")
    p.add_argument("--depth-berhu", type=float, default=0.0,
                   help="structure stage: the depth loss quadratic beyond this log-distance error "
                        "(reverse Huber; 0: L1 everywhere)")
    p.add_argument("--room-trust", action="store_true",
                   help="structure stage: G_D reads whether its room is given (to be followed) or "
                        "estimated (to be corrected); a share of the samples is given (trust_room)")
    p.add_argument("--scaled-rooms", action="store_true",
                   help="structure stage, with --room-trust: half the given rooms are the true room "
                        "with its walls moved by up to e^±0.3 (source_scaled_depth, pnvs layout-maps)")
    p.add_argument("--photometric", action="store_true",
                   help="structure stage: random exposure, white balance, gamma, contrast and noise "
                        "on the images (data.photometric)")
    p.add_argument("--sources-only", action="store_true",
                   help="with --depth-only: keep only the sources' maps in memory (a third of it; "
                        "the targets' are not read), so three times the rooms fit")
    a = p.parse_args(argv)
    if a.depth_only and a.layout_only:
        p.error("--depth-only and --layout-only leave nothing to train")
    if a.layout_only and a.stage != "structure":
        p.error("--layout-only: structure stage only")
    if a.sources_only and not a.depth_only:
        p.error("--sources-only leaves the targets out: with --depth-only only")
    if a.photometric and a.stage != "structure":
        p.error("--photometric changes the target images: structure stage only")
    return a


def parse_widths(text):
    widths = tuple(int(v) for v in text.split(","))
    if len(widths) != len(nets.DEPTH_WIDTHS) or min(widths) < 1:
        raise argparse.ArgumentTypeError(f"{len(nets.DEPTH_WIDTHS)} positive widths expected")
    return widths


def depth_shape(config):
    """G_D's widths and residual blocks in a run's configuration (older runs: the defaults)."""
    return tuple(config.get("depth_widths") or nets.DEPTH_WIDTHS), int(config.get("depth_blocks", 0))


def structure_flag(args, name):
    """A stage 1 flag of the run (`free_floor`: G_L and G_D are the free-floor ones;
    `room_trust`: G_D reads the room's trust): the flag itself in stage 1, the stage 1
    checkpoint's configuration in stage 2."""
    if args.stage == "structure":
        return getattr(args, name)
    state = torch.load(args.structure, map_location="cpu", weights_only=False)
    return bool(state["config"].get(name, False))


def build(args):
    """The models of a run, by name."""
    ff = structure_flag(args, "free_floor")
    if args.stage == "structure":
        widths, blocks = args.depth_widths, args.depth_blocks
    else:
        widths, blocks = depth_shape(torch.load(args.structure, map_location="cpu",
                                                weights_only=False)["config"])
    models = {"depth": nets.DepthNet(widths, free_floor=ff, blocks=blocks,
                                     room_trust=structure_flag(args, "room_trust")),
              "layout": nets.LayoutNet(free_floor=ff)}
    if args.stage == "synthesis":
        models["features"] = nets.FeatureNet()
        models["upsample"] = nets.Upsample()
        models["synthesis"] = nets.SynthesisNet(layout=not args.no_prior, blocks=args.synth_blocks)
        models["discriminator"] = nets.PatchDiscriminator()
    return models


def trainable(args):
    if args.stage == "structure":
        if args.depth_only or args.layout_only:
            return [("g", ("depth",) if args.depth_only else ("layout",))]
        return [("g", ("depth", "layout"))]
    g = ("features", "synthesis") + (() if args.no_upsample else ("upsample",))
    return [("g", g), ("d", ("discriminator",))]


def config(args):
    keys = ("stage", "size", "batch", "lr", "drop", "no_upsample", "no_prior", "no_consistency",
            "gt_depth", "gt_depth_fraction", "w_ssim", "w_adv", "w_layout", "w_holes", "bf16",
            "seed", "init_onnx", "free_floor", "synth_blocks", "depth_only", "w_objects",
            "depth_berhu", "depth_widths", "depth_blocks", "photometric", "room_trust", "scaled_rooms",
            "sources_only", "layout_only")
    return {k: getattr(args, k) for k in keys}


class Run:
    def __init__(self, args):
        self.args = args
        self.distributed = int(os.environ.get("WORLD_SIZE", "1")) > 1
        if self.distributed:
            dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
            self.rank = dist.get_rank()
            if torch.cuda.is_available():
                torch.cuda.set_device(int(os.environ.get("LOCAL_RANK", "0")))
        else:
            self.rank = 0
        self.device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
        if args.threads:
            torch.set_num_threads(args.threads)
        torch.manual_seed(args.seed + self.rank)
        self.models = {k: m.to(self.device) for k, m in build(args).items()}
        self.optims = {}
        for name, keys in trainable(args):
            params = [p for k in keys for p in self.models[k].parameters()]
            self.optims[name] = torch.optim.Adam(params, lr=args.lr, betas=(0.9, 0.999))
        self._depth_rng = torch.Generator().manual_seed(args.seed + 17)
        self.step = 0
        self.elapsed = 0.0
        self.history = []
        if args.stage == "synthesis":
            if not args.structure:
                raise SystemExit("the synthesis stage needs --structure (a stage 1 checkpoint)")
            state = torch.load(args.structure, map_location=self.device, weights_only=True)
            for k in ("depth", "layout"):
                self.models[k].load_state_dict(state["models"][k])
                self.models[k].requires_grad_(False).eval()
        fresh = not (args.resume and os.path.exists(os.path.join(args.out, "last.pt")))
        if args.init_onnx and fresh:
            init_from_onnx(self.models, args.init_onnx, args.stage)
        if args.init_structure and fresh:
            init_from_structure(self.models, args.init_structure)
        os.makedirs(args.out, exist_ok=True)
        self.path = os.path.join(args.out, "last.pt")
        if args.resume and os.path.exists(self.path):
            self.load(self.path)
            if args.stage == "synthesis":
                # The frozen networks are always the ones --structure names (a run may resume
                # with a newer stage 1).
                for k in ("depth", "layout"):
                    self.models[k].load_state_dict(state["models"][k])
        self.wrapped = dict(self.models)
        if self.distributed:
            for _, keys in trainable(args):
                for k in keys:
                    self.wrapped[k] = torch.nn.parallel.DistributedDataParallel(self.models[k])

    def load(self, path):
        state = torch.load(path, map_location=self.device, weights_only=False)
        for k, m in self.models.items():
            m.load_state_dict(state["models"][k])
        for k, o in self.optims.items():
            o.load_state_dict(state["optims"][k])
        self.step, self.elapsed, self.history = state["step"], state["elapsed"], state["history"]
        torch.set_rng_state(state["rng"])

    def save(self):
        if self.rank != 0:
            return
        state = {
            "models": {k: m.state_dict() for k, m in self.models.items()},
            "optims": {k: o.state_dict() for k, o in self.optims.items()},
            "step": self.step,
            "elapsed": self.elapsed,
            "history": self.history,
            "config": config(self.args),
            "rng": torch.get_rng_state(),
        }
        tmp = self.path + ".tmp"
        torch.save(state, tmp)
        os.replace(tmp, self.path)
        write_log(self.args.out, self.history)

    def autocast(self):
        if not self.args.bf16:
            return contextlib.nullcontext()
        return torch.autocast(self.device.type, dtype=torch.bfloat16)

    def set_lr(self, fraction):
        lr = self.args.lr * (0.1 if fraction >= self.args.drop else 1.0)
        for o in self.optims.values():
            for g in o.param_groups:
                g["lr"] = lr
        return lr

    def structure_step(self, batch):
        m, a = self.wrapped, self.args
        # Target views are panoramas with layout too: every other step G_L trains on them.
        trains_layout = not a.depth_only
        view = "target" if trains_layout and self.step % 2 and "target_depth" in batch else "source"
        if a.layout_only:
            with self.autocast():
                b, c, *f = m["layout"](batch[view], logits=True)
            loss = self.layout_loss(b, c, f, batch, view)
            self.optims["g"].zero_grad(set_to_none=True)
            loss.backward()
            self.optims["g"].step()
            return {"loss": loss.item(), "layout": loss.item()}
        prior = choose_prior(batch, self.step)
        target, layout, trust = batch["source_depth"], batch["source_layout_depth"], None
        if self.models["depth"].room_trust:
            prior, target, layout, trust = trust_room(batch, prior, self.step,
                                                      scaled=a.scaled_rooms)
        with self.autocast(), torch.set_grad_enabled(trains_layout):
            b, c, *f = m["layout"](batch[view], logits=True)
        floor = None
        if self.args.free_floor:
            predicted = torch.sigmoid(f[0].detach().float()) if view == "source" else None
            floor = floor_prior(batch, prior, predicted, self.step)
        with self.autocast():
            depth = m["depth"](batch["source"], prior, floor, trust)
        ld = losses.depth_loss(depth.float(), target, layout, a.w_objects, a.depth_berhu)
        ll = self.layout_loss(b, c, f, batch, view)
        loss = ld + ll if trains_layout else ld
        self.optims["g"].zero_grad(set_to_none=True)
        loss.backward()
        self.optims["g"].step()
        return {"loss": loss.item(), "depth": ld.item(), "layout": ll.item()}

    def layout_loss(self, b, c, f, batch, view):
        """G_L's loss on `view`'s maps: boundaries and corners, and the free floor if it marks it."""
        ll = losses.layout_loss(b.float(), c.float(), batch[f"{view}_boundary"], batch[f"{view}_corner"])
        if self.args.free_floor:
            ll = ll + F.binary_cross_entropy_with_logits(f[0].float(), batch[f"{view}_free_floor"])
        return ll

    def synthesize(self, batch, depth=None):
        """I_t from a batch (the synthesis stage's generator, also used for validation)."""
        m, a = self.wrapped, self.args
        h, w = a.size
        source = batch["source"]
        if depth is None:
            depth = batch["source_depth"]
            if not a.gt_depth:
                with torch.no_grad():
                    prior = choose_prior(batch, self.step)
                    floor = None
                    if self.models["depth"].free_floor:
                        mask = self.models["layout"](source)[2].float()
                        floor = nets.free_floor_depth(prior, nets.free_floor_rows(mask),
                                                      batch["camera_height"])
                    # The pipeline's estimate runs over the fitted room: not a given one.
                    trust = torch.zeros_like(prior) if self.models["depth"].room_trust else None
                    estimate = self.models["depth"](source, prior, floor, trust).float()
                n = source.shape[0]
                use_gt = (torch.rand(n, 1, 1, 1, generator=self._depth_rng) < a.gt_depth_fraction)
                # Where the rendered depth has no reading (0), the estimate stands in.
                depth = torch.where(use_gt.to(depth.device) & (depth > 0), depth, estimate)
        with self.autocast():
            fs = m["features"](source)
            if not a.no_upsample:
                fs = m["upsample"](fs)
        fs = fs.float()
        if not a.no_upsample:
            depth = F.interpolate(depth, scale_factor=2.0, mode="nearest")
        ft, _ = splat(fs, depth, batch["translation"], (h, w))
        with self.autocast():
            image = m["synthesis"](ft, batch["target_boundary"], batch["target_corner"])
        self.last_coverage = ft[:, nets.PASSTHROUGH - 1:nets.PASSTHROUGH].detach()
        return image.float()

    def synthesis_step(self, batch):
        a, m = self.args, self.wrapped
        target, bt, ct = batch["target"], batch["target_boundary"], batch["target_corner"]
        image = self.synthesize(batch)
        # Discriminator.
        with self.autocast():
            real = m["discriminator"](torch.cat((target, bt, ct), 1))
            fake = m["discriminator"](torch.cat((image.detach(), bt, ct), 1))
        ld = losses.hinge_d(real.float(), fake.float())
        self.optims["d"].zero_grad(set_to_none=True)
        ld.backward()
        self.optims["d"].step()
        # Generator.
        # Holes of the splat (coverage near 0) weigh 1 + w_holes.
        weight = 1.0 + a.w_holes * (1.0 - self.last_coverage.clamp(0.0, 1.0))
        l1 = ((image - target).abs() * weight).mean() / weight.mean()
        lssim = 1.0 - losses.ssim(image, target)
        with self.autocast():
            adv = losses.hinge_g(m["discriminator"](torch.cat((image, bt, ct), 1)).float())
        loss = l1 + a.w_ssim * lssim + a.w_adv * adv
        out = {"l1": l1.item(), "ssim": 1.0 - lssim.item(), "adv": adv.item(), "d": ld.item()}
        if not a.no_consistency:
            with self.autocast():
                b, c, *_ = self.models["layout"](image, logits=True)
            lc = losses.layout_loss(b.float(), c.float(), bt, ct)
            loss = loss + a.w_layout * lc
            out["consistency"] = lc.item()
        self.optims["g"].zero_grad(set_to_none=True)
        loss.backward()
        self.optims["g"].step()
        out["loss"] = loss.item()
        with torch.no_grad():
            mse = ((image - target) ** 2).mean().clamp_min(1e-10)
            out["psnr"] = (10 * torch.log10(1.0 / mse)).item()
        return out

    def train(self):
        a = self.args
        train = data.PanoramaPairs(a.data, "train", a.size, data.parse_axes(a.axes), augment=True,
                                   limit=a.limit, seed=a.seed + self.rank,
                                   photometric=a.photometric, sources_only=a.sources_only)
        sampler = (torch.utils.data.distributed.DistributedSampler(train) if self.distributed else None)
        loader = torch.utils.data.DataLoader(train, batch_size=a.batch, shuffle=sampler is None,
                                             sampler=sampler, drop_last=True, num_workers=0)
        step_fn = self.structure_step if a.stage == "structure" else self.synthesis_step
        budget_s = a.minutes * 60
        bar = tqdm(total=None if math.isinf(budget_s) and a.steps >= 10**9 else
                   (a.steps if a.steps < 10**9 else int(budget_s)),
                   initial=self.step if a.steps < 10**9 else int(self.elapsed),
                   disable=self.rank != 0, unit="step" if a.steps < 10**9 else "s")
        frozen = (("depth", "layout") if a.stage == "synthesis" else ("layout",) if a.depth_only
                  else ("depth",) if a.layout_only else ())
        for k in self.models:
            if k in frozen:
                self.models[k].requires_grad_(False).eval()
            else:
                self.models[k].train()
        epoch = 0
        # A run resumed at its budget's end takes no further step.
        done = self.step >= a.steps or self.elapsed >= budget_s
        while not done:
            if sampler is not None:
                sampler.set_epoch(epoch)
            for batch in loader:
                batch = {k: (v.to(self.device) if torch.is_tensor(v) else v) for k, v in batch.items()}
                fraction = max(self.step / a.steps, self.elapsed / budget_s)
                lr = self.set_lr(fraction)
                started = time.perf_counter()
                out = step_fn(batch)
                dt = time.perf_counter() - started
                self.elapsed += dt
                self.step += 1
                out.update(step=self.step, time=round(self.elapsed, 2), lr=lr)
                self.history.append(out)
                bar.set_postfix({k: f"{v:.4f}" for k, v in out.items() if k in ("loss", "psnr", "depth", "layout")})
                bar.update(1 if a.steps < 10**9 else int(self.elapsed) - bar.n)
                if self.step % a.save_every == 0:
                    self.save()
                if self.step >= a.steps or self.elapsed >= budget_s:
                    done = True
                    break
            epoch += 1
        bar.close()
        self.save()
        if self.distributed:
            dist.destroy_process_group()


def choose_prior(batch, step):
    """The layout depth G_D refines, per sample: the true room's (30 %), a perturbed room's
    (40 %, or 60 % when the set has no fitted rooms), the room fitted to G_L's maps (30 %), or
    rarely (5 %) a flat 2.5 m (what the pipeline uses when no room fits). Deterministic in the
    step."""
    true = batch["source_layout_depth"]
    n = true.shape[0]
    g = torch.Generator().manual_seed(1_000_003 * step + 7)
    u = torch.rand(n, generator=g)
    options = [true, batch.get("source_perturbed_depth", true)]
    bounds = [0.3, 0.95 if "source_fitted_depth" not in batch else 0.65]
    if "source_fitted_depth" in batch:
        options.append(batch["source_fitted_depth"])
        bounds.append(0.95)
    out = torch.full_like(true, 2.5)
    lo = 0.0
    for option, hi in zip(options, bounds):
        pick = ((u >= lo) & (u < hi)).view(n, 1, 1, 1).to(true.device)
        valid = option > 0
        out = torch.where(pick & valid, option, out)
        out = torch.where(pick & ~valid, true, out)
        lo = hi
    return out


TRUSTED_SHARE = 0.25
"""The share of samples whose room G_D is told is given (`trust_room`)."""


def trust_room(batch, prior, step, share=TRUSTED_SHARE, scaled=False):
    """For a G_D that reads the room's trust: a `share` of the samples is told that its room is
    given (a layout file, a person's correction), to be followed, and the rest keep `prior` and
    are told it is the estimate, to be corrected. A given room is the true one (a third) or a
    perturbed one (two thirds); with `scaled` half of the given rooms are instead the true room
    with its walls moved by a factor of up to e^±0.3 (`source_scaled_depth`, drawn by `pnvs
    layout-maps`), which the image contradicts as a person's larger correction would. Its target
    is the rendered scene with the room moved to it: the room's own surfaces (readings within `losses.OBJECT_MARGIN` of the true room's layout
    depth) scaled by the given room's layout depth over the true room's, and what stands in
    front of them kept where it stands, no farther than the given room. So G_D learns to put the
    walls where a given room says, and to leave the furniture where the image shows it.
    Returns (prior, target, object layout for `losses.depth_loss`, trust map); deterministic in
    the step."""
    true, depth = batch["source_layout_depth"], batch["source_depth"]
    n = true.shape[0]
    g = torch.Generator().manual_seed(1_000_037 * step + 13)
    u = torch.rand(n, generator=g).view(n, 1, 1, 1).to(true.device)
    trusted = u < share
    perturbed = batch.get("source_perturbed_depth", true)
    given = torch.where((u < share * 2.0 / 3.0) & (perturbed > 0), perturbed, true)
    if scaled:
        given = torch.where(u < share / 2.0, batch["source_scaled_depth"], given)
    given = torch.where(given > 0, given, true)
    ratio = torch.where(true > 0, given / true.clamp(min=1e-3), torch.ones_like(true))
    surface = depth >= (1.0 - losses.OBJECT_MARGIN) * true
    moved = torch.where(surface, depth * ratio, torch.minimum(depth, given))
    moved = torch.where(depth > 0, moved, depth)
    return (torch.where(trusted, given, prior), torch.where(trusted, moved, depth),
            torch.where(trusted, given, true), trusted.to(true.dtype).expand_as(true).contiguous())


def floor_prior(batch, prior, predicted, step):
    """The free-floor depth G_D reads with `prior`, per sample: where the free floor ends from
    G_L's mask of the source (`predicted`, when given, for half the samples) or from the true
    mask moved by up to 1.5 rows (so G_D learns to trust it as far as G_L is right).
    Deterministic in the step."""
    n, w = prior.shape[0], prior.shape[-1]
    g = torch.Generator().manual_seed(1_000_033 * step + 11)
    rows = nets.free_floor_rows(batch["source_free_floor"])
    rows = rows + (torch.rand(n, w, generator=g) * 3.0 - 1.5).to(rows.device)
    if predicted is not None:
        pick = (torch.rand(n, 1, generator=g) < 0.5).to(rows.device)
        rows = torch.where(pick, nets.free_floor_rows(predicted), rows)
    return nets.free_floor_depth(prior, rows, batch["camera_height"])


def copy_weights(models, weights, skip=None):
    """Copies `weights` (keyed `model.parameter`) into `models` where the names match, except
    the keys of a model that start with one of `skip[model]`. A convolution whose input channels
    grew keeps the old ones and zeroes the new, one whose input channels shrank (G_S without the
    layout inputs) keeps the leading ones; tensors of other shapes, and those `weights` lacks
    (a new head), keep their initialization. Returns how many were copied."""
    skip = skip or {}
    copied = 0
    for prefix, module in models.items():
        for key, param in module.state_dict().items():
            w = weights.get(f"{prefix}.{key}")
            if w is None or key.startswith(skip.get(prefix, ())):
                continue
            with torch.no_grad():
                if w.shape == param.shape:
                    param.copy_(w)
                elif w.dim() == 4 and w.shape[0] == param.shape[0] and w.shape[2:] == param.shape[2:]:
                    # Input channels added (zero) or dropped (the leading ones kept).
                    k = min(w.shape[1], param.shape[1])
                    param.zero_()
                    param[:, :k].copy_(w[:, :k])
                else:
                    continue
            copied += 1
    return copied


def init_from_structure(models, path):
    """Starts G_D and G_L from a stage 1 checkpoint's weights (`copy_weights`: a free-floor run
    from a checkpoint without the free floor keeps everything but its new head and input)."""
    state = torch.load(path, map_location="cpu", weights_only=False)
    widths, _ = depth_shape(state["config"])
    copied = 0
    if tuple(models["depth"].decoder.widths) != widths:
        copied += nets.widen_depth(models["depth"], state["models"]["depth"], widths)
        kinds = ("layout",)
    else:
        kinds = ("depth", "layout")
    weights = {f"{k}.{p}": w for k in kinds for p, w in state["models"][k].items()}
    copied += copy_weights({k: models[k] for k in kinds}, weights)
    print(f"initialized {copied} tensors from {path}")


def init_from_onnx(models, folder, stage):
    """Copies the initializers of the exported ONNX files in `folder` into `models` by name
    (lowered exports are brought back to the training form first: `lowering.unlower`) with
    `copy_weights`; G_D's head (its output's meaning changed from depth to a residual over the
    layout) is skipped."""
    import onnx
    from onnx import numpy_helper

    from .lowering import unlower

    weights = {}
    for name in ("encoder", "upsample", "synth", "depth"):
        path = os.path.join(folder, f"{name}.onnx")
        if os.path.exists(path):
            file = {t.name: torch.from_numpy(numpy_helper.to_array(t).copy())
                    for t in onnx.load(path).graph.initializer}
            for key, w in unlower(file).items():
                weights[f"{name}.{key}" if name in ("upsample", "depth") else key] = w
    skip = {"depth": ("head.",)}
    copied = copy_weights(models, weights, skip)
    print(f"initialized {copied} tensors from {folder}")


def write_log(folder, history):
    """log.csv and loss.png (smoothed curves) of a run."""
    if not history:
        return
    keys = sorted({k for h in history for k in h})
    with open(os.path.join(folder, "log.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(history)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [k for k in keys if k not in ("step", "time", "lr", "psnr", "ssim")]
    fig, ax = plt.subplots(figsize=(7, 4))
    steps = [h["step"] for h in history]
    window = max(1, len(history) // 50)
    for k in shown:
        ys = [h.get(k, float("nan")) for h in history]
        smooth = [sum(ys[max(0, i - window + 1): i + 1]) / len(ys[max(0, i - window + 1): i + 1])
                  for i in range(len(ys))]
        ax.plot(steps, smooth, label=k)
    ax.set_xlabel("step")
    ax.set_yscale("symlog", linthresh=1e-2)  # the adversarial terms go negative
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "loss.png"), dpi=100)
    plt.close(fig)


def main(argv=None):
    Run(arguments(argv)).train()


if __name__ == "__main__":
    main()
