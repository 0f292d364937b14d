"""The code digest a dataset records: it follows every source of the world generator and renderer, and names the
complete sequences of other code."""

from scenegen.dataset.code_digest import digest_of, other_code_note, sequences_of_other_code, source_files


def _tree(root, files):
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


def test_digest_changes_with_any_source_of_either_package_and_nothing_else(tmp_path):
    root = _tree(tmp_path, {"scenegen/worlds/a.py": "x = 1\n", "render/b.py": "y = 2\n", "train/c.py": "z = 3\n",
                            "scenegen/__pycache__/a.cpython-311.py": "junk"})
    assert [p.relative_to(root).as_posix() for p in source_files(root)] == ["render/b.py", "scenegen/worlds/a.py"]
    before = digest_of(root)
    (root / "train/c.py").write_text("z = 4\n")                  # training code renders nothing
    assert digest_of(root) == before
    (root / "scenegen/worlds/a.py").write_text("x = 2\n")
    changed = digest_of(root)
    assert changed != before
    (root / "scenegen/worlds/a.py").rename(root / "scenegen/worlds/moved.py")   # same bytes, other file
    assert digest_of(root) not in (before, changed)


def test_sequences_of_other_code_and_the_note():
    manifest = {"sequences": [{"name": "a", "complete": True, "code": "new"},
                              {"name": "b", "complete": True, "code": "old"},
                              {"name": "c", "complete": True},
                              {"name": "d", "complete": False, "code": "old"}]}
    assert sequences_of_other_code(manifest, "new") == ["b", "c"]
    assert sequences_of_other_code(manifest, "old") == ["a", "c"]
    assert other_code_note({"sequences": [{"name": "a", "complete": False}]}) is None
    note = other_code_note(manifest)         # none of them records this checkout's digest
    assert note.startswith("[dataset] note: 3 of 3 complete sequences (a, b ...) were rendered by other code")


def test_the_report_says_when_its_dataset_holds_sequences_of_other_code(tmp_path, monkeypatch):
    from types import SimpleNamespace

    import render.dataset
    from eval.plan import DatasetEntry
    from eval.plan_data import ensure_datasets
    from scenegen.dataset.code_digest import code_digest

    (tmp_path / "plan.toml").write_text("")
    entry = DatasetEntry("syn", tmp_path / "plan.toml", tmp_path / "syn")
    plan = SimpleNamespace(datasets={"syn": entry})
    rendered = {"sequences": [{"name": "a", "complete": True, "code": code_digest()}]}
    monkeypatch.setattr(render.dataset, "build_dataset", lambda *args, **kw: rendered)
    lines = []
    assert ensure_datasets(plan, ["syn"], lines.append) == {"syn": entry.path}
    assert not [line for line in lines if "other code" in line]
    rendered["sequences"].append({"name": "b", "complete": True, "code": "old"})
    lines = []
    ensure_datasets(plan, ["syn"], lines.append)
    assert lines[-1].startswith("dataset syn: note: 1 of 2 complete sequences (b) were rendered by other code")
