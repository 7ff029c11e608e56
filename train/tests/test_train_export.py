"""A few training steps of both stages on the committed sample, resume, ONNX export, and the
exported graphs run by tract equal to PyTorch (1e-3)."""

import json
import os

import numpy as np
import pytest
import torch

from pnvs_train import export, nets, train


@pytest.fixture(scope="module")
def runs(sample_sets, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    common = ["--data", *sample_sets, "--size", "128x256", "--batch", "2", "--threads", "2"]
    structure = os.path.join(out, "structure")
    train.main(["structure", *common, "--out", structure, "--steps", "3", "--save-every", "2"])
    synthesis = os.path.join(out, "synthesis")
    args = ["synthesis", *common, "--out", synthesis, "--structure", os.path.join(structure, "last.pt")]
    train.main([*args, "--steps", "2"])
    train.main([*args, "--steps", "3", "--resume"])
    no_prior = os.path.join(out, "no_prior")
    train.main(["synthesis", *common, "--out", no_prior, "--structure", os.path.join(structure, "last.pt"),
                "--steps", "1", "--no-prior", "--no-upsample"])
    return structure, synthesis, no_prior


def run_in_tract(tract, path, inputs):
    """The outputs of the ONNX file at `path` run by tract on `inputs` (torch tensors), as
    tract values."""
    model = tract.onnx().load(path)
    for i, x in enumerate(inputs):
        model.set_input_fact(i, f"{','.join(map(str, x.shape))},f32")
    return model.into_model().into_runnable().run([x.numpy() for x in inputs])


def test_training_writes_resumable_checkpoints_and_curves(runs):
    structure, synthesis, _ = runs
    s = torch.load(os.path.join(structure, "last.pt"), weights_only=False)
    g = torch.load(os.path.join(synthesis, "last.pt"), weights_only=False)
    assert s["step"] == 3 and g["step"] == 3, "the resumed run continues at step 2"
    assert len(g["history"]) == 3 and all(np.isfinite(h["loss"]) for h in g["history"])
    assert "consistency" in g["history"][-1] and "adv" in g["history"][-1]
    for run in runs[:2]:
        assert os.path.getsize(os.path.join(run, "loss.png")) > 1000
        assert os.path.exists(os.path.join(run, "log.csv"))
    # Frozen in the synthesis stage: G_D is the structure checkpoint's.
    for k, v in s["models"]["depth"].items():
        assert torch.equal(v, g["models"]["depth"][k])


def test_export_runs_in_tract_like_pytorch(runs, tmp_path):
    tract = pytest.importorskip("tract")
    structure, synthesis, _ = runs
    models = export.load(os.path.join(structure, "last.pt"), os.path.join(synthesis, "last.pt"))
    paths = export.export(models, str(tmp_path), (128, 256))
    meta = json.load(open(os.path.join(tmp_path, "model.json")))
    assert meta["height"] == 128 and meta["upsample"] and meta["channels"] == 16
    assert meta["core_upsampling"]
    torch.manual_seed(0)
    c = meta["channels"]
    image = torch.rand(1, 3, 128, 256)
    feats = torch.rand(1, c, 128, 256)
    b, cm = torch.rand(1, 3, 128, 256), torch.rand(1, 1, 128, 256)
    with torch.no_grad():
        prior = 1.0 + 4.0 * torch.rand(1, 1, 128, 256)
        expected = {
            "encoder": nets.Encoders(models["layout"], models["features"])(image),
            "depth": (models["depth"](image, prior),),
            "upsample": (models["upsample"](feats),),
            "synth": (models["synthesis"](feats, b, cm),),
        }
    # upsample.onnx takes the features upsampled (by pnvs-core in the pipeline).
    inputs = {"encoder": [image], "depth": [image, prior], "upsample": [nets.up(feats)],
              "synth": [feats, b, cm]}
    for name, path in paths.items():
        outs = run_in_tract(tract, path, inputs[name])
        assert len(outs) == len(expected[name])
        for got, want in zip(outs, expected[name]):
            got = got.to_numpy()
            assert got.shape == tuple(want.shape)
            worst = float(np.abs(got - want.numpy()).max())
            assert worst <= 1e-3, f"{name}: differs from PyTorch by {worst}"


def test_torchrun_trains_with_two_processes(sample_sets, tmp_path):
    """DDP (gloo on CPU): two processes, one checkpoint, the same weights on both."""
    import subprocess
    import sys

    out = tmp_path / "ddp"
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
           "-m", "pnvs_train.train", "structure", "--data", *sample_sets, "--out", str(out),
           "--batch", "2", "--steps", "2", "--threads", "1"]
    subprocess.run(cmd, check=True, cwd=os.path.dirname(os.path.dirname(__file__)),
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=300)
    state = torch.load(out / "last.pt", weights_only=False)
    assert state["step"] == 2


def test_ablation_exports_keep_the_interface(runs, tmp_path):
    """Without the layout prior G_S ignores B_t and C_t, and without upsampling there is no
    upsample.onnx; synth.onnx still takes all three inputs."""
    tract = pytest.importorskip("tract")
    structure, _, no_prior = runs
    paths = export.export(export.load(os.path.join(structure, "last.pt"), os.path.join(no_prior, "last.pt")),
                          str(tmp_path), (128, 256))
    assert "upsample" not in paths
    meta = json.load(open(os.path.join(tmp_path, "model.json")))
    assert not meta["upsample"] and not meta["layout_prior"]
    model = tract.onnx().load(paths["synth"])
    assert model.input_count() == 3


def test_a_synthesis_net_with_fewer_blocks_starts_from_the_first_ones(sample_sets, runs, tmp_path):
    """`--synth-blocks` with `--init-onnx`: the kept dilated blocks start as the exported G_S's
    first ones, the checkpoint says how many there are, and the export builds that G_S."""
    tract = pytest.importorskip("tract")
    structure, synthesis, _ = runs
    structure = os.path.join(structure, "last.pt")
    four = export.load(structure, os.path.join(synthesis, "last.pt"))
    export.export(four, str(tmp_path / "four"), (128, 256))
    out = str(tmp_path / "two")
    train.main(["synthesis", "--data", *sample_sets, "--size", "128x256", "--batch", "2",
                "--threads", "2", "--out", out, "--structure", structure, "--init-onnx",
                str(tmp_path / "four"), "--synth-blocks", "2", "--steps", "1", "--lr", "1e-12"])
    two = export.load(structure, os.path.join(out, "last.pt"))
    assert len(two["synthesis"].blocks) == 2 and len(four["synthesis"].blocks) == 4
    kept = four["synthesis"].blocks.state_dict()
    for key, value in two["synthesis"].blocks.state_dict().items():
        # Lowered exports come back through a least-squares solve; one step at lr 1e-12.
        assert torch.allclose(value, kept[key], rtol=0, atol=1e-5), key
    paths = export.export(two, str(tmp_path / "exported"), (128, 256))
    torch.manual_seed(2)
    inputs = [torch.rand(1, 16, 128, 256), torch.rand(1, 3, 128, 256), torch.rand(1, 1, 128, 256)]
    with torch.no_grad():
        want = two["synthesis"](*inputs).numpy()
    got = run_in_tract(tract, paths["synth"], inputs)[0].to_numpy()
    assert float(np.abs(got - want).max()) <= 1e-3


def test_untrained_depth_net_returns_the_layout_depth():
    """G_D predicts a residual over its prior: with its zero-initialized head it is the prior."""
    torch.manual_seed(0)
    image, prior = torch.rand(2, 3, 32, 64), 0.5 + 5.0 * torch.rand(2, 1, 32, 64)
    with torch.no_grad():
        out = nets.DepthNet()(image, prior)
    assert torch.allclose(out, prior, rtol=1e-5)


def test_choose_prior_mixes_the_layout_depths(sample_sets):
    from pnvs_train import data

    items = data.PanoramaPairs(sample_sets, "train", (128, 256))
    batch = torch.utils.data.default_collate([items[i] for i in range(len(items))][:8])
    assert {"source_layout_depth", "source_perturbed_depth"} <= set(batch)
    seen = set()
    for step in range(40):
        prior = train.choose_prior(batch, step)
        for k in range(prior.shape[0]):
            for name in ("source_layout_depth", "source_perturbed_depth"):
                if torch.equal(prior[k], batch[name][k]):
                    seen.add(name)
            if torch.all(prior[k] == 2.5):
                seen.add("flat")
    assert seen == {"source_layout_depth", "source_perturbed_depth", "flat"}, seen


def test_init_from_onnx_copies_matching_weights(runs, tmp_path):
    structure, synthesis, _ = runs
    models = export.load(os.path.join(structure, "last.pt"), os.path.join(synthesis, "last.pt"))
    export.export(models, str(tmp_path), (128, 256))
    fresh = {"depth": nets.DepthNet(), "layout": nets.LayoutNet(), "features": nets.FeatureNet(),
             "upsample": nets.Upsample(), "synthesis": nets.SynthesisNet()}
    train.init_from_onnx(fresh, str(tmp_path), "synthesis")
    for name in ("layout", "features", "upsample", "synthesis"):
        for key, value in models[name].state_dict().items():
            # Lowered exports (what export writes) come back through a least-squares solve.
            assert torch.allclose(fresh[name].state_dict()[key], value, rtol=0, atol=1e-6), f"{name}.{key}"
    # G_D's head is left at zero: its meaning may differ from the exported model's.
    assert torch.count_nonzero(fresh["depth"].head.conv.weight) == 0
    assert torch.equal(fresh["depth"].encoder.stem.conv.weight, models["depth"].encoder.stem.conv.weight)


def test_free_floor_model_trains_exports_and_runs_in_tract(sample_sets, runs, tmp_path):
    """Stage 1 with the free floor, stage 2 over it, the export's extra output and input, and
    tract equal to PyTorch; the warm start's new input channel is zero, so G_D starts as the
    network it came from."""
    tract = pytest.importorskip("tract")
    common = ["--data", *sample_sets, "--size", "128x256", "--batch", "2", "--threads", "2"]
    structure = os.path.join(tmp_path, "structure")
    train.main(["structure", *common, "--out", structure, "--steps", "2", "--free-floor"])
    s = torch.load(os.path.join(structure, "last.pt"), weights_only=False)
    assert s["config"]["free_floor"] and "floor" in "".join(s["models"]["layout"])
    assert all(np.isfinite(h["loss"]) for h in s["history"])
    synthesis = os.path.join(tmp_path, "synthesis")
    train.main(["synthesis", *common, "--out", synthesis, "--structure", os.path.join(structure, "last.pt"),
                "--steps", "1"])
    models = export.load(os.path.join(structure, "last.pt"), os.path.join(synthesis, "last.pt"))
    out = os.path.join(tmp_path, "models")
    paths = export.export(models, out, (128, 256))
    assert json.load(open(os.path.join(out, "model.json")))["free_floor"]
    torch.manual_seed(1)
    image = torch.rand(1, 3, 128, 256)
    prior, floor = 1.0 + 4.0 * torch.rand(1, 1, 128, 256), 1.0 + 4.0 * torch.rand(1, 1, 128, 256)
    with torch.no_grad():
        expected = {"encoder": nets.Encoders(models["layout"], models["features"])(image),
                    "depth": (models["depth"](image, prior, floor),)}
    inputs = {"encoder": [image], "depth": [image, prior, floor]}
    for name in ("encoder", "depth"):
        outs = run_in_tract(tract, paths[name], inputs[name])
        assert len(outs) == len(expected[name]) == {"encoder": 4, "depth": 1}[name]
        for got, want in zip(outs, expected[name]):
            assert float(np.abs(got.to_numpy() - want.numpy()).max()) <= 1e-3, name
    # A warm start from a model without the free floor: the new input channel starts at zero.
    plain = os.path.join(tmp_path, "plain")
    export.export(export.load(os.path.join(runs[0], "last.pt"), os.path.join(runs[1], "last.pt")), plain, (128, 256))
    fresh = {"depth": nets.DepthNet(free_floor=True), "layout": nets.LayoutNet(free_floor=True)}
    train.init_from_onnx(fresh, plain, "structure")
    stem = fresh["depth"].encoder.stem.conv.weight
    assert stem.shape[1] == 5 and torch.count_nonzero(stem[:, 4]) == 0


def test_depth_only_keeps_the_layout_net_and_trains_the_depth_net(sample_sets, runs, tmp_path):
    """`--depth-only` from a stage 1 checkpoint: G_L comes out bit for bit as it went in (its
    weights and its normalization statistics), G_D does not, and the checkpoint says so."""
    start = os.path.join(runs[0], "last.pt")
    out = os.path.join(tmp_path, "depth-only")
    train.main(["structure", "--data", *sample_sets, "--size", "128x256", "--batch", "2",
                "--threads", "2", "--out", out, "--init-structure", start, "--steps", "2",
                "--depth-only", "--w-objects", "3", "--lr", "1e-3"])
    before = torch.load(start, weights_only=False)["models"]
    after = torch.load(os.path.join(out, "last.pt"), weights_only=False)
    assert after["config"]["depth_only"] and after["config"]["w_objects"] == 3
    for key, value in before["layout"].items():
        assert torch.equal(value, after["models"]["layout"][key]), key
    changed = [k for k, v in before["depth"].items() if not torch.equal(v, after["models"]["depth"][k])]
    assert changed, "G_D was not trained"
    assert all(np.isfinite(h["depth"]) for h in after["history"])


def test_layout_only_keeps_the_depth_net_and_trains_the_layout_net(sample_sets, runs, tmp_path):
    """`--layout-only` from a stage 1 checkpoint: G_D comes out bit for bit as it went in (its
    weights and its normalization statistics), G_L does not, and the checkpoint says so."""
    start = os.path.join(runs[0], "last.pt")
    out = os.path.join(tmp_path, "layout-only")
    train.main(["structure", "--data", *sample_sets, "--size", "128x256", "--batch", "2",
                "--threads", "2", "--out", out, "--init-structure", start, "--steps", "2",
                "--layout-only", "--lr", "1e-3"])
    before = torch.load(start, weights_only=False)["models"]
    after = torch.load(os.path.join(out, "last.pt"), weights_only=False)
    assert after["config"]["layout_only"] and not after["config"]["depth_only"]
    for key, value in before["depth"].items():
        assert torch.equal(value, after["models"]["depth"][key]), key
    changed = [k for k, v in before["layout"].items() if not torch.equal(v, after["models"]["layout"][k])]
    assert changed, "G_L was not trained"
    assert all(np.isfinite(h["layout"]) for h in after["history"])
    with pytest.raises(SystemExit):
        train.arguments(["structure", "--data", "x", "--out", "y", "--layout-only", "--depth-only"])


def test_object_weight_counts_the_pixels_in_front_of_the_room():
    """The depth loss with `w_objects`: a pixel 10 % in front of the room weighs 1 + w, one 2 % in
    front (within the margin) and one on the wall weigh 1, one without a reading nothing."""
    from pnvs_train import losses

    layout = torch.full((1, 1, 1, 4), 4.0)
    target = torch.tensor([[[[3.6, 3.92, 4.0, 0.0]]]])
    pred = torch.tensor([[[[4.0, 4.0, 4.4, 9.0]]]])
    e = [abs(np.log(4.0 / 3.6)), abs(np.log(4.0 / 3.92)), abs(np.log(4.4 / 4.0))]
    plain = losses.depth_loss(pred, target)
    weighted = losses.depth_loss(pred, target, layout, 3.0)
    assert abs(float(plain) - sum(e) / 3) < 1e-6
    assert abs(float(weighted) - (4 * e[0] + e[1] + e[2]) / 6) < 1e-6
    assert float(losses.depth_loss(pred, target, layout, 0.0)) == float(plain)


def test_berhu_is_l1_up_to_its_threshold_and_quadratic_beyond():
    """The reverse Huber depth loss: a log error below `berhu` counts as in L1, one beyond it as
    (e² + c²) / 2c, which meets L1 at c and grows faster: a whole object left on the wall costs
    more than in L1."""
    from pnvs_train import losses

    target = torch.tensor([[[[2.0, 2.0]]]])
    c = 0.1
    for ratio in (1.05, np.exp(c), 1.5):
        pred = torch.tensor([[[[2.0 * ratio, 2.0]]]])
        e = abs(np.log(ratio))
        want = e if e <= c else (e * e + c * c) / (2 * c)
        got = float(losses.depth_loss(pred, target, berhu=c))
        assert abs(got - want / 2) < 1e-6, (ratio, got, want)
        assert got >= float(losses.depth_loss(pred, target)) - 1e-7
    assert float(losses.depth_loss(torch.tensor([[[[3.0, 2.0]]]]), target, berhu=0.0)) == float(
        losses.depth_loss(torch.tensor([[[[3.0, 2.0]]]]), target))


def test_a_widened_depth_net_starts_as_the_one_it_came_from(tmp_path):
    """`widen_depth` copies a G_D into a wider, deeper one that computes the same function (new
    channels feed zero weights, new residual blocks are the identity), which then trains: its
    new weights get gradients. A narrower target is refused."""
    torch.manual_seed(3)
    small = nets.DepthNet(free_floor=True)
    with torch.no_grad():
        for p in small.parameters():
            # Small enough that the residual stays inside G_D's clamp (gradients flow).
            p.copy_(0.05 * torch.randn(p.shape))
    wide = nets.DepthNet((8, 16, 32, 96, 128), free_floor=True, blocks=2)
    assert nets.widen_depth(wide, small.state_dict(), nets.DEPTH_WIDTHS) == len(small.state_dict())
    image, prior = torch.rand(2, 3, 32, 64), 0.5 + 5.0 * torch.rand(2, 1, 32, 64)
    floor = prior * 0.8
    with torch.no_grad():
        want, got = small.eval()(image, prior, floor), wide.eval()(image, prior, floor)
    assert float((got - want).abs().max()) <= 1e-5 * float(want.abs().max())
    # A wrong channel mapping would change the function: shifting the skip part of a decoder
    # level's input by one channel does.
    broken = nets.DepthNet((8, 16, 32, 96, 128), free_floor=True, blocks=2)
    nets.widen_depth(broken, small.state_dict(), nets.DEPTH_WIDTHS)
    with torch.no_grad():
        w = broken.decoder.levels[3].conv.weight
        w.copy_(torch.roll(w, 1, dims=1))
        assert float((broken.eval()(image, prior, floor) - want).abs().max()) > 1e-3
    wide.train()
    torch.log(wide(image, prior, floor)).mean().backward()
    # The zero weights out of the new channels (the coarser part of the first level whose width
    # did not change) are where the new capacity starts to learn.
    out_of_new = wide.decoder.levels[2].conv.weight.grad[:, 64:96]
    assert float(out_of_new.abs().max()) > 0
    assert float(wide.blocks[0].b.conv.weight.grad.abs().max()) > 0
    with pytest.raises(ValueError):
        nets.widen_depth(nets.DepthNet(free_floor=True), wide.state_dict(), (8, 16, 32, 96, 128))


def free_floor_start(sample_sets, tmp_path):
    """The flags of a one-step free-floor structure run on the sample sets, and the folder of
    such a run made in `tmp_path/start`, for a run to start from."""
    common = ["--data", *sample_sets, "--size", "128x256", "--batch", "2", "--threads", "2",
              "--free-floor"]
    start = os.path.join(tmp_path, "start")
    train.main(["structure", *common, "--out", start, "--steps", "1"])
    return common, start


def test_a_wider_depth_net_trains_from_a_narrower_checkpoint_and_exports(sample_sets, runs, tmp_path):
    """`--depth-widths` and `--depth-blocks` from a checkpoint of the default G_D: the run starts
    from the widened weights, its checkpoint names the shape, and the export builds that shape
    (tract equal to PyTorch)."""
    tract = pytest.importorskip("tract")
    common, start = free_floor_start(sample_sets, tmp_path)
    wide = os.path.join(tmp_path, "wide")
    train.main(["structure", *common, "--out", wide, "--steps", "1", "--depth-only",
                "--init-structure", os.path.join(start, "last.pt"),
                "--depth-widths", "8,16,32,96,128", "--depth-blocks", "1"])
    s = torch.load(os.path.join(wide, "last.pt"), weights_only=False)
    assert tuple(s["config"]["depth_widths"]) == (8, 16, 32, 96, 128) and s["config"]["depth_blocks"] == 1
    models = export.load(os.path.join(wide, "last.pt"))
    assert models["depth"].decoder.widths == [8, 16, 32, 96, 128] and len(models["depth"].blocks) == 1
    paths = export.export({**export.load(os.path.join(wide, "last.pt"), os.path.join(runs[1], "last.pt"))},
                          os.path.join(tmp_path, "models"), (128, 256))
    torch.manual_seed(2)
    image = torch.rand(1, 3, 128, 256)
    prior, floor = 1.0 + 4.0 * torch.rand(1, 1, 128, 256), 1.0 + 4.0 * torch.rand(1, 1, 128, 256)
    with torch.no_grad():
        want = models["depth"](image, prior, floor).numpy()
    got = run_in_tract(tract, paths["depth"], [image, prior, floor])[0].to_numpy()
    assert float(np.abs(got - want).max()) <= 1e-3


def test_a_given_room_moves_the_walls_and_keeps_the_furniture():
    """`trust_room`: a given room's target is the scene with its surfaces moved to that room
    (scaled by the given over the true layout depth) and what stands in front of them kept, no
    farther than the given room; a sample told its room is estimated keeps its prior and the
    rendered depth, and the trust map says which is which."""
    true = torch.full((2, 1, 1, 4), 4.0)
    depth = torch.tensor([[[[4.0, 3.9, 2.0, 0.0]]], [[[4.0, 3.9, 2.0, 0.0]]]])
    perturbed = torch.tensor([[[[5.0, 5.0, 5.0, 5.0]]], [[[3.0, 3.0, 1.5, 3.0]]]])
    batch = {"source_layout_depth": true, "source_depth": depth, "source_perturbed_depth": perturbed}
    estimate = torch.full_like(true, 3.3)
    prior, target, layout, trust = train.trust_room(batch, estimate, step=0, share=0.0)
    assert torch.equal(prior, estimate) and torch.equal(target, depth) and torch.equal(layout, true)
    assert float(trust.abs().max()) == 0.0
    for step in range(40):
        prior, target, layout, trust = train.trust_room(batch, estimate, step=step, share=1.0)
        assert float(trust.min()) == 1.0 and torch.equal(prior, layout)
        for i in range(2):
            if torch.equal(prior[i], true[i]):
                assert torch.equal(target[i], depth[i])
                continue
            assert torch.equal(prior[i], perturbed[i])
            ratio = perturbed[i, 0, 0, :2] / 4.0
            assert torch.allclose(target[i, 0, 0, :2], depth[i, 0, 0, :2] * ratio)
            # The object 2 m away stays, unless the given room is nearer; no reading stays none.
            assert float(target[i, 0, 0, 2]) == min(2.0, float(perturbed[i, 0, 0, 2]))
            assert float(target[i, 0, 0, 3]) == 0.0
    # With the scaled rooms `pnvs layout-maps` draws, half of the given rooms are those.
    batch["source_scaled_depth"] = torch.full_like(true, 5.2)
    picked = set()
    for step in range(40):
        prior, _, _, _ = train.trust_room(batch, estimate, step=step, share=1.0, scaled=True)
        picked.update(float(p) for p in prior[:, 0, 0, 0])
    assert 5.2 in {round(p, 4) for p in picked} and 4.0 in picked


def test_a_depth_net_that_reads_the_rooms_trust_trains_and_exports(sample_sets, runs, tmp_path):
    """`--room-trust` from a checkpoint without it: the run starts with the new input at zero
    (G_D's function unchanged), its checkpoint says so, and the export takes `room_trust` as
    its last input (tract equal to PyTorch, with the room given and estimated)."""
    tract = pytest.importorskip("tract")
    common, start = free_floor_start(sample_sets, tmp_path)
    trusted = os.path.join(tmp_path, "trusted")
    train.main(["structure", *common, "--out", trusted, "--steps", "1", "--depth-only",
                "--init-structure", os.path.join(start, "last.pt"), "--room-trust", "--lr", "1e-12"])
    s = torch.load(os.path.join(trusted, "last.pt"), weights_only=False)
    assert s["config"]["room_trust"]
    stem = s["models"]["depth"]["encoder.stem.conv.weight"]
    assert stem.shape[1] == 6 and float(stem[:, 5].abs().max()) < 1e-9
    models = export.load(os.path.join(trusted, "last.pt"), os.path.join(runs[1], "last.pt"))
    assert models["depth"].room_trust
    out = os.path.join(tmp_path, "models")
    paths = export.export(models, out, (128, 256))
    assert json.load(open(os.path.join(out, "model.json")))["room_trust"]
    torch.manual_seed(4)
    image = torch.rand(1, 3, 128, 256)
    prior, floor = 1.0 + 4.0 * torch.rand(1, 1, 128, 256), 1.0 + 4.0 * torch.rand(1, 1, 128, 256)
    with torch.no_grad():
        models["depth"].encoder.stem.conv.weight[:, 5] = 0.5
    paths = export.export(models, out, (128, 256))
    outs = []
    for value in (0.0, 1.0):
        trust = torch.full((1, 1, 128, 256), value)
        with torch.no_grad():
            want = models["depth"](image, prior, floor, trust).numpy()
        got = run_in_tract(tract, paths["depth"], [image, prior, floor, trust])[0].to_numpy()
        assert float(np.abs(got - want).max()) <= 1e-3
        outs.append(want)
    assert float(np.abs(outs[0] - outs[1]).max()) > 1e-3


def test_a_run_resumed_at_its_end_takes_no_step(sample_sets, runs, tmp_path):
    """`--resume` of a run whose budget is spent leaves it as it is: no step at the dropped
    learning rate (a second stage with other flags resumes where the first ended)."""
    import shutil

    run = os.path.join(tmp_path, "structure")
    shutil.copytree(runs[0], run)
    before = torch.load(os.path.join(run, "last.pt"), weights_only=False)
    train.main(["structure", "--data", *sample_sets, "--size", "128x256", "--batch", "2",
                "--threads", "2", "--out", run, "--steps", str(before["step"]), "--resume"])
    after = torch.load(os.path.join(run, "last.pt"), weights_only=False)
    assert after["step"] == before["step"] and len(after["history"]) == len(before["history"])
    for key, value in before["models"]["depth"].items():
        assert torch.equal(value, after["models"]["depth"][key]), key
