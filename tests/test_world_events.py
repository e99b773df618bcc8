"""Crashes in a world: an impact, rotor strikes between vehicles, a crash ending a closed-loop
flight cleanly (exit 0, the crash in the summary), a crashed vehicle disarmed while the others
fly on, and the events' JSON form."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from mjrotor.cli.run import main
from mjrotor.model.airframe import load_airframe
from mjrotor.model.collision import gear_dimensions
from mjrotor.model.paper import with_model
from mjrotor.performance.figures import format_summary
from mjrotor.physics.contacts import CrashLimits
from mjrotor.physics.engine import MujocoEngine
from mjrotor.scenarios.flight import fly
from mjrotor.scenarios.in_world import fly_in_world
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.util.constants import GRAVITY
from mjrotor.world.compose import compose
from mjrotor.world.scene import Pose

# the paper's idealised model: these tests time the world's events against straight paths and free fall
# (no drag, no ground effect) and compare a world's flight with the free-flight engine's
AF = with_model(load_airframe("h6"), "paper")
WALL = ["h6", "--scene", "room", "--spawn", "3.5,0,0", "--scenario", "step_xyz", "--duration", "3",
        "--no-record", "--no-crosscheck"]


def box_top(model: mujoco.MjModel, body: str) -> float:
    """The height of the top face of ``body``'s (level: box or upright cylinder) geom, from
    MuJoCo's compiled model."""
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    g = next(i for i in range(model.ngeom) if model.geom_bodyid[i] == model.body(body).id)
    assert d.geom_xmat[g][8] == 1.0  # level: the geom's z is the world's
    half = {mujoco.mjtGeom.mjGEOM_BOX: 2, mujoco.mjtGeom.mjGEOM_CYLINDER: 1}[mujoco.mjtGeom(model.geom_type[g])]
    return float(d.geom_xpos[g][2] + model.geom_size[g][half])


def test_a_fall_onto_the_pad_above_the_crash_speed_is_an_impact_crash_when_the_gear_reaches_it():
    """h6 with its rotors stopped, 0.5 m above the room's landing pad, falling at 4 m/s: the gear's
    feet (gear height h below the COG) reach the pad's top when z0 - v0 t - g t^2 / 2 = top + h;
    the event is at the first step at or after that, at the speed of the step before
    (v0 + g (t - dt), free fall), and that is above the crash speed: an impact crash too."""
    world = compose("room", [AF], [Pose()])
    engine = MujocoEngine(world)
    top = box_top(world.model, "landing_pad")
    z0, v0 = top + 0.5, 4.0
    start = VehicleState.at_rest(6, position=(0.0, 0.0, z0), velocity=(0.0, 0.0, -v0))
    engine.run(HeldCommands.constant(np.zeros(6), 0.2), 0.2, start)
    h = gear_dimensions(AF)["height"]
    g = GRAVITY
    hit = (-v0 + math.sqrt(v0**2 + 2 * g * (z0 - top - h))) / g
    first, crash = engine.events[:2]
    assert first.kind == "collision" and first.bodies == ("h6/vehicle", "landing_pad")
    assert hit <= first.time_s < hit + engine.dt + 1e-9
    assert first.speed_m_s == pytest.approx(v0 + g * (first.time_s - engine.dt), rel=1e-9)
    assert first.speed_m_s > CrashLimits().crash_speed_m_s
    assert all(p.startswith("h6/gear_") for p in first.parts)
    assert (crash.kind, crash.cause, crash.time_s, crash.bodies) == ("crash", "impact", first.time_s, first.bodies)


def test_the_same_fall_below_the_crash_speed_is_a_collision_only():
    world = compose("room", [AF], [Pose()])
    engine = MujocoEngine(world)
    top = box_top(world.model, "landing_pad")
    start = VehicleState.at_rest(6, position=(0.0, 0.0, top + 0.3), velocity=(0.0, 0.0, -1.0))
    engine.run(HeldCommands.constant(np.zeros(6), 0.3), 0.3, start)
    kinds = [e.kind for e in engine.events]
    assert kinds and set(kinds) == {"collision"}
    assert engine.events[0].speed_m_s < CrashLimits().crash_speed_m_s


def test_a_crash_into_a_wall_ends_a_closed_loop_flight_with_exit_0_and_the_crash_in_the_summary(capsys):
    """step_xyz from 0.5 m before the room's east wall: a rotor strikes the wall; the flight ends
    there (not at its 3 s), exit 0, and the summary and --json say so."""
    assert main(WALL) == 0
    text = capsys.readouterr().out
    assert "crash: h6 at t = " in text and "(rotor strike): h6/vehicle hit wall_east" in text
    assert "the flight ended at t = " in text
    assert main([*WALL, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    crash = next(e for e in data["events"] if e["kind"] == "crash")
    for e in data["events"]:  # the fields, with their types
        assert isinstance(e["time_s"], float) and isinstance(e["kind"], str) and isinstance(e["speed_m_s"], float)
        assert isinstance(e["bodies"], list) and len(e["bodies"]) == 2
    assert crash["cause"] == "rotor strike" and crash["bodies"] == ["h6/vehicle", "wall_east"]
    assert any(p.startswith("h6/disc") for p in crash["parts"])
    assert data["world"]["crashed"] == ["h6"]
    assert data["world"]["ended_at_s"] == pytest.approx(crash["time_s"], abs=1e-9)
    assert crash["time_s"] < 3.0
    assert data["final_state"]["time_s"] == pytest.approx(crash["time_s"], abs=1e-9)
    assert "crash: h6" in format_summary(data)


def test_two_vehicles_flown_at_each_other_closed_loop_both_crash_and_the_flight_ends():
    """Two h6 face each other 1.2 m apart and each steps 1.5 m forward: a vehicle-vehicle
    collision, judged for both (rotor strikes), and the flight ends at once (nothing flies)."""
    r = fly_in_world(None, [AF, AF], ["-0.6,0,0,0", "0.6,0,0,180"], "track", params={"setpoint": "1.5,0,1"},
                     duration=3.0, with_crosscheck=False)
    w = r.world
    hit = w.events[0]
    assert hit.kind == "collision" and hit.bodies == ("h6_1/vehicle", "h6_2/vehicle")
    crashes = w.crashes
    assert [(c.vehicle, c.bodies, c.cause) for c in crashes] == [
        (0, ("h6_1/vehicle", "h6_2/vehicle"), "rotor strike"), (1, ("h6_2/vehicle", "h6_1/vehicle"), "rotor strike"),
    ]
    assert all(c.time_s == hit.time_s for c in crashes)
    assert w.ended_at == pytest.approx(hit.time_s, abs=1e-9)
    for t in w.trajectories:
        assert t.time[-1] == pytest.approx(hit.time_s, abs=1e-9)
    a, b = (t.position[-1] for t in w.trajectories)
    assert a[0] < 0 < b[0] and b[0] - a[0] < 2 * 0.6  # they closed in before touching


def test_a_crashed_vehicle_is_disarmed_and_the_others_fly_on_as_alone():
    """Of two h6 flying step_xyz, the one spawned before the east wall crashes into it: its rotors
    are commanded off from the next control tick; the other flies its 1.5 s exactly as alone."""
    alone = fly(AF, "step_xyz", duration=1.5, with_crosscheck=False)
    r = fly_in_world("room", [AF, AF], ["3.5,0,0", "0,0,0"], "step_xyz", duration=1.5, with_crosscheck=False)
    w = r.world
    assert w.ended_at is None
    crash = w.crashes[0]
    assert crash.vehicle == 0 and crash.bodies == ("h6_1/vehicle", "wall_east")
    crashed, other = w.trajectories
    period = 1.0 / r.params["rate"]
    after = crashed.time >= crash.time_s + period + 1e-9
    assert after.any() and np.all(crashed.omega_cmd[after] == 0.0)
    assert np.all(np.any(crashed.omega_cmd[crashed.time < crash.time_s - 1e-9] > 0.0, axis=1))  # armed before
    assert np.array_equal(other.position, alone.trajectory.position)
    assert np.array_equal(other.omega, alone.trajectory.omega)


def x_reach(part, position: np.ndarray, R: np.ndarray) -> float:
    """How far along world +x the collision part reaches with the body at ``position``, turned by
    ``R`` (body to world), from the part's own shape (not from MuJoCo)."""
    c = position + R @ part.pos
    if part.kind == "box":  # the box's axes are the body's
        return float(c[0] + np.abs(R[0]) @ np.asarray(part.size))
    if part.kind == "sphere":
        return float(c[0] + part.size[0])
    a = R @ part.axis
    if part.kind == "capsule":
        return float(c[0] + abs(a[0]) * part.half_length + part.size[0])
    assert part.kind == "cylinder"
    radius, half = part.size
    return float(c[0] + abs(a[0]) * half + radius * math.sqrt(max(0.0, 1.0 - a[0] ** 2)))


def test_the_closed_loop_wall_strike_is_at_the_first_sample_whose_shape_reaches_the_wall():
    """step_xyz toward the room's east wall (its face at x = 4 m), tilting as it accelerates: the
    collision is reported at the first sample at which the vehicle's collision shapes, placed by
    the flown position and attitude, reach x = 4 m, and names the disc that reaches furthest."""
    from mjrotor.model.collision import collision_parts
    from mjrotor.util.rotations import quat_to_matrix

    r = fly_in_world("room", [AF], ["3.5,0,0"], "step_xyz", duration=1.5, with_crosscheck=False)
    traj = r.trajectory
    parts = collision_parts(AF)
    reach = np.array([[x_reach(p, traj.position[i], quat_to_matrix(traj.quaternion[i])) for p in parts]
                      for i in range(traj.n_samples)])
    first = int(np.argmax(reach.max(axis=1) >= 4.0))
    assert reach[first].max() - 4.0 > 1e-6 and 4.0 - reach[first - 1].max() > 1e-6  # not a borderline sample
    hit = r.world.events[0]
    assert hit.kind == "collision" and hit.bodies == ("h6/vehicle", "wall_east")
    assert hit.time_s == pytest.approx(traj.time[first], abs=1e-12)
    assert f"h6/{parts[int(np.argmax(reach[first]))].name}" in hit.parts


def counting_looks(watch) -> list[int]:
    """Record the step of every state the watch lists the contacts of."""
    steps: list[int] = []
    look = watch._look

    def counted(row, step, before):
        steps.append(step)
        return look(row, step, before)

    watch._look = counted
    return steps


def test_a_landing_then_rest_is_one_collision_and_the_rest_is_listed_rarely():
    """h6, rotors off, dropped from 3 cm onto the room's floor and left 1 s: one collision (below
    the crash speed), and of the 1000 states only the few where the contact count changes and one
    every refresh_steps in the steady contact are listed again."""
    from mjrotor.model.collision import standing_height

    engine = MujocoEngine(compose("room", [AF], [Pose((-2.0, -2.0, 0.0))]))
    steps = counting_looks(engine.watch)
    start = VehicleState.at_rest(6, position=(-2.0, -2.0, standing_height(AF) + 0.03))
    engine.run(HeldCommands.constant(np.zeros(6), 1.0), 1.0, start)
    assert [(e.kind, e.bodies) for e in engine.events] == [("collision", ("h6/vehicle", "floor"))]
    periodic = 1000 // engine.watch.refresh_steps
    assert periodic <= len(steps) < periodic + 100  # not the ~920 states in contact


def test_a_slow_tip_over_in_a_steady_contact_is_caught_between_two_looks():
    """States handed to the watch by hand: h6 standing on the floor, turning about x by 0.8 deg a
    step with the contact count unchanged: the tip-over is the first state above 60 deg (step 77,
    between the looks at steps 75 and 100)."""
    from mjrotor.model.collision import standing_height
    from mjrotor.physics.contacts import CollisionWatch

    world = compose("room", [AF], [Pose((-2.0, -2.0, 0.0))])
    engine = MujocoEngine(world)
    row = np.zeros(engine.layout.size)
    row[1:4], row[4] = (-2.0, -2.0, standing_height(AF)), 1.0
    watch = CollisionWatch(world)
    steps = counting_looks(watch)
    watch.reset(engine.full_row(row[None]))
    resting = watch._prev_ncon
    assert resting > 0
    rows = []
    for j in range(100):
        r = row.copy()
        r[0] = (j + 1) * engine.dt
        half = math.radians(0.8 * j) / 2
        r[4:8] = (math.cos(half), math.sin(half), 0.0, 0.0)
        rows.append(engine.full_row(r[None]))
    watch.on_chunk(0, np.array(rows), np.full(100, resting))
    assert steps == [0, 25, 50, 75, 100]  # the start, then every refresh_steps only
    (crash,) = [e for e in watch.events if e.kind == "crash"]
    assert crash.cause == "tip-over" and crash.time_s == rows[76][0]
    assert not [e for e in watch.events if e.kind == "collision"]  # the touch went on: no new collision
