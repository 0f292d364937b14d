"""`scenegen dataset` end to end with Cycles: the tiny plan with 1 and 2 local workers, on Ray started
locally, and with a fresh process per sequence gives identical files; a worker process kept for many
sequences, and replaced when it dies; the manifest contract; rendered variants; reruns; failures retried and
reported without stopping the others; the dry run. Tiny worlds, 64x64, one sample."""

import json
import os
import signal
from pathlib import Path

import pytest

from render.dataset import TasksFailed, build_dataset
from render.dataset.worker import WorkerProcess
from render.sequence import read_sequence
from scenegen.cli import main
from scenegen.dataset.manifest import MANIFEST, file_checksums, sequence_folders
from scenegen.dataset.plan import load_plan
from scenegen.dataset.tasks import plan_tasks

pytestmark = [pytest.mark.blender, pytest.mark.slow]

pytest.importorskip("bpy")

TINY = Path(__file__).resolve().parents[1] / "plans" / "tiny.toml"


def small_plan(groups: list[tuple[str, str, int]], seeds=(40, 50), frames: int = 2, extra: str = "") -> str:
    """A plan of small, coarse worlds at 64x48 with one sample: groups of (scene, trajectory, count)."""
    text = (f"seeds = [{seeds[0]}, {seeds[1]}]\nframes = {frames}\n"
            "[render]\nresolution = \"64x48\"\nsamples = 1\ntexture_size = 32\n"
            "[world]\nsize_m = 400.0\nrural_grid_m = 5.0\nurban_grid_m = 8.0\n" + extra)
    return text + "".join(f"[[groups]]\nscene = \"{s}\"\ntrajectory = \"{t}\"\ncount = {n}\n" for s, t, n in groups)


SMALL = small_plan([("urban", "flyover", 2)])


def _checksums(manifest):
    return {e["name"]: e["checksums"] for e in manifest["sequences"]}


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    root = tmp_path_factory.mktemp("tiny") / "one"
    lines = []
    manifest = build_dataset(TINY, root, workers=1, log=lines.append)
    return root, manifest, lines


def test_one_worker_renders_every_sequence_with_progress(one_worker):
    root, manifest, lines = one_worker
    assert all(e["complete"] for e in manifest["sequences"]) and not manifest["failed"]
    progress = [line for line in lines if "frames/s" in line and "ETA" in line]
    assert len(progress) >= len(manifest["sequences"])
    assert "8/8 sequences" in progress[-1]


def test_manifest_contract(one_worker):
    root, manifest, _ = one_worker
    on_disk = json.loads((root / MANIFEST).read_text())
    assert on_disk["plan_hash"] == manifest["plan_hash"] and on_disk["plan"]["name"] == "tiny"
    for entry in on_disk["sequences"]:
        for key in ("name", "path", "split", "seed", "scene", "trajectory", "frames", "complete", "checksums"):
            assert key in entry
        assert entry["split"] in ("train", "val", "test") and not Path(entry["path"]).is_absolute()
        assert entry["checksums"] == file_checksums(root / entry["path"])
        assert len([p for p in entry["checksums"] if p.startswith("rgb/")]) == entry["frames"]
    train = sequence_folders(root, "train")
    assert [f.name for f in train] == [e["name"] for e in on_disk["sequences"] if e["split"] == "train"]
    assert len(read_sequence(train[0])) == 3
    meta = json.loads((train[0] / "meta.json").read_text())
    assert meta["config"]["out"] == f"sequences/{train[0].name}"     # relative: the same bytes anywhere


def test_two_local_workers_give_identical_files(one_worker, tmp_path):
    manifest = build_dataset(TINY, tmp_path / "two", workers=2, log=lambda line: None)
    assert _checksums(manifest) == _checksums(one_worker[1])


def test_a_fresh_process_per_sequence_gives_the_files_of_one_process_for_all(one_worker, tmp_path):
    # one_worker rendered all 8 sequences (variants included) in one long-lived worker process
    manifest = build_dataset(TINY, tmp_path / "fresh", workers=2, tasks_per_process=1, log=lambda line: None)
    assert _checksums(manifest) == _checksums(one_worker[1])


def test_a_worker_process_renders_many_sequences_and_a_dead_one_is_replaced(tmp_path):
    plan = tmp_path / "small.toml"
    plan.write_text(small_plan([("rural", "forward", 3)]))
    tasks = plan_tasks(load_plan(plan))
    root = tmp_path / "ds"
    worker = WorkerProcess(root, tasks_per_process=2)
    logs = root / "logs"

    def render(task):
        return worker.run(task, logs / f"{task.name}.log", logs / f".{task.name}.json")

    assert render(tasks[0])["ok"]
    first = worker.pid
    assert first is not None and render(tasks[1])["ok"]
    assert worker.pid is None                          # its two tasks done, the process was let go
    (root / tasks[1].path / "cameras.json").unlink()   # so that the next task has something to render
    assert render(tasks[2])["ok"] and worker.pid not in (None, first)
    os.kill(worker.pid, signal.SIGKILL)                # e.g. the out-of-memory killer, between two tasks
    died = render(tasks[1])
    assert not died["ok"] and "exited with code -9" in died["error"] and worker.pid is None
    again = render(tasks[1])                           # a fresh process takes over
    assert again["ok"] and again["result"]["frames_written"] == 2
    worker.close()
    for task in tasks:
        assert (root / task.path / "cameras.json").is_file()


def test_ray_local_gives_identical_files(one_worker, tmp_path):
    pytest.importorskip("ray")
    lines = []
    manifest = build_dataset(TINY, tmp_path / "ray", ray_address="local", log=lines.append)
    assert any("Ray (local" in line for line in lines)
    assert _checksums(manifest) == _checksums(one_worker[1])


def test_rendered_variants_share_depth_where_only_the_light_changed(one_worker):
    sums = _checksums(one_worker[1])
    base, dusk = sums["urban-flyover-000105"], sums["urban-flyover-000105-dusk"]
    fewer = sums["urban-flyover-000105-fewer-buildings"]
    depth = [p for p in base if p.startswith("depth/")]
    assert all(dusk[p] == base[p] for p in depth + ["cameras.json"])
    assert any(dusk[p] != base[p] for p in base if p.startswith("rgb/"))
    assert fewer["cameras.json"] == base["cameras.json"]
    assert any(fewer[p] != base[p] for p in depth)


def test_rerun_renders_nothing(one_worker):
    root, manifest, _ = one_worker
    stamps = {p: p.stat().st_mtime_ns for p in (root / "sequences").rglob("*") if p.is_file()}
    lines = []
    again = build_dataset(TINY, root, workers=2, log=lines.append)
    assert "nothing to do" in lines[-1]
    assert _checksums(again) == _checksums(manifest)
    assert stamps == {p: p.stat().st_mtime_ns for p in (root / "sequences").rglob("*") if p.is_file()}


def test_every_sequence_records_its_code_and_a_rerun_names_those_of_other_code(one_worker, tmp_path):
    import shutil

    from scenegen.dataset.code_digest import code_digest

    root, manifest, _ = one_worker
    assert {e["code"] for e in manifest["sequences"]} == {code_digest()}
    copy = tmp_path / "copy"
    shutil.copytree(root, copy)
    doc = json.loads((copy / MANIFEST).read_text())
    doc["sequences"][0]["code"] = "0" * 64            # rendered by another checkout
    del doc["sequences"][1]["code"]                    # rendered before datasets recorded it
    (copy / MANIFEST).write_text(json.dumps(doc))
    stamps = {p: p.stat().st_mtime_ns for p in (copy / "sequences").rglob("*") if p.is_file()}
    lines = []
    again = build_dataset(TINY, copy, workers=1, log=lines.append)
    notes = [line for line in lines if "other code" in line]
    assert len(notes) == 1 and "2 of 8 complete sequences" in notes[0]
    assert doc["sequences"][0]["name"] in notes[0] and "nothing to do" in lines[-1]
    assert _checksums(again) == _checksums(manifest)       # kept, not rendered again
    assert stamps == {p: p.stat().st_mtime_ns for p in (copy / "sequences").rglob("*") if p.is_file()}
    quiet = []
    build_dataset(TINY, root, workers=1, log=quiet.append)
    assert not [line for line in quiet if "other code" in line]


def test_a_complete_dataset_is_read_while_another_run_holds_it(one_worker):
    from scenegen.atomic import folder_lock

    root, manifest, _ = one_worker
    with folder_lock(root, "scenegen dataset"):     # another runner (a second training of the same plan)
        lines = []
        again = build_dataset(TINY, root, workers=1, log=lines.append)
    assert "nothing to do" in lines[-1] and _checksums(again) == _checksums(manifest)


def test_failed_task_is_retried_reported_with_its_seed_and_others_finish(tmp_path, capsys):
    plan = tmp_path / "small.toml"
    plan.write_text(SMALL)
    root = tmp_path / "ds"
    blocked = root / "sequences" / "urban-flyover-000041"
    blocked.mkdir(parents=True)
    (blocked / "notes.txt").write_text("not a sequence")
    assert main(["dataset", "--plan", str(plan), "--out", str(root), "--workers", "2", "--retries", "1"]) == 1
    err = capsys.readouterr().err
    assert "retry 1/1" in err and "urban-flyover-000041 (seed 41)" in err and "already holds other data" in err
    manifest = json.loads((root / MANIFEST).read_text())
    state = {e["name"]: e["complete"] for e in manifest["sequences"]}
    assert state == {"urban-flyover-000040": True, "urban-flyover-000041": False}
    assert [(f["name"], f["seed"]) for f in manifest["failed"]] == [("urban-flyover-000041", 41)]
    with pytest.raises(TasksFailed) as failure:
        build_dataset(plan, root, workers=1, retries=0, log=lambda line: None)
    assert failure.value.exit_code == 1 and "seed 41" in str(failure.value)
    (blocked / "notes.txt").unlink()
    lines = []
    manifest = build_dataset(plan, root, workers=1, retries=0, log=lines.append)
    assert all(e["complete"] for e in manifest["sequences"]) and not manifest["failed"]
    assert any("1 of 2 sequences to render" in line for line in lines)


def test_dry_run_lists_tasks_and_estimates_time_without_writing(tmp_path, capsys):
    plan = tmp_path / "small.toml"
    plan.write_text(SMALL)
    out = tmp_path / "ds"
    assert main(["dataset", "--plan", str(plan), "--out", str(out), "--dry-run", "--workers", "2"]) == 0
    err = capsys.readouterr().err
    assert "urban-flyover-000040" in err and "urban-flyover-000041" in err
    assert "s per frame" in err and "estimate: 2 sequences, 4 frames" in err and "2 local workers" in err
    assert "starting a worker process:" in err and "2 of them" in err
    assert not out.exists()
