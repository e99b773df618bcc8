"""A sweep's ``scene:`` entry: scenario points flown in a scene at a spawn pose, with the world's
columns (collisions, crash), the cross-check over the airborne intervals, and bad entries."""

from __future__ import annotations

import pytest

from mjrotor.model.airframe import load_airframe
from mjrotor.scenarios.in_world import fly_in_world
from mjrotor.sweep import expand, load_sweep
from mjrotor.sweep.spec import SweepError
from mjrotor.sweep.worker import Task, run_task

SPEC = """airframes: [h6]
model: paper
scenarios:
  - {name: step_xyz, duration: 1.5, scene: [room, null], spawn: '3.5,0,0'}
  - {name: step_xyz, duration: 1.5, scene: room}
"""


def test_a_scene_entry_is_an_axis_and_each_point_flies_alone_in_its_world(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC)
    points = expand(load_sweep(spec))
    assert [(p.scene, p.spawn, p.backend) for p in points] == [
        ("room", "3.5,0,0", "single"), (None, None, "batch"), ("room", None, "single"),
    ]
    assert points[0].inputs["scene"] == "room" and points[0].inputs["spawn"] == "3.5,0,0"
    assert "scene" not in points[1].inputs  # a free-flight point's inputs (and run id) are as before
    assert len({p.run_id for p in points}) == 3
    rows = [run_task(Task((p,), p.backend)).rows[0] for p in points]
    wall, free, pad = rows
    assert all(r["status"] == "ok" for r in rows)
    # into the wall: the crash the same flight has in fly_in_world (the sweep flies without the battery)
    alone = fly_in_world("room", [load_airframe("h6")], ["3.5,0,0"], "step_xyz", duration=1.5,
                         with_crosscheck=False, battery=False, model="paper").world
    crash = alone.crashes[0]
    assert wall["world.crashed"] is True and wall["world.crash_cause"] == "rotor strike"
    assert wall["world.crash_time_s"] == crash.time_s == wall["world.ended_at_s"]
    assert wall["world.first_collision_with"] == "wall_east" and wall["world.collisions"] == 1
    assert wall["world.first_collision_speed_m_s"] == pytest.approx(crash.speed_m_s, rel=1e-12)
    assert wall["crosscheck.max_position_error_m"] < 1e-9  # compared over the airborne intervals
    assert wall["crosscheck.contact_s"] > 0 and wall["crosscheck.contact_intervals"]  # the contact left out
    assert wall["crosscheck.seconds"] == pytest.approx(crash.time_s - wall["crosscheck.contact_s"], abs=1e-9)
    # on the room's pad, nothing touched: the free point's metrics, in the scenario's frame
    assert pad["world.collisions"] == 0 and pad["world.crashed"] is False and pad["world.scene"] == "room"
    for k, v in free.items():
        if k.startswith("metric.") and isinstance(v, float):
            assert pad[k] == pytest.approx(v, rel=1e-9, abs=1e-9), k
    assert free.get("world.scene") is None


def test_a_mission_point_in_a_scene_is_lifted_clear_of_the_floor(tmp_path):
    """mission starts at z = 0: in the room its point failed ("starts inside 'floor'"); now
    its start is lifted (world.start_lift_m: h6's 5.1 cm gear + 1 cm) and it flies the free
    point's metrics."""
    spec = tmp_path / "s.yaml"
    spec.write_text("airframes: [h6]\nscenarios:\n  - {name: mission, duration: 0.5, scene: [room, null]}\n")
    room, free = (run_task(Task((p,), p.backend)).rows[0] for p in expand(load_sweep(spec)))
    assert room["status"] == "ok" and room["sim_path"] == "scene", room.get("error")
    assert room["world.start_lift_m"] == pytest.approx(0.061, abs=1e-9) and room["world.collisions"] == 0
    for k, v in free.items():
        if k.startswith("metric.") and isinstance(v, float):
            assert room[k] == pytest.approx(v, rel=1e-9, abs=1e-9), k


@pytest.mark.parametrize(
    ("entry", "needle"),
    [
        ("{name: hover_hold, scene: rom}", "scenarios[0].scene: unknown scene 'rom' (did you mean 'room'?)"),
        ("{name: hover_hold, scene: room, spawn: spwan}", "scenarios[0].spawn: scene room has no site 'spwan' "
         "(did you mean 'spawn'?)"),
        ("{name: hover_hold, spawn: '1,2,0'}", "scenarios[0].spawn: a spawn pose needs a scene"),
        ("{name: hover_hold, scene: room, spawn: '1,2'}",
         "scenarios[0].spawn: expected 3 or 4 finite numbers x,y,z[,yaw_deg], got '1,2'"),
        ("{name: hover_hold, scene: 3}", "scenarios[0].scene: expected a scene"),
        ("{name: hover_hold, scene: missing.xml}", "scenarios[0].scene: "),
    ],
)
def test_a_bad_scene_entry_is_one_line_naming_the_file_line_and_field(tmp_path, entry, needle):
    spec = tmp_path / "bad.yaml"
    spec.write_text(f"airframes: [h6]\nscenarios:\n  - {entry}\n")
    with pytest.raises(SweepError) as info:
        load_sweep(spec)
    text = str(info.value)
    assert text.startswith(f"{spec}:3:") and needle in text and "\n" not in text


def test_a_recorded_scene_point_draws_the_scene_and_its_collision(tmp_path):
    from mjrotor.recording.reader import read_recording

    spec = tmp_path / "s.yaml"
    spec.write_text("airframes: [h6]\nscenarios:\n  - {name: step_xyz, duration: 1.2, scene: room, spawn: '3.5,0,0'}\n")
    (point,) = expand(load_sweep(spec))
    result = run_task(Task((point,), point.backend, record="all"))
    row = result.rows[0]
    assert row["status"] == "ok" and row["recording"] == f"recordings/{point.run_id}.rrd"
    path = tmp_path / "r.rrd"
    path.write_bytes(result.recordings[point.run_id])
    rec = read_recording(path)
    assert "/world/scene/wall_east" in {e.rsplit("/", 1)[0] for e in rec.entities if e.startswith("/world/scene/")}
    t, _ = rec.column("/world/collisions", "Points3D:positions")
    assert t[0] == pytest.approx(row["world.first_collision_s"], abs=1e-9)
    _, texts = rec.column("/events", "TextLog:text")
    assert any(x.startswith("crash (rotor strike) at t = ") for r in texts for x in r)


def test_a_point_with_no_room_at_its_spawn_is_a_failed_row_saying_so(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text("airframes: [h6]\nscenarios:\n"
                    "  - {name: hover_hold, duration: 0.3, scene: room, spawn: '1.8,1,0'}\n")
    (point,) = expand(load_sweep(spec))
    row = run_task(Task((point,), point.backend)).rows[0]
    assert row["status"] == "failed" and row["sim_path"] == "scene"
    assert "h6 starts inside 'pillar'" in row["error"] and "no room at the spawn pose" in row["error"]
