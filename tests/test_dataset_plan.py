"""Dataset plans without rendering: the shipped plans, the task list, splits by world, bad plans (one
sentence, exit 2, nothing written), and the manifest reader the trainer uses."""

import json
from collections import Counter
from pathlib import Path

import pytest

from scenegen.atomic import atomic_write_json
from scenegen.cli import main
from scenegen.dataset.manifest import MANIFEST, is_dataset, new_manifest, sequence_folders, write_manifest
from scenegen.dataset.plan import load_plan, parse_plan
from scenegen.dataset.splits import assign_splits, split_counts
from scenegen.dataset.tasks import plan_tasks
from scenegen.errors import UserError

PLANS = Path(__file__).resolve().parents[1] / "plans"
TINY = (PLANS / "tiny.toml").read_text()


def _plan(extra: dict | None = None, **top):
    raw = {"seeds": [0, 100], "frames": 3, "render": {"resolution": "64x64"},
           "groups": [{"scene": "rural", "trajectory": "orbit", "count": 6},
                      {"scene": "urban", "trajectory": "flyover", "count": 4}],
           "split": {"train": 0.6, "val": 0.2, "test": 0.2}} | top
    return parse_plan(raw | (extra or {}), "plan test.toml")


def test_paper_like_plan_is_about_5000_frames_at_the_papers_resolution():
    plan = load_plan(PLANS / "paper_like.toml")
    tasks = plan_tasks(plan)
    frames = sum(t.frames for t in tasks)
    assert 4800 <= frames <= 5200
    assert plan.render["resolution"] == "384x224"
    kinds = {(t.scene, t.trajectory) for t in tasks}
    assert {("rural", "orbit"), ("urban", "forward"), ("rural", "flyover"), ("urban", "flyover")} <= kinds
    assert set(Counter(t.split for t in tasks)) == {"train", "val", "test"}


def test_tiny_plan_has_every_scene_kind_short_and_small():
    tasks = plan_tasks(load_plan(PLANS / "tiny.toml"))
    assert {t.scene for t in tasks} == {"rural", "urban"}
    assert len(tasks) <= 10 and all(t.frames <= 4 for t in tasks)
    assert all(t.render["resolution"] == "64x64" and t.render["samples"] <= 2 for t in tasks)
    assert {t.variant for t in tasks} >= {"dusk", "fewer-buildings"}


def test_tasks_take_distinct_seeds_in_plan_order_and_variants_keep_theirs():
    tasks = plan_tasks(_plan(variants=[{"name": "wet", "of": ["urban-flyover"], "count": 2, "rain": True}]))
    bases = [t for t in tasks if t.variant is None]
    assert [t.seed for t in bases] == list(range(10))
    assert len({t.name for t in tasks}) == len(tasks)
    variants = [t for t in tasks if t.variant == "wet"]
    assert len(variants) == 2
    by_name = {t.name: t for t in bases}
    for v in variants:
        base = by_name[v.base]
        assert (v.seed, v.trajectory, v.frames, v.split) == (base.seed, base.trajectory, base.frames, base.split)
        assert v.world["rain_probability"] == 1.0


def test_splits_are_by_world_deterministic_and_follow_the_fractions():
    plan = _plan()
    first = [(t.name, t.split) for t in plan_tasks(plan)]
    assert first == [(t.name, t.split) for t in plan_tasks(_plan())]          # same plan, same splits
    counts = Counter(s for _, s in first)
    assert counts == {"train": 6, "val": 2, "test": 2}
    # every group has a share of each split it can fill (stratified), and another split seed reshuffles
    per_group = Counter((name.rsplit("-", 1)[0], s) for name, s in first)
    assert per_group[("rural-orbit", "train")] >= 3 and per_group[("urban-flyover", "train")] >= 2
    other = [(t.name, t.split) for t in plan_tasks(_plan(split={"train": 0.6, "val": 0.2, "test": 0.2, "seed": 9}))]
    assert Counter(s for _, s in other) == counts and other != first


def test_split_helpers():
    # 5.6, 0.7, 0.7: the two largest remainders get the two worlds left
    assert split_counts({"train": 0.8, "val": 0.1, "test": 0.1}, 7) == {"train": 5, "val": 1, "test": 1}
    assert split_counts({"train": 1 / 3, "val": 1 / 3, "test": 1 / 3}, 3) == {"train": 1, "val": 1, "test": 1}
    labels = assign_splits([5, 5], {"train": 0.6, "val": 0.2, "test": 0.2}, 0)
    assert Counter(labels) == {"train": 6, "val": 2, "test": 2}
    assert labels == assign_splits([5, 5], {"train": 0.6, "val": 0.2, "test": 0.2}, 0)


def test_plan_hash_ignores_comments_and_resources_but_not_settings():
    a = _plan()
    assert a.hash() == _plan(resources={"cpus": 4}).hash()
    assert a.hash() != _plan(frames=4).hash()


BAD_PLANS = {
    "unknown key": (TINY.replace("frames = 3", "frames = 3\nframs = 4"), "unknown key 'frams'"),
    "negative count": (TINY.replace("count = 1", "count = -2", 1), "count in [[groups]] #1"),
    "impossible split": (TINY.replace("val = 0.2", "val = 0.1").replace("test = 0.2", "test = 0.05")
                         .replace("train = 0.6", "train = 0.85"), "less than one world"),
    "split not adding up": (TINY.replace("train = 0.6", "train = 0.9"), "must add up to 1"),
    "seed range too small": (TINY.replace("seeds = [100, 200]", "seeds = [100, 103]"), "hold 3 seeds"),
    "unknown scene": (TINY.replace('scene = "rural"', 'scene = "lunar"', 1), "unknown scene 'lunar'"),
    "unknown world key": (TINY.replace("size_m = 400.0", "size_m = 400.0\nsky_colour = 1"), "sky_colour"),
    "bad render key": (TINY.replace("samples = 1", "sampels = 1"), "sampels"),
    "render sets the seed": (TINY.replace("samples = 1", "samples = 1\nseed = 3"), "may not set 'seed'"),
    "bad render value": (TINY.replace("samples = 1", "samples = 0"), "--samples must be at least 1"),
    "variant of a missing group": (TINY.replace('of = ["urban-flyover"]', 'of = ["urban-fly"]', 1), "urban-fly"),
    "variant changing nothing": (TINY.replace("remove_buildings = 0.5", ""), "changes nothing"),
    "variant removing too much": (TINY.replace("remove_buildings = 0.5", "remove_buildings = 1.5"),
                                  "remove_buildings"),
    "rain under a clear sky": (TINY.replace('sky = "overcast"', 'sky = "clear"\nrain = true'), "clear sky"),
    "not TOML": ("seeds = [1, 2", "not valid TOML"),
    "no groups": ('seeds = [0, 10]\n', "at least one [[groups]]"),
}


@pytest.mark.parametrize("case", sorted(BAD_PLANS))
def test_bad_plan_is_one_sentence_exit_2_and_writes_nothing(case, tmp_path, capsys):
    text, expected = BAD_PLANS[case]
    plan = tmp_path / "plan.toml"
    plan.write_text(text)
    out = tmp_path / "out"
    assert main(["dataset", "--plan", str(plan), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_bad_options_are_refused(tmp_path, capsys):
    for extra, expected in ((["--workers", "0"], "--workers must be at least 1"),
                            (["--retries", "-1"], "--retries must be 0 or more"),
                            (["--workers", "2", "--ray", "local"], "do not go together")):
        assert main(["dataset", "--plan", str(PLANS / "tiny.toml"), "--out", str(tmp_path / "o"), *extra]) == 2
        assert expected in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_foreign_folder_and_other_plan_are_refused(tmp_path, capsys):
    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "IMG_0001.JPG").write_bytes(b"x")
    assert main(["dataset", "--plan", str(PLANS / "tiny.toml"), "--out", str(foreign)]) == 2
    assert "not a dataset" in capsys.readouterr().err
    other = tmp_path / "other"
    write_manifest(other, new_manifest(load_plan(PLANS / "paper_like.toml"), []))
    before = (other / MANIFEST).read_bytes()
    assert main(["dataset", "--plan", str(PLANS / "tiny.toml"), "--out", str(other)]) == 2
    assert "another plan" in capsys.readouterr().err
    assert (other / MANIFEST).read_bytes() == before


def test_sequence_folders_reads_complete_sequences_of_one_split(tmp_path):
    plan = load_plan(PLANS / "tiny.toml")
    tasks = plan_tasks(plan)
    manifest = new_manifest(plan, tasks)
    with pytest.raises(UserError, match="not a dataset"):
        sequence_folders(tmp_path)
    assert not is_dataset(tmp_path)
    write_manifest(tmp_path, manifest)
    assert is_dataset(tmp_path)
    with pytest.raises(UserError, match="no complete sequence in the train split"):
        sequence_folders(tmp_path, "train")
    with pytest.raises(UserError, match="unknown split"):
        sequence_folders(tmp_path, "training")
    train = [e for e in manifest["sequences"] if e["split"] == "train"]
    for e in train[:2]:
        e["complete"] = True
        (tmp_path / e["path"]).mkdir(parents=True)
        (tmp_path / e["path"] / "cameras.json").write_text("{}")
    write_manifest(tmp_path, manifest)
    assert sequence_folders(tmp_path) == [tmp_path / e["path"] for e in train[:2]]
    written = json.loads((tmp_path / MANIFEST).read_text())
    assert written["plan_hash"] == plan.hash() and written["complete"]["by_split"]["train"] == 2
    train[2]["complete"] = True            # recorded complete, folder missing: say so
    atomic_write_json(tmp_path / MANIFEST, manifest)
    with pytest.raises(UserError, match="holds no sequence"):
        sequence_folders(tmp_path)
    (tmp_path / MANIFEST).write_text("{not json")
    assert not is_dataset(tmp_path)


def test_ray_cluster_too_small_for_one_task_is_refused_before_writing(tmp_path, capsys):
    pytest.importorskip("ray")
    plan = tmp_path / "big.toml"
    plan.write_text(TINY + "\n[resources]\ncpus = 512\n")
    out = tmp_path / "out"
    assert main(["dataset", "--plan", str(plan), "--out", str(out), "--ray", "local"]) == 2
    err = capsys.readouterr().err.strip()
    assert "has 512 CPUs" in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_a_group_meters_its_own_sequences_and_other_plans_keep_their_hash():
    plain = _plan()
    groups = [{"scene": "rural", "trajectory": "orbit", "count": 6, "render": {"metering_lightness": 54.9}},
              {"scene": "urban", "trajectory": "flyover", "count": 4}]
    metered = _plan(groups=groups, render={"resolution": "64x64", "metering_lightness": 31.7})
    lightness = {t.group: t.render["metering_lightness"] for t in plan_tasks(metered)}
    assert lightness == {"rural-orbit": 54.9, "urban-flyover": 31.7}       # the group's, else the plan's
    assert all(t.render["resolution"] == "64x64" for t in plan_tasks(metered))
    assert "render" not in plain.to_json()["groups"][0]                    # no render table: the hash as before
    assert plain.hash() != _plan(groups=groups).hash()
    with pytest.raises(UserError, match="'resolution' in the render table of .* cannot differ between groups"):
        _plan(groups=[{**groups[0], "render": {"resolution": "32x32"}}])
