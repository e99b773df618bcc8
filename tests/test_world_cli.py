"""``mjrotor run --scene/--spawn/--vehicles``: the JSON events, the recording of a world, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjrotor.cli.run import main
from mjrotor.recording.reader import read_recording


def run_json(capsys, *argv: str) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_lists_the_collision_with_the_wall(capsys):
    """step_xyz spawned 0.5 m from the room's east wall steps 1 m toward it: the JSON names the
    vehicle and the wall, and the cross-check leaves out the intervals in contact."""
    data = run_json(capsys, "h6", "--scene", "room", "--spawn", "3.5,0,0", "--scenario", "step_xyz",
                    "--duration", "1.2", "--no-record", "--model", "paper")
    events = data["events"]
    assert events and {"time_s", "kind", "bodies", "speed_m_s"} <= set(events[0])
    first = events[0]
    assert first["kind"] == "collision" and first["bodies"] == ["h6/vehicle", "wall_east"]
    assert 0.3 < first["time_s"] < 1.2 and first["speed_m_s"] > 0.1
    world = data["world"]
    assert world["scene"] == "room" and world["first_contact_s"] <= first["time_s"]
    cc = data["crosscheck"]  # compared over the airborne intervals only
    spans = cc["contact_intervals"]
    assert spans and spans[0][0] <= first["time_s"] <= spans[0][1] + 1e-9
    flown = data["duration_s"]  # to the end, or to the crash that ended it
    assert spans[-1][1] == pytest.approx(flown) and flown <= 1.2
    assert cc["seconds"] == pytest.approx(flown - sum(b - a for a, b in spans)) and cc["contact_s"] > 0
    assert cc["max_position_error_m"] < 1e-6


def test_a_formation_is_recorded_with_the_scene_and_every_vehicle(capsys, tmp_path):
    data = run_json(capsys, "h6", "--scene", "field", "--vehicles", "3", "--scenario", "hover_hold",
                    "--duration", "0.5", "--no-crosscheck", "--out", str(tmp_path), "--name", "f")
    assert [v["name"] for v in data["world"]["vehicles"]] == ["h6_1", "h6_2", "h6_3"]
    assert data["events"] == []
    rec = read_recording(tmp_path / "f.rrd")
    scene = {e for e in rec.entities if e.startswith("/world/scene/")}
    kinds = {name.split(":")[0] for e in scene for name in rec.static[e]}
    assert {"Boxes3D", "Cylinders3D", "Ellipsoids3D", "Mesh3D", "Transform3D"} <= kinds
    assert rec.static["/world/scene/ramp/ramp_surface"]["Mesh3D:vertex_positions"]  # the mesh ramp, drawn
    assert "/world/scene/world/ground" in scene  # the plane
    n = rec.n_rows("/world/vehicle")
    for name in ("h6_2", "h6_3"):
        assert rec.n_rows(f"/world/vehicles/{name}") == n
        assert f"/world/vehicles/{name}/mesh" in rec.entities
        t, xyz = rec.column(f"/world/vehicles/{name}", "Transform3D:translation")
        final = data["world"]["vehicles"][int(name[-1]) - 1]["final_position_m"]
        assert np.asarray(xyz[-1]).ravel() == pytest.approx(final, abs=1e-5)  # float32 in the file


def test_a_recorded_collision_is_an_event_and_a_point(capsys, tmp_path):
    data = run_json(capsys, "h6", "--scene", "room", "--spawn", "3.5,0,0", "--scenario", "step_xyz",
                    "--duration", "1.2", "--no-crosscheck", "--out", str(tmp_path), "--name", "w")
    rec = read_recording(tmp_path / "w.rrd")
    _, texts = rec.column("/events", "TextLog:text")
    hits = [t for row in texts for t in row if t.startswith("collision at t = ")]
    assert hits and "h6/vehicle - wall_east" in hits[0]
    _, levels = rec.column("/events", "TextLog:level")
    crashes = [lv for row_t, row_l in zip(texts, levels, strict=True) for t, lv in zip(row_t, row_l, strict=True)
               if t.startswith("crash (rotor strike) at t = ")]
    assert crashes == ["ERROR"]
    t, points = rec.column("/world/collisions", "Points3D:positions")
    assert t[0] == pytest.approx(data["events"][0]["time_s"], abs=1e-9)
    assert np.asarray(points[0]).ravel() == pytest.approx(data["events"][0]["contact_point_m"], abs=1e-5)
    assert data["events"][0]["contact_point_m"][0] == pytest.approx(4.0, abs=3e-3)  # the wall's face


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--scene", "room", "--spawn", "spwan"], "has no site 'spwan' (did you mean 'spawn'?)"),
        (["--scene", "room", "--spawn", "1.8,1,0"], "starts inside 'pillar'"),
        (["--scene", "rom"], "unknown scene 'rom' (did you mean 'room'?)"),
        (["--vehicles", "0"], "--vehicles takes a whole number >= 1"),
        (["--scene", "room", "--spawn", "1,2"], "x,y,z[,yaw_deg]"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    assert main(["h6", "--scenario", "hover_hold", "--duration", "0.1", "--no-record", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert needle in err[-1] and err[-1].startswith(("error:", "mjrotor", "python -m", "usage"))
    assert not any("Traceback" in line for line in err)
    assert not any("flying" in line for line in err)  # refused before the flight is announced


def test_a_scene_that_does_not_parse_exits_2_naming_the_file(capsys, tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body name='a'></worldbody></mujoco>")
    assert main(["h6", "--scene", str(bad), "--no-record"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len([line for line in err if line.startswith("error:")]) == 1
    assert str(bad) in err[-1] and "MuJoCo cannot load it" in err[-1]


def test_any_mjcf_file_is_a_scene_with_its_own_sites_and_names(capsys, tmp_path):
    """A user's world: a wall written straight into <worldbody> (named by its geom) and a site
    0.5 m before it, yawed 90 degrees: step_xyz from the site steps 1 m along the site's x, which is
    the world's +y, into the wall."""
    scene = tmp_path / "corridor.xml"
    scene.write_text(
        "<mujoco><worldbody>"
        "<geom name='floor' type='plane' size='5 5 0.1'/>"
        "<geom name='end_wall' type='box' size='2 0.05 1.5' pos='0 1.05 1.5'/>"
        "<site name='start' pos='0 0.5 0' euler='0 0 90'/>"
        "</worldbody></mujoco>"
    )
    data = run_json(capsys, "h6", "--scene", str(scene), "--spawn", "start", "--scenario", "step_xyz",
                    "--duration", "1.5", "--no-record", "--no-crosscheck")
    assert data["world"]["scene"] == "corridor" and data["world"]["scene_source"] == str(scene)
    spawn = data["world"]["vehicles"][0]["spawn"]
    assert spawn["position_m"] == [0.0, 0.5, 0.0] and spawn["yaw_deg"] == pytest.approx(90.0, abs=1e-9)
    first = data["events"][0]
    assert first["bodies"] == ["h6/vehicle", "end_wall"]
    assert first["contact_point_m"][1] == pytest.approx(1.0, abs=3e-3)  # the wall's face at y = 1 m


def test_list_names_the_shipped_scenes_with_their_sites_and_bodies(capsys):
    assert main(["--list"]) == 0
    text = capsys.readouterr().out
    assert "scenes (--scene NAME, --spawn SITE; docs/scenes.md):" in text
    assert main(["--list", "--json"]) == 0
    scenes = {s["name"]: s for s in json.loads(capsys.readouterr().out)["scenes"]}
    assert {"room", "field"} <= set(scenes)
    assert "spawn" in scenes["room"]["sites"] and "wall_east" in scenes["room"]["bodies"]
    assert "gate" in scenes["field"]["sites"] and "tree_1" in scenes["field"]["bodies"]


def test_the_default_mission_in_a_scene_says_its_start_was_lifted(capsys):
    """`mjrotor run h6 --scene room` once exited 2 ("h6 starts inside 'floor'"): the mission's start,
    a hover at z = 0, is lifted clear of the pad, and the summary and --json say by how much."""
    assert main(["h6", "--scene", "room", "--duration", "0.3", "--no-record", "--no-crosscheck"]) == 0
    out = capsys.readouterr().out
    assert "start: the scenario's origin lifted 6.1 cm above the spawn" in out and "collisions: none" in out
    data = run_json(capsys, "h6", "--scene", "room", "--vehicles", "2", "--duration", "0.3", "--no-record",
                    "--no-crosscheck")
    for v in data["world"]["vehicles"]:
        assert v["lift_m"] == pytest.approx(0.061, abs=1e-9) and v["spawn"]["position_m"][2] == 0.02
    data = run_json(capsys, "h6", "--scene", "room", "--scenario", "hover_hold", "--duration", "0.3",
                    "--no-record", "--no-crosscheck")
    assert data["world"]["vehicles"][0]["lift_m"] == 0.0  # 1 m up already
