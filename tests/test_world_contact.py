"""The vehicle on the ground: resting, dropped, struck; contact events; leaving through a ground
without contacts; the exported MJCF alone in plain MuJoCo."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest
from conftest import ROOT, SHIPPED

import mjrotor
from mjrotor.model.collision import gear_dimensions, standing_height
from mjrotor.model.paper import with_model
from mjrotor.physics.contacts import CRASH, IMPACT, LIFTOFF, ROTOR_STRIKE, TOUCHDOWN, ContactEvents, tilt_deg
from mjrotor.physics.engine import Simulator
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.util.constants import GRAVITY


def normal_force(model, traj) -> float:
    """Summed normal force of the contacts at the trajectory's last state."""
    d = mujoco.MjData(model)
    d.qpos[:3], d.qpos[3:7] = traj.position[-1], traj.quaternion[-1]
    d.qvel[:3], d.qvel[3:] = traj.velocity[-1], traj.omega_body[-1]
    mujoco.mj_forward(model, d)
    f6, total = np.zeros(6), 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(model, d, i, f6)
        total += f6[0]
    return total


@pytest.mark.parametrize("name", SHIPPED)
def test_at_rest_on_the_ground_for_ten_seconds(name):
    af = mjrotor.load_airframe(name)
    sim = Simulator(af, ground=0.0)
    init = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, standing_height(af)))  # the feet just touching
    events = ContactEvents(sim, init)
    traj = sim.run(HeldCommands.constant(np.zeros(af.n_rotors), 10.0), 10.0, init, record_every=10,
                   observers=[events])
    assert traj.time[-1] == pytest.approx(10.0)
    assert normal_force(sim.model, traj) == pytest.approx(af.mass * GRAVITY, rel=5e-3)
    drift = np.linalg.norm(traj.position - traj.position[0], axis=1).max()
    assert drift < 1e-3
    assert tilt_deg(traj.quaternion).max() < 0.01  # level
    assert events.events == [] and events.on_ground()  # it never left the ground


def drop(name: str, height: float, euler=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0), duration=1.5, **kw):
    af = with_model(mjrotor.load_airframe(name), "paper")  # free fall without drag: the closed forms below
    h = gear_dimensions(af)["height"]
    sim = Simulator(af, ground=0.0)
    init = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, h + height), euler=euler, velocity=velocity)
    events = ContactEvents(sim, init, **kw)
    traj = sim.run(HeldCommands.constant(np.zeros(af.n_rotors), duration), duration, init, observers=[events])
    return af, sim, traj, events


def test_a_drop_is_a_touchdown_at_the_free_fall_time_and_speed():
    af, sim, traj, events = drop("h6", 0.2)
    (touch,) = events.events
    assert touch.kind == TOUCHDOWN and touch.bodies == ("vehicle", "ground")
    assert all(p.startswith("gear_") for p in touch.parts) and len(touch.parts) == 4
    t_fall = np.sqrt(2 * 0.2 / GRAVITY)
    assert t_fall <= touch.time_s <= t_fall + 2 * sim.dt  # the first step whose end state touches
    # the approach speed: the speed of the state before the contact, g t exactly (free fall, RK4)
    assert touch.speed_m_s == pytest.approx(GRAVITY * (touch.time_s - sim.dt), rel=1e-9)
    assert touch.vertical_speed_m_s == pytest.approx(-touch.speed_m_s, rel=1e-9)
    assert traj.position[-1, 2] == pytest.approx(gear_dimensions(af)["height"], abs=1e-4)  # resting on its gear
    as_json = touch.as_dict()
    assert {"time_s", "kind", "bodies", "speed_m_s"} <= set(as_json) and as_json["bodies"] == ["vehicle", "ground"]


def test_a_fast_impact_is_a_crash_and_can_end_the_run():
    _, _, traj, events = drop("x4", 1.0, duration=1.0)
    kinds = [e.kind for e in events.events]
    assert kinds[0] == CRASH and events.crash.cause == IMPACT
    assert events.crash.speed_m_s == pytest.approx(np.sqrt(2 * GRAVITY * 1.0), rel=0.01)
    assert LIFTOFF in kinds  # it bounced
    _, sim, traj, events = drop("x4", 1.0, duration=1.0, stop_on_crash=True)
    assert [e.kind for e in events.events] == [CRASH] and sim.stopped_at == pytest.approx(events.crash.time_s)
    assert traj.time[-1] == pytest.approx(sim.stopped_at) and traj.meta["n_steps"] < 1000


def test_a_tilted_landing_strikes_a_rotor():
    _, _, _, events = drop("h6", 0.3, euler=(0.8, 0.0, 0.0))
    crash = events.crash
    assert crash is not None and crash.cause == ROTOR_STRIKE and all(p.startswith("disc") for p in crash.parts)


def test_a_vehicle_on_its_side_tips_over():
    _, _, _, events = drop("h6", 0.2, euler=(1.3, 0.0, 0.0))
    assert events.crash is not None


def test_without_contacts_leaving_through_the_ground_is_an_error():
    af = mjrotor.load_airframe("h6")
    sim = Simulator(af, ground=0.0, contacts=False)
    init = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, 0.5))
    with pytest.raises(mjrotor.SimulationError, match="left through the ground .* contacts off") as info:
        sim.run(HeldCommands.constant(np.zeros(af.n_rotors), 1.0), 1.0, init)
    assert info.value.time == pytest.approx(np.sqrt(2 * 0.5 / GRAVITY), abs=2e-3)


DROP_ALONE = """
import sys, mujoco, numpy as np
m = mujoco.MjModel.from_xml_path(sys.argv[1])
d = mujoco.MjData(m)
height = float(sys.argv[2])
d.qpos[2] = height + 0.2
mujoco.mj_forward(m, d)
for _ in range(3000):
    mujoco.mj_step(m, d)
names = sorted({m.geom(int(g)).name for c in d.contact[:d.ncon] for g in c.geom})
print(repr(float(d.qpos[2])), float(np.abs(d.qvel).max()), ",".join(names), int(d.ncon))
"""


def test_the_exported_world_alone_in_mujoco_lands_on_its_gear(tmp_path):
    out = tmp_path / "h6.xml"
    mjrotor_command = [sys.executable, "-c", "import sys; from mjrotor.cli.main import main; sys.exit(main())"]
    r = subprocess.run([*mjrotor_command, "mjcf", "h6", "--ground", "-o", str(out)], cwd=ROOT,  # mjrotor mjcf ...
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    h = gear_dimensions(mjrotor.load_airframe("h6"))["height"]
    r = subprocess.run([sys.executable, "-c", DROP_ALONE, str(out), repr(h)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    z, speed, names, ncon = r.stdout.split()
    assert abs(float(z) - h) < 1e-4 and float(speed) < 1e-6
    assert names.split(",") == ["gear_leg1", "gear_leg2", "gear_leg3", "gear_leg4", "ground"] and int(ncon) == 4


# the two gear types besides the default legs, on x4 (a YAML airframe as a user writes it: x4's
# file with a landing_gear section): skids with their sizes given, points with a count and the
# sizes from the frame
GEARS = {
    "skids": ("{type: skids, height: 0.06, spread: 0.07, length: 0.09}", ["gear_skid1", "gear_skid2"]),
    "points": ("{type: points, count: 3}", ["gear_foot1", "gear_foot2", "gear_foot3"]),
}


def x4_with_gear(tmp_path, gear: str):
    path = tmp_path / f"x4_{gear}.yaml"
    text = (ROOT / "airframes" / "x4.yaml").read_text(encoding="utf-8").replace("name: x4", f"name: x4_{gear}")
    path.write_text(text + f"landing_gear: {GEARS[gear][0]}\n", encoding="utf-8")
    return mjrotor.load_airframe(str(path))


def contacts_at(model, traj) -> list[tuple[str, np.ndarray]]:
    """(the vehicle's geom, the contact point) of every contact at the trajectory's last state."""
    d = mujoco.MjData(model)
    d.qpos[:3], d.qpos[3:7] = traj.position[-1], traj.quaternion[-1]
    mujoco.mj_forward(model, d)
    out = []
    for c in d.contact[: d.ncon]:
        names = [model.geom(int(g)).name for g in c.geom]
        assert "ground" in names
        out.append((next(n for n in names if n != "ground"), np.array(c.pos)))
    return out


@pytest.mark.parametrize("gear", sorted(GEARS))
def test_at_rest_on_skids_and_on_points(tmp_path, gear):
    """x4 on skids (sizes given) and on three points (sizes from the frame) rests 2 s on the ground
    with the rotors off: touching with its gear only, each skid and each foot where the airframe
    puts it, the COG at the gear's height, the weight carried, no drift, level."""
    af = x4_with_gear(tmp_path, gear)
    dims = gear_dimensions(af)
    if gear == "skids":
        assert (dims["height"], dims["spread"], dims["length"]) == (0.06, 0.07, 0.09)
    sim = Simulator(af, ground=0.0)
    init = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, standing_height(af)))
    events = ContactEvents(sim, init)
    traj = sim.run(HeldCommands.constant(np.zeros(af.n_rotors), 2.0), 2.0, init, record_every=10, observers=[events])
    assert traj.position[-1, 2] == pytest.approx(dims["height"], abs=1e-4)  # the COG on the gear
    assert normal_force(sim.model, traj) == pytest.approx(af.mass * GRAVITY, rel=5e-3)
    assert np.linalg.norm(traj.position - traj.position[0], axis=1).max() < 1e-3
    assert tilt_deg(traj.quaternion).max() < 0.01
    assert events.events == [] and events.on_ground()
    found = contacts_at(sim.model, traj)
    assert sorted({name for name, _ in found}) == GEARS[gear][1]  # the gear only: no arm, hub or disc
    for name, point in found:
        k = int(name[-1]) - 1
        if gear == "skids":  # a tube along body x at y = +-spread, within its length
            assert point[1] == pytest.approx((1.0, -1.0)[k] * dims["spread"], abs=1e-3)
            assert abs(point[0]) <= dims["length"] + 1e-9
        else:  # a foot at the spread, between the arms: azimuth (k + 1/2) 360/count
            az = 2.0 * np.pi * (k + 0.5) / 3
            assert point[:2] == pytest.approx(dims["spread"] * np.array([np.cos(az), np.sin(az)]), abs=1e-3)
        assert point[2] == pytest.approx(0.0, abs=1e-4)


@pytest.mark.parametrize("gear", sorted(GEARS))
def test_takeoff_land_on_skids_and_on_points(tmp_path, gear):
    """A short takeoff_land on x4 with that gear: lift-off, a touch-down on the gear below 0.5 m/s,
    back on its gear at the take-off point with the rotors stopped."""
    from mjrotor.scenarios.flight import fly

    af = x4_with_gear(tmp_path, gear)
    short = {"height": 0.3, "climb_time": 0.6, "hover_time": 0.3, "idle_time": 0.2, "spinup_time": 0.3}
    r = fly(af, "takeoff_land", duration=3.3, params=short, timestep=0.002, with_crosscheck=False)
    m = r.metrics
    assert [e.kind for e in r.events] == [LIFTOFF, TOUCHDOWN] and not m["crashed"]
    touch = r.events[1]
    assert touch.parts and all(p in GEARS[gear][1] for p in touch.parts)
    assert 0.0 < m["touchdown_vertical_speed_m_s"] < 0.5
    assert m["landing_position_error_m"] < 0.05 and m["rotors_stopped"]
    assert r.trajectory.position[-1, 2] == pytest.approx(standing_height(af), abs=2e-3)
