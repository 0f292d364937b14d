"""Tests that catch learning breaking: on ray-cast box worlds (exact depth, no renderer), a model trained on some
worlds beats a constant depth on an unseen one; each supervision mode lowers its own loss and the depth error;
--init starts from exactly the given weights; best.pt follows the smoothed validation figure."""

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("kornia")

from eval.raycast_scene import write_raycast_sequence  # noqa: E402
from render.sequence import read_sequence  # noqa: E402
from scenegen.depth_metrics import image_metrics  # noqa: E402
from train.config import TrainConfig  # noqa: E402

pytestmark = [pytest.mark.torch, pytest.mark.slow, pytest.mark.usefixtures("one_thread")]


@pytest.fixture(scope="module")
def worlds(tmp_path_factory):
    """Three training worlds, one validation world and one unseen test world (different seeds: other boxes,
    other texture, other orbit)."""
    root = tmp_path_factory.mktemp("worlds")
    make = lambda name, seed, frames: write_raycast_sequence(root / name, seed, frames, 96, 64, step_deg=2.0)
    return {"train": [make(f"train{s}", s, 10) for s in (11, 12, 13)], "val": make("val", 21, 6),
            "test": make("test", 31, 6)}


def _cfg(worlds, out, **kw):
    base = dict(data=[str(p) for p in worlds["train"]], val_data=[str(worlds["val"])], out=str(out), resolution="96x64",
                batch_size=4, epochs=1000, log_every=1000, val_every=1000, lr=5e-4)
    base.update(kw)
    return TrainConfig(**base)


def _records(run, kind):
    return [r for r in map(json.loads, (run / "metrics.jsonl").read_text().splitlines()) if r["kind"] == kind]


def _shift_aligned(pred: np.ndarray, gt: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """pred's disparity aligned to gt's by least-squares scale and shift over the valid pixels (how a model trained
    with the scale-and-shift-invariant loss is read), as depth."""
    p, g = 1.0 / pred[mask], 1.0 / gt[mask]
    s, t = np.linalg.lstsq(np.stack([p, np.ones_like(p)], axis=1), g, rcond=None)[0]
    return 1.0 / np.maximum(s / pred + t, 1e-6)


def _delta(checkpoint, sequence, shift: bool = False) -> tuple[float, float]:
    """Median-scaled delta<1.25 of the checkpoint (shift: after scale-and-shift alignment of its disparity) and of a
    constant depth, mean over the sequence's frames."""
    from train.inference import load_predictor

    seq, predictor = read_sequence(sequence), load_predictor(checkpoint)
    net, const = [], []
    for i in range(len(seq)):
        gt, mask = seq.depth(i), seq.mask(i)
        pred = predictor.predict(seq.rgb(i))
        if shift:
            pred = _shift_aligned(pred, gt, mask & (gt < 100.0))
        net.append(image_metrics(pred, gt, mask)["delta_1.25"])
        const.append(image_metrics(np.ones_like(gt), gt, mask)["delta_1.25"])
    return float(np.mean(net)), float(np.mean(const))


@pytest.mark.parametrize("mode, depth_loss", [("depth", "silog"), ("depth+pose", "silog"), ("depth", "ssi")])
def test_supervised_model_beats_a_constant_on_an_unseen_world(worlds, tmp_path, mode, depth_loss):
    from train.trainer import train

    run = train(_cfg(worlds, tmp_path / mode, supervision=mode, max_steps=60, depth_loss=depth_loss),
                log=lambda s: None)
    losses = _records(run, "train")
    first, last = np.mean([r["depth"] for r in losses[:5]]), np.mean([r["depth"] for r in losses[-5:]])
    # The SSI loss has a floor of its own (gradient matching of a 96x64 output at 4 scales) and falls less far.
    assert last < (0.8 if depth_loss == "ssi" else 0.6) * first, (first, last)
    net, const = _delta(run / "last.pt", worlds["test"], shift=depth_loss == "ssi")
    assert net > const + 0.1, (net, const)
    if mode == "depth+pose":
        assert np.mean([r["pose"] for r in losses[-5:]]) < np.mean([r["pose"] for r in losses[:5]])


def test_init_starts_from_exactly_the_given_weights(worlds, tmp_path):
    from train.checkpoint import load_checkpoint
    from train.trainer import initial_model, train

    first = train(_cfg(worlds, tmp_path / "a", supervision="depth", max_steps=2), log=lambda s: None)
    cfg = _cfg(worlds, tmp_path / "b", supervision="depth", init=str(first / "last.pt"))
    model = initial_model(cfg, resume_record=None)
    saved = load_checkpoint(first / "last.pt")["model"]
    for name, value in model.state_dict().items():
        assert torch.equal(value, saved[name]), name
    fresh = initial_model(_cfg(worlds, tmp_path / "c", supervision="depth"), resume_record=None)
    assert not all(torch.equal(v, saved[k]) for k, v in fresh.state_dict().items())


def test_best_checkpoint_follows_the_smoothed_figure_not_one_spike(worlds, tmp_path, monkeypatch):
    """Scripted validation figures 0.5, 0.9 (a spike), 0.4, 0.6, 0.7, 0.75: one validation would keep step 2;
    the mean of the last three counts from the third validation on (0.6, 0.633, 0.567, 0.683) and peaks at 6."""
    import train.trainer as trainer

    figures = iter([0.5, 0.9, 0.4, 0.6, 0.7, 0.75])
    monkeypatch.setattr(trainer.Validator, "_depth_scores", lambda self, model, device: {"value": next(figures)})
    run = trainer.train(_cfg(worlds, tmp_path / "r", supervision="depth", max_steps=6, val_every=1), log=lambda s: None)
    vals = _records(run, "val")
    assert [round(v["smoothed"], 3) for v in vals] == [0.5, 0.7, 0.6, 0.633, 0.567, 0.683]
    done = _records(run, "done")[0]
    assert done["best_step"] == 6 and done["best"] == pytest.approx(0.6833, abs=1e-3)
    from train.checkpoint import load_checkpoint

    assert load_checkpoint(run / "best.pt")["step"] == 6


def test_bf16_reaches_a_loss_like_fp32(worlds, tmp_path):
    from train.trainer import train

    loss = {}
    for p in ("fp32", "bf16"):
        run = train(_cfg(worlds, tmp_path / p, supervision="depth", max_steps=20, precision=p), log=lambda s: None)
        loss[p] = np.mean([r["loss"] for r in _records(run, "train")[-5:]])
        start = np.mean([r["loss"] for r in _records(run, "train")[:3]])
        assert loss[p] < 0.8 * start
    assert loss["bf16"] == pytest.approx(loss["fp32"], rel=0.35), loss


def test_train_takes_a_dataset_folder_with_its_splits(worlds, tmp_path):
    """--data DATASET trains on its train split and validates on its val split (never on test worlds)."""
    import shutil

    from scenegen.dataset.manifest import FORMAT, MANIFEST
    from train.trainer import train

    root = tmp_path / "dataset"
    entries = []
    for split, folder in [("train", worlds["train"][0]), ("train", worlds["train"][1]), ("val", worlds["val"]),
                          ("test", worlds["test"])]:
        shutil.copytree(folder, root / folder.name)
        entries.append({"name": folder.name, "path": folder.name, "split": split, "complete": True})
    (root / MANIFEST).write_text(json.dumps({"format": FORMAT, "sequences": entries}))
    run = train(TrainConfig(data=[str(root)], out=str(tmp_path / "run"), resolution="96x64", batch_size=4,
                            max_steps=2, supervision="depth"), log=lambda s: None)
    start = _records(run, "start")[0]
    assert sorted(map(str, start["frame_offsets"])) == sorted(str(root / w.name) for w in worlds["train"][:2])
    assert start["validation_worlds"] == [str(root / worlds["val"].name)]


def _as_sparse_real(folder, out, keep: float = 0.01, seed: int = 0):
    """A copy of a ray-cast world as a real sequence with structure-from-motion-like ground truth: `keep` of the
    depth pixels (random points), the poses of every frame, meta kind "real"."""
    import shutil

    from render.images import read_mask, write_png

    shutil.copytree(folder, out)
    rng = np.random.default_rng(seed)
    for mask_path in sorted((out / "mask").glob("*.png")):
        mask = read_mask(mask_path) & (rng.random(read_mask(mask_path).shape) < keep)
        write_png(mask_path, np.where(mask, 255, 0).astype(np.uint8))
    meta = json.loads((out / "meta.json").read_text())
    (out / "meta.json").write_text(json.dumps({**meta, "kind": "real"}))
    return out


def test_real_frames_learn_from_their_own_sfm(worlds, tmp_path):
    """--real-supervision sfm: real triplets with sparse SfM depth and poses (a hundredth of the pixels) get the
    depth loss; a real-only model so trained lowers it and beats a constant on an unseen world."""
    from train.trainer import train

    real = [str(_as_sparse_real(w, tmp_path / f"real-{w.name}", seed=k)) for k, w in enumerate(worlds["train"])]
    cfg = _cfg(worlds, tmp_path / "sfm", data=[], real=real, supervision="depth", real_supervision=["sfm"],
               max_steps=60)
    run = train(cfg, log=lambda s: None)
    losses = _records(run, "train")
    first, last = np.mean([r["depth"] for r in losses[:5]]), np.mean([r["depth"] for r in losses[-5:]])
    assert first > 0 and last < 0.6 * first, (first, last)
    net, const = _delta(run / "last.pt", worlds["test"])
    assert net > const + 0.1, (net, const)
    # photometric only: the same real frames carry no depth loss at all
    plain = train(_cfg(worlds, tmp_path / "photo", data=[], real=real, max_steps=2), log=lambda s: None)
    assert all(r["depth"] == 0.0 for r in _records(plain, "train"))


def test_real_frames_learn_from_a_teachers_labels(worlds, tmp_path):
    """--real-supervision pseudo: a teacher trained on synthetic worlds labels the real frames where it agrees with
    itself under a mirror; a real-only student learns from the labels alone (its own depth loss falls) and beats a
    constant on an unseen world."""
    from train.pseudo_labels import PseudoLabeller
    from train.trainer import train

    teacher = train(_cfg(worlds, tmp_path / "teacher", supervision="depth", max_steps=60), log=lambda s: None)
    real = [str(_as_sparse_real(w, tmp_path / f"real-{w.name}", seed=k)) for k, w in enumerate(worlds["train"])]
    labels, reliable = PseudoLabeller(str(teacher / "last.pt")).label(read_sequence(real[0]).rgb(3),
                                                                       read_sequence(real[0]).intrinsics)
    assert 0.2 < reliable.mean() <= 1.0 and np.all(labels[reliable] > 0)
    student = train(_cfg(worlds, tmp_path / "student", data=[], real=real, supervision="depth",
                         real_supervision=["photometric", "pseudo"], teacher=str(teacher / "last.pt"), max_steps=40),
                    log=lambda s: None)
    losses = _records(student, "train")
    first, last = np.mean([r["depth"] for r in losses[:5]]), np.mean([r["depth"] for r in losses[-5:]])
    assert first > 0 and last < 0.8 * first, (first, last)
    net, const = _delta(student / "last.pt", worlds["test"])
    assert net > const + 0.1, (net, const)
    # With the SfM points too, the labels brought to their depth by a smooth local scale (train/pseudo_labels.py).
    local = train(_cfg(worlds, tmp_path / "local", data=[], real=real, supervision="depth", max_steps=3,
                       real_supervision=["sfm", "pseudo"], teacher=str(teacher / "last.pt"), pseudo_scale="local"),
                  log=lambda s: None)
    assert all(r["depth"] > 0 for r in _records(local, "train"))


def test_a_real_only_run_chooses_its_checkpoint_on_held_out_sfm_depth(worlds, tmp_path):
    """Without synthetic frames, a run that its real frames' own SfM supervises validates on the sparse SfM depth of
    its held-out real frames (delta<1.25, higher is better), not on the photometric loss, which hardly follows
    depth; a real-only run without depth supervision keeps the photometric figure."""
    from train.trainer import train

    real = [str(_as_sparse_real(w, tmp_path / f"real-{w.name}", keep=0.05, seed=k)) for k, w in enumerate(worlds["train"])]
    common = dict(data=[], val_data=[], real=real, val_fraction=0.3, frame_offset=1, max_steps=4, val_every=2)
    sfm = train(_cfg(worlds, tmp_path / "sfm", supervision="depth", real_supervision=["sfm"], **common),
                log=lambda s: None)
    values = _records(sfm, "val")
    assert {r["metric"] for r in values} == {"val_delta_1.25"} and all(0.0 <= r["value"] <= 1.0 for r in values)
    photometric = train(_cfg(worlds, tmp_path / "photo", **common), log=lambda s: None)
    assert {r["metric"] for r in _records(photometric, "val")} == {"val_photometric"}
