"""`scenegen match-real`: a rendered sequence's camera and flight are recovered in the plan it writes, the plan's own
flights are measured beside the target, and bad input is one sentence."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eval.cli_match import import_commands, match_real, target_labels
from eval.match.envelope import bank_deg, ground_below, percentiles, pitch_deg, roll_deg
from eval.match.write_plan import (MAX_MATCHED_WORLD_M, matched_plan, matched_world_size, mixture_plan,
                                   parse_landscapes, shared_out, training_size, weather_settings, with_landscapes,
                                   world_size_setting)
from scenegen.camera import look_at
from scenegen.config import load_toml
from scenegen.dataset.plan import parse_plan
from scenegen.dataset.tasks import plan_tasks
from scenegen.errors import UserError

PITCH, ALTITUDE, HFOV, BANK = 35.0, 60.0, 60.0, 7.0


def test_pitch_and_roll_of_known_poses():
    eye = np.array([0.0, 0.0, 50.0])
    down30 = look_at(eye, eye + [np.cos(np.radians(30)), 0.0, -np.sin(np.radians(30))])
    nadir = look_at(eye, eye + [0.0, 0.0, -1.0])
    assert pitch_deg(np.stack([down30, nadir])) == pytest.approx([30.0, 90.0], abs=1e-6)
    assert roll_deg(down30[None]) == pytest.approx([0.0], abs=1e-6)
    turn = np.radians(10.0)          # the image turned 10 deg about its axis, right edge up
    about_axis = np.array([[np.cos(turn), np.sin(turn), 0.0], [-np.sin(turn), np.cos(turn), 0.0], [0.0, 0.0, 1.0]])
    banked = down30.copy()
    banked[:3, :3] = down30[:3, :3] @ about_axis
    assert bank_deg(np.stack([down30, banked])) == pytest.approx([0.0, 10.0], abs=1e-6)
    assert roll_deg(banked[None])[0] == pytest.approx(np.degrees(np.arcsin(np.sin(turn) * np.cos(np.radians(30)))))
    assert np.isnan(bank_deg(nadir[None])[0])                  # straight down, bank and heading are one turn
    down80 = look_at(eye, eye + [np.cos(np.radians(80)), 0.0, -np.sin(np.radians(80))])
    down55 = look_at(eye, eye + [np.cos(np.radians(55)), 0.0, -np.sin(np.radians(55))])
    for pose in (down80, down55):
        pose[:3, :3] = pose[:3, :3] @ about_axis
    near_nadir, oblique = bank_deg(np.stack([down80, down55]))
    assert np.isnan(near_nadir) and oblique == pytest.approx(10.0, abs=1e-6)    # a nadir survey's tilt is no bank
    assert percentiles([np.nan, 1.0, 2.0, 3.0])[1] == 2.0 and percentiles([]) is None


def test_ground_below_takes_the_ground_not_the_tree_tops():
    rng = np.random.default_rng(0)
    ground = np.column_stack([rng.uniform(-100, 100, (2000, 2)), np.full(2000, 5.0)])
    trees = np.column_stack([rng.uniform(-100, 100, (300, 2)), np.full(300, 25.0)])
    z = ground_below(np.array([[0.0, 0.0, 80.0], [5000.0, 0.0, 80.0]]), np.concatenate([ground, trees]))
    assert z[0] == pytest.approx(5.0) and np.isnan(z[1])


def test_training_size_keeps_the_aspect_in_multiples_of_32():
    assert training_size(4 / 3, 192 * 96) == "128x96"
    assert training_size(2.0, 192 * 96) == "192x96"
    assert training_size(4 / 3, 384 * 288) == "384x288"
    with pytest.raises(UserError):
        training_size(4 / 3, 1000)


def test_a_range_of_cameras_is_drawn_per_world():
    target = {"aspect": 4 / 3, "hfov_deg": 70.0, "hfov_range_deg": [66.0, 74.0], "depth_max_m": 1000.0,
              "height_m": [50.0, 80.0, 100.0], "pitch_deg": [17.0, 30.0, 41.0]}
    plan = parse_plan(matched_plan(target), "test plan")
    hfovs = [t.render["hfov_deg"] for t in plan_tasks(plan)]
    assert min(hfovs) >= 66.0 and max(hfovs) <= 74.0 and len(set(hfovs)) > 100
    assert hfovs == [t.render["hfov_deg"] for t in plan_tasks(plan)]          # the seed decides
    assert plan.render["max_depth"] == 1000.0 and plan.render["resolution"] == "128x96"
    with pytest.raises(UserError, match="range"):
        parse_plan({**matched_plan(target), "render": {"hfov_deg": [80.0, 60.0]}}, "bad plan")


def test_a_flight_table_takes_the_photos_pitch_quantiles_as_they_are():
    target = {"aspect": 4 / 3, "hfov_deg": 71.2, "height_m": [48.0, 80.0, 94.0], "pitch_deg": [12.0, 28.3, 38.3],
              "pitch_quantiles_deg": [12.04, 26.1, 28.3, 32.9, 38.3]}
    plan = matched_plan(target)
    assert plan["flight"]["forward_pitch_deg"] == [12.0, 38.3]         # the plan flies the range (not the default)
    plan["flight"]["forward_pitch_deg"] = plan["flight"]["flyover_pitch_deg"] = target["pitch_quantiles_deg"]
    parsed = parse_plan(plan, "the edited plan")
    assert all(len(t.render_values()["flight"]["forward_pitch_deg"]) == 5 for t in plan_tasks(parsed)[:4])


def test_the_bank_of_the_photos_becomes_the_flights_roll_range():
    target = {"aspect": 4 / 3, "hfov_deg": 70.0, "height_m": [50.0, 80.0, 100.0], "pitch_deg": [17.0, 30.0, 41.0]}
    assert "roll_deg" not in matched_plan({**target, "bank_deg": [-0.6, 0.1, 0.7]})["flight"]     # level photos
    plan = matched_plan({**target, "bank_deg": [-11.3, 0.5, 10.2]})
    assert plan["flight"]["roll_deg"] == [-11.3, 10.2]
    parse_plan(plan, "the written plan")


def test_the_brightness_of_the_photos_becomes_the_plans_metering_when_asked():
    target = {"aspect": 4 / 3, "hfov_deg": 70.0, "colour": {"mean_L": 54.93}}
    assert "metering_lightness" not in matched_plan(target)["render"]
    plan = matched_plan(target, match_brightness=True)
    assert plan["render"]["metering_lightness"] == 54.9
    parse_plan(plan, "the written plan")
    with pytest.raises(UserError, match="brightness"):
        matched_plan({"aspect": 4 / 3, "hfov_deg": 70.0}, match_brightness=True)


def test_a_mixture_flies_each_target_in_its_share_of_the_worlds():
    oblique = {"aspect": 4 / 3, "hfov_deg": 71.0, "height_m": [50.0, 80.0, 95.0], "pitch_deg": [17.0, 30.0, 41.0]}
    nadir = {"aspect": 4 / 3, "hfov_deg": 69.0, "height_m": [39.0, 49.0, 51.0], "pitch_deg": [79.0, 83.0, 88.0]}
    pooled = {"aspect": 4 / 3, "hfov_deg": 70.0, "hfov_range_deg": [69.0, 71.0], "depth_max_m": 1000.0}
    base = {"seeds": [0, 7], "frames": 4, "render": {"resolution": "192x96"},
            "groups": [{"scene": "rural", "trajectory": "forward", "count": 3},
                       {"name": "town", "scene": "urban", "trajectory": "orbit", "count": 4}]}
    doc = mixture_plan([("lewis", oblique), ("caliterra", nadir)], pooled, base)
    counts = {g["name"]: g["count"] for g in doc["groups"]}
    assert counts == {"lewis-rural-forward": 2, "caliterra-rural-forward": 1, "lewis-town": 2, "caliterra-town": 2}
    plan = parse_plan(doc, "the mixture plan")
    assert plan.n_worlds() == 7 and plan.render["hfov_deg"] == [69.0, 71.0] and "flight" not in doc
    for task in plan_tasks(plan):
        low, high = task.flight["forward_pitch_deg"]
        assert (low, high) == ((17.0, 41.0) if task.group.startswith("lewis-") else (79.0, 88.0))
    assert target_labels(["data/x/lewis", "other/Lewis", "caliterra/"]) == ["lewis", "lewis_2", "caliterra"]
    three_to_one = mixture_plan([("lewis", oblique), ("caliterra", nadir)], pooled, base, shares=[3, 1])
    assert [g["count"] for g in three_to_one["groups"]] == [2, 3, 1, 1]      # 3 -> 2.25 + 0.75, 4 -> 3 + 1
    assert shared_out(7, [1, 1, 1]) == [3, 2, 2] and shared_out(1, [1, 3]) == [0, 1]
    with_variant = {**base, "variants": [{"name": "dusk", "of": ["town"], "sun_elevation_deg": 5.0}]}
    doc = mixture_plan([("lewis", oblique), ("caliterra", nadir)], pooled, with_variant)
    assert doc["variants"][0]["of"] == ["lewis-town", "caliterra-town"]
    assert with_variant["variants"][0]["of"] == ["town"]                      # the base is left as it was
    assert sum(t.variant == "dusk" for t in plan_tasks(parse_plan(doc, "the mixture plan"))) == 4
    with pytest.raises(UserError, match="one positive number per target"):
        mixture_plan([("lewis", oblique), ("caliterra", nadir)], pooled, base, shares=[1])


def test_landscapes_become_the_plans_world_probabilities():
    mix = parse_landscapes(["parkland=0.45", "forest=0.15"])
    assert mix == {"woodland_probability": 0.0, "pasture_probability": 0.0, "parkland_probability": 0.45,
                   "forest_probability": 0.15, "construction_probability": 0.0}
    assert parse_landscapes(["construction=0.8"])["construction_probability"] == 0.8
    base = {"seeds": [0, 3], "frames": 4, "groups": [{"scene": "rural", "trajectory": "forward", "count": 2}],
            "world": {"sun_elevation_deg": [30.0, 50.0], "woodland_probability": 0.3}}
    plan = with_landscapes(matched_plan({"aspect": 4 / 3, "hfov_deg": 70.0}, base), mix)
    assert plan["world"] == {"sun_elevation_deg": [30.0, 50.0], **mix}        # the base's other keys stay
    parsed = parse_plan(plan, "the written plan")
    assert {t.world["parkland_probability"] for t in plan_tasks(parsed)} == {0.45}
    for bad, fragment in ((["meadow=0.5"], "NAME one of"), (["parkland"], "NAME=SHARE"), (["forest=1.5"], "between"),
                          (["forest=x"], "between"), (["parkland=0.7", "forest=0.4"], "more than 1")):
        with pytest.raises(UserError, match=fragment):
            parse_landscapes(bad)


def test_weather_puts_every_world_under_the_photos_sky_and_keeps_its_land():
    from scenegen.worlds import build_world
    from scenegen.worlds.config import WorldConfig

    base = {"seeds": [0, 8], "frames": 4, "groups": [{"scene": "rural", "trajectory": "forward", "count": 8}],
            "world": {"overcast_probability": 0.5, "rain_probability": 0.3, "haze_probability": 0.4}}
    plan = with_landscapes(matched_plan({"aspect": 4 / 3, "hfov_deg": 70.0}, base), weather_settings("clear"))
    assert plan["world"] == {"overcast_probability": 0.0, "rain_probability": 0.0, "haze_probability": 1.0,
                             "haze_distance_m": [5000.0, 13000.0]}
    tasks = plan_tasks(parse_plan(plan, "the written plan"))
    skies, small = [], {"size_m": 400.0, "rural_grid_m": 6.0}
    for seed in range(4):
        mixed = build_world("rural", seed, WorldConfig(**{**base["world"], **small}))
        clear = build_world("rural", seed, WorldConfig(**{**tasks[0].world, **small}))
        assert clear.sky.kind == "clear" and not clear.weather.rain
        assert 5000.0 <= clear.weather.haze_distance_m <= 13000.0          # a clear day's light haze, every world
        skies.append(mixed.sky.kind)
        assert [o.name for o in clear.objects] == [o.name for o in mixed.objects]       # the same land
        assert all((a.vertices == b.vertices).all() for a, b in zip(clear.objects, mixed.objects))
    assert "overcast" in skies                 # the mix had grey skies that the clear plan does not
    assert weather_settings("overcast")["overcast_probability"] == 1.0
    with pytest.raises(UserError, match="--weather fog is not one of clear, overcast, rain"):
        weather_settings("fog")


def test_the_worlds_reach_as_far_as_the_photos_see():
    # lewis: 95th-percentile depth 717 m at a median pitch of 28.8 deg reaches 628 m over the ground, 1,257 m across:
    # more than the largest size measured, which it gets
    lewis = {"depth_m": [101.8, 182.9, 717.2], "pitch_deg": [12.2, 28.8, 38.1]}
    assert matched_world_size(lewis, 600.0) == MAX_MATCHED_WORLD_M == 1200.0
    assert world_size_setting(lewis, None) == {"size_m": 1200.0}
    shallow = {"depth_m": [50.0, 120.0, 400.0], "pitch_deg": [20.0, 30.0, 40.0]}          # 346 m: 693 -> 700 m
    assert world_size_setting(shallow, {"world": {"canopy_fill": True}}) == {"size_m": 700.0}
    nadir = {"depth_m": [90.0, 100.0, 120.0], "pitch_deg": [80.0, 88.0, 90.0]}
    assert world_size_setting(nadir, None) == {}                    # the generator's 600 m already reach
    assert world_size_setting({"depth_m": None, "pitch_deg": None}, None) == {}        # not measured
    assert world_size_setting(lewis, {"world": {"size_m": 1500.0}}) == {}              # a base's larger worlds stay
    plan = with_landscapes(matched_plan({"aspect": 4 / 3, "hfov_deg": 70.0, **lewis}), world_size_setting(lewis, None))
    assert parse_plan(plan, "the written plan") and plan["world"]["size_m"] == 1200.0


def test_bad_inputs_are_one_sentence(tmp_path):
    with pytest.raises(UserError, match="does not exist"):
        match_real([str(tmp_path / "nothing")], str(tmp_path / "p.toml"), log=lambda m: None)
    (tmp_path / "photos").mkdir()
    with pytest.raises(UserError, match="import-real"):
        match_real([str(tmp_path / "photos")], str(tmp_path / "p.toml"), log=lambda m: None)
    with pytest.raises(UserError, match=".toml"):
        match_real([str(tmp_path / "photos")], str(tmp_path / "p.txt"), log=lambda m: None)
    with pytest.raises(UserError, match="two or more"):
        match_real([str(tmp_path / "photos")], str(tmp_path / "p.toml"), mixture=True, log=lambda m: None)
    with pytest.raises(UserError, match="--mixture"):
        match_real([str(tmp_path / "photos")], str(tmp_path / "p.toml"), shares=[1.0], log=lambda m: None)
    with pytest.raises(UserError, match="--world-size 2000 must be between 400 and 1600 metres"):
        match_real([str(tmp_path / "photos")], str(tmp_path / "p.toml"), world_size=2000.0, log=lambda m: None)
    with pytest.raises(UserError, match="--camera-only keeps the base plan's worlds"):
        match_real([str(tmp_path / "photos")], str(tmp_path / "p.toml"), world_size=1600.0, camera_only=True,
                   log=lambda m: None)
    with pytest.raises(UserError, match="one positive number per REAL folder"):
        match_real([str(tmp_path / "photos")] * 2, str(tmp_path / "p.toml"), mixture=True, shares=[1.0, 0.0],
                   log=lambda m: None)
    assert not (tmp_path / "p.toml").exists()


def _rendered_flight(out, pitch: float, bank: float):
    """A short rural forward flight at 96x72 with a fixed pitch, altitude and bank."""
    pytest.importorskip("bpy")
    from render.config import RenderConfig
    from render.pipeline import render_sequence
    from scenegen.trajectories.config import FlightConfig

    flight = FlightConfig(forward_altitude_m=[ALTITUDE, ALTITUDE], forward_pitch_deg=[pitch, pitch],
                          roll_deg=[bank, bank])
    return render_sequence(RenderConfig(scene="rural", trajectory="forward", frames=8, resolution="96x72", samples=1,
                                        seed=4, hfov_deg=HFOV, max_depth=1000.0, out=str(out), flight=flight),
                           quiet=True)


@pytest.fixture(scope="module")
def oblique_flight(tmp_path_factory):
    return _rendered_flight(tmp_path_factory.mktemp("oblique") / "seq", PITCH, BANK)


@pytest.mark.blender
@pytest.mark.slow
def test_match_real_recovers_the_camera_and_flight_of_a_rendered_sequence(tmp_path, oblique_flight):
    seq = oblique_flight
    out = tmp_path / "plans" / "matched.toml"
    out.parent.mkdir()
    doc = match_real([str(seq)], str(out), worlds=2, log=lambda m: None)
    target = doc["target"]
    assert target["kind"] == "synthetic" and target["not_measured"] == []
    assert target["hfov_deg"] == pytest.approx(HFOV, abs=0.01) and target["aspect"] == pytest.approx(4 / 3)
    assert target["pitch_deg"][0] > PITCH - 2 and target["pitch_deg"][2] < PITCH + 2
    assert target["height_m"][1] == pytest.approx(ALTITUDE, rel=0.25)
    assert target["bank_deg"][0] > BANK - 1 and target["bank_deg"][2] < BANK + 1
    plan = load_toml(out)
    assert plan["render"]["hfov_deg"] == pytest.approx(HFOV, abs=0.01)
    assert plan["render"]["resolution"] == "128x96"          # 4:3 within the default plan's 192x96 pixels
    assert plan["render"]["max_depth"] == 1000.0
    low, high = plan["flight"]["forward_pitch_deg"]
    assert PITCH - 2 < low <= high < PITCH + 2
    quantiles = target["pitch_quantiles_deg"]                  # the spread, for a [flight] table to take as it is
    assert len(quantiles) == 5 and quantiles == sorted(quantiles) and low - 0.06 <= quantiles[0] <= quantiles[-1] <= high + 0.06
    low, high = plan["flight"]["roll_deg"]
    assert BANK - 1 < low <= high < BANK + 1
    low, high = plan["flight"]["forward_altitude_m"]
    assert low < ALTITUDE * 1.25 and high > ALTITUDE * 0.75
    assert plan["world"]["canopy_fill"] is True                 # woods as the air sees them in leaf
    assert plan["world"].get("size_m", 600.0) == matched_world_size(target, 600.0)    # as far as the photos see
    parse_plan(plan, "the written plan")
    synthetic = doc["synthetic"]
    assert synthetic["worlds_flown"] == 2 and synthetic["hfov_deg"] == pytest.approx(HFOV, abs=0.01)
    assert set(synthetic) >= {"depth_m", "height_m", "pitch_deg", "hfov_deg", "aspect"}
    saved = json.loads((out.parent / "matched.match.json").read_text())
    assert saved["target"]["pitch_deg"] == target["pitch_deg"] and (out.parent / "match.json").is_file()
    assert (out.parent / "matched.match.png").stat().st_size > 1000


@pytest.mark.blender
@pytest.mark.slow
def test_a_mixture_of_an_oblique_and_a_nadir_flight_flies_each_one(tmp_path, oblique_flight):
    nadir = _rendered_flight(tmp_path / "nadir", 85.0, 0.0)
    out = tmp_path / "mixture.toml"
    doc = match_real([str(oblique_flight), str(nadir)], str(out), worlds=2, mixture=True, world_size=1600.0,
                     log=lambda m: None)
    assert set(doc["targets"]) == {"seq", "nadir"}
    for label, pitch in (("seq", PITCH), ("nadir", 85.0)):
        target, flown = doc["targets"][label]["target"], doc["targets"][label]["synthetic"]
        assert pitch - 2 < target["pitch_deg"][1] < pitch + 2
        assert flown["worlds_flown"] == 2 and pitch - 5 < flown["pitch_deg"][1] < pitch + 5
    plan = parse_plan(load_toml(out), "the written plan")
    assert plan.n_worlds() == 160 and {g.name.split("-")[0] for g in plan.groups} == {"seq", "nadir"}
    assert load_toml(out)["world"]["size_m"] == 1600.0                 # --world-size, not the photos' reach
    assert any(line.startswith("#   scenegen match-real") and line.endswith("--mixture --world-size 1600")
               for line in out.read_text().splitlines())


def test_without_poses_it_says_what_it_could_not_measure(tmp_path):
    from PIL import Image

    from eval.real_fixture import make_real_sequence

    photos = []
    for i in range(3):
        p = tmp_path / f"img_{i:04d}.jpg"
        Image.fromarray((np.random.default_rng(i).random((48, 64, 3)) * 255).astype(np.uint8)).save(p)
        photos.append(p)
    seq = make_real_sequence(photos, tmp_path / "real", 64, 50.0)
    lines = []
    doc = match_real([str(seq)], str(tmp_path / "plan.toml"), worlds=0, log=lines.append)
    assert doc["target"]["pitch_deg"] is None and any("height above ground" in m for m in lines)
    plan = load_toml(tmp_path / "plan.toml")
    assert "flight" not in plan and plan["render"]["hfov_deg"] == pytest.approx(65.24, abs=0.1)


def test_plan_header_names_how_each_real_folder_was_made(tmp_path):
    imported, planned = tmp_path / "imported", tmp_path / "planned"
    imported_meta = {"kind": "real", "source": "photos/site", "import_config": {"resolution": "512x384"}}
    planned_meta = {"kind": "real", "source": ["photos/a/1.jpg", "photos/a/2.jpg"]}
    for folder, meta in ((imported, imported_meta), (planned, planned_meta)):
        folder.mkdir()
        (folder / "meta.json").write_text(json.dumps(meta))
    lines = import_commands([str(imported), str(planned), str(tmp_path / "missing")])
    assert lines[0] == f"  scenegen import-real photos/site --resolution 512x384 --out {imported}"
    assert lines[1].startswith(f"  {planned}: 2 photos of photos/a,") and len(lines) == 2


def test_a_mixture_meters_each_targets_worlds_to_its_own_photos():
    oblique = {"aspect": 4 / 3, "hfov_deg": 71.0, "height_m": [50.0, 80.0, 95.0], "pitch_deg": [17.0, 30.0, 41.0],
               "colour": {"mean_L": 54.93}}
    nadir = {"aspect": 4 / 3, "hfov_deg": 69.0, "height_m": [39.0, 49.0, 51.0], "pitch_deg": [79.0, 83.0, 88.0],
             "colour": {"mean_L": 31.72}}
    pooled = {"aspect": 4 / 3, "hfov_deg": 70.0, "depth_max_m": 1000.0, "colour": {"mean_L": 39.6}}
    base = {"seeds": [0, 7], "frames": 4, "render": {"resolution": "192x96"},
            "groups": [{"scene": "rural", "trajectory": "forward", "count": 4}]}
    doc = mixture_plan([("lewis", oblique), ("caliterra", nadir)], pooled, base, match_brightness=True)
    assert "metering_lightness" not in doc["render"]              # not the union's brightness: two sites'
    lightness = {t.group: t.render["metering_lightness"] for t in plan_tasks(parse_plan(doc, "the mixture plan"))}
    assert lightness == {"lewis-rural-forward": 54.9, "caliterra-rural-forward": 31.7}
    plain = mixture_plan([("lewis", oblique), ("caliterra", nadir)], pooled, base)
    assert all("render" not in g for g in plain["groups"])
