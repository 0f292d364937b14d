"""End to end through `scenegen render` with Cycles: exact depth against a ray cast of the exported
scene.glb, determinism, resume, the sequence folder contract. Tiny resolutions, few samples."""

import hashlib
import json

import numpy as np
import pytest

from render.mesh_export import load_glb_mesh
from render.sequence import INCOMPLETE_MARKER, read_sequence
from scenegen.cli import main
from tests.raycast import agreement, raycast_planar_depth

pytestmark = [pytest.mark.blender, pytest.mark.slow]

pytest.importorskip("bpy")


def _render(out, *extra):
    args = ["render", "--out", str(out), "--resolution", "64x40", "--samples", "1", "--frames", "3", *extra]
    assert main(args) == 0


@pytest.fixture(scope="module")
def sequences(tmp_path_factory):
    root = tmp_path_factory.mktemp("render")
    made = {}
    for scene, traj in [("rural", "orbit"), ("urban", "forward")]:
        out = root / f"{scene}-{traj}"
        _render(out, "--scene", scene, "--trajectory", traj, "--seed", "4", "--export-mesh")
        made[scene] = out
    return made


@pytest.mark.parametrize("scene", ["rural", "urban"])
def test_depth_matches_raycast_of_exported_mesh(sequences, scene):
    seq = read_sequence(sequences[scene])
    mesh = load_glb_mesh(sequences[scene] / "scene.glb")
    for i in range(len(seq)):
        depth, valid = seq.depth(i), seq.mask(i)
        oracle = raycast_planar_depth(mesh, seq.intrinsics, seq.poses()[i])
        oracle_valid = np.isfinite(oracle) & (oracle < seq.max_depth)
        both = valid & oracle_valid
        assert both.mean() > 0.3, "the camera should mostly see the world"
        share = agreement(depth, oracle, both)
        print(f"{scene} frame {i}: {share:.4%} of {both.sum()} valid pixels agree; "
              f"mask disagrees on {(valid != oracle_valid).sum()} pixels")
        assert share >= 0.99
        assert (valid != oracle_valid).mean() < 0.01


def test_folder_contract(sequences):
    folder = sequences["urban"]
    meta = json.loads((folder / "meta.json").read_text())
    for key in ("seed", "scene_hash", "scene_kind", "trajectory_kind", "engine", "render_settings",
                "project_version", "config"):
        assert key in meta
    assert meta["engine"]["name"] == "cycles" and meta["trajectory"]["shutter"] > 0
    assert meta["render_settings"]["texture_size"] == 64       # texture_size 0: from the frame size (64x40)
    cams = json.loads((folder / "cameras.json").read_text())
    assert cams["depth"]["kind"] == "planar_z" and cams["depth"]["max_depth"] == 100.0
    tf = json.loads((folder / "transforms.json").read_text())
    assert len(tf["frames"]) == 3 and tf["w"] == 64 and tf["h"] == 40
    assert not (folder / INCOMPLETE_MARKER).exists()
    seq = read_sequence(folder)
    d = seq.depth(0)
    assert d.dtype == np.float32 and d.max() <= 100.0 and seq.rgb(0).std() > 5


def _digest(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((folder / "depth").glob("*.exr"))}


def test_determinism_and_resume(sequences, tmp_path):
    again = tmp_path / "again"
    _render(again, "--scene", "rural", "--trajectory", "orbit", "--seed", "4")
    first = json.loads((sequences["rural"] / "meta.json").read_text())
    second = json.loads((again / "meta.json").read_text())
    assert first["scene_hash"] == second["scene_hash"]
    assert _digest(sequences["rural"]) == _digest(again)
    # Simulate an interrupted run: one frame lost, camera files not yet written.
    (again / "depth" / "000001.exr").unlink()
    (again / "cameras.json").unlink()
    (again / INCOMPLETE_MARKER).touch()
    untouched = (again / "rgb" / "000000.png").stat().st_mtime_ns
    _render(again, "--scene", "rural", "--trajectory", "orbit", "--seed", "4")
    assert (again / "rgb" / "000000.png").stat().st_mtime_ns == untouched      # not re-rendered
    assert _digest(again) == _digest(sequences["rural"])
    assert not (again / INCOMPLETE_MARKER).exists()


def test_other_settings_do_not_overwrite(sequences, capsys):
    code = main(["render", "--out", str(sequences["rural"]), "--resolution", "64x40", "--frames", "5"])
    assert code == 2 and "already holds other data" in capsys.readouterr().err
