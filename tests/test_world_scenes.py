"""Scenes and many vehicles in one world: the shipped scenes, attaching vehicles, the world engine
(exact against the one-vehicle engine in free flight), collision events, bad input."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mjrotor.model.airframe import load_airframe
from mjrotor.model.collision import collision_parts, gear_dimensions, lowest_collision_point
from mjrotor.model.paper import with_model
from mjrotor.physics.engine import MujocoEngine, Simulator
from mjrotor.scenarios.flight import fly
from mjrotor.scenarios.in_world import (
    START_CLEARANCE_M,
    fly_in_world,
    formation,
    start_lift,
    to_local,
    to_world,
    trajectory_to_local,
)
from mjrotor.scenarios.registry import get_scenario, hover_omega2
from mjrotor.types.commands import HeldCommands
from mjrotor.types.state import VehicleState
from mjrotor.util.errors import InputError
from mjrotor.world.compose import compose
from mjrotor.world.scene import Pose, Spawn, parse_spawn, shipped_scenes

# the paper's idealised model: these tests time the world's events against straight paths and free fall
# (no drag, no ground effect) and compare a world's flight with the free-flight engine's
AF = with_model(load_airframe("h6"), "paper")
HOVER = hover_omega2(AF)


def reach_x(af) -> float:
    """How far the vehicle's colliding geoms reach along body +x from the COG (m), from the
    airframe's parts (not from MuJoCo)."""
    out = []
    for p in collision_parts(af):
        if p.kind in ("box", "cylinder"):  # boxes: half extent; cylinders here stand along z: the radius
            assert p.kind == "box" or abs(p.axis[2]) == 1.0
            out.append(p.pos[0] + p.size[0])
        elif p.kind == "sphere":
            out.append(p.pos[0] + p.size[0])
        else:  # capsule
            out.append(p.pos[0] + abs(p.half_length * p.axis[0]) + p.size[0])
    return max(out)


def test_shipped_scenes_load_in_plain_mujoco_with_named_bodies_and_sites():
    scenes = shipped_scenes()
    assert {"room", "field"} <= set(scenes)
    for name, path in scenes.items():
        m = mujoco.MjModel.from_xml_path(str(path))  # no mjrotor involved
        bodies = {m.body(i).name for i in range(m.nbody)}
        sites = {m.site(i).name for i in range(m.nsite)}
        assert "spawn" in sites, name
        assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT == 0
        if name == "room":
            assert {"wall_north", "wall_south", "wall_east", "wall_west", "landing_pad", "pillar"} <= bodies
        if name == "field":
            assert m.nmesh >= 1 and {"tree_1", "gate", "shed", "ramp"} <= bodies


def test_free_flight_in_a_scene_is_the_one_vehicle_engine_exactly():
    """Away from every obstacle, the world's engine flies the same numbers as the one-vehicle
    engine, closed loop, with the full force model (prefixed names, extra bodies, contacts on)."""
    alone = fly(AF, "step_xyz", duration=1.0, with_crosscheck=False)
    inside = fly_in_world("room", [AF], [Pose((0.0, 0.0, 0.0))], "step_xyz", duration=1.0, with_crosscheck=True)
    assert np.array_equal(inside.trajectory.position, alone.trajectory.position)
    assert np.array_equal(inside.trajectory.quaternion, alone.trajectory.quaternion)
    assert np.array_equal(inside.trajectory.omega, alone.trajectory.omega)
    assert inside.metrics.keys() == alone.metrics.keys()
    assert np.array_equal(list(inside.metrics.values()), list(alone.metrics.values()), equal_nan=True)
    assert inside.world.events == []
    assert inside.crosscheck is not None and inside.crosscheck.max_position_error_m < 1e-7


def test_a_turned_spawn_carries_the_scenario_and_its_reference():
    """Spawned at (1, 0.5, 0) turned 90 deg, step_xyz flies alone's path turned 90 deg and moved
    to (1, 0.5, 0), with the same metrics (the controller flies in the scenario's frame)."""
    alone = fly(AF, "step_xyz", duration=1.5, with_crosscheck=False)
    r = fly_in_world("room", [AF], ["1,0.5,0,90"], "step_xyz", duration=1.5, with_crosscheck=False)
    p = alone.trajectory.position
    turned = np.stack([1.0 - p[:, 1], 0.5 + p[:, 0], p[:, 2]], axis=1)  # R_z(90 deg) p + (1, 0.5, 0)
    assert np.max(np.abs(r.trajectory.position - turned)) < 1e-9
    assert np.max(np.abs(r.trajectory.euler[:, 2] - (alone.trajectory.euler[:, 2] + math.pi / 2))) < 1e-9
    assert r.metrics["final_position_error_m"] == pytest.approx(alone.metrics["final_position_error_m"], abs=1e-9)
    assert r.metrics["overshoot_pct"] == pytest.approx(alone.metrics["overshoot_pct"], abs=1e-6)


def test_frames_round_trip():
    pose = Pose((1.0, -2.0, 0.5), math.radians(37.0))
    s = VehicleState.at_rest(6, position=(0.3, 0.2, 1.0), euler=(0.1, -0.2, 0.3), velocity=(1.0, 2.0, 3.0))
    back = to_local(to_world(s, pose), pose)
    assert back.position == pytest.approx(s.position, abs=1e-12)
    assert back.quaternion == pytest.approx(s.quaternion, abs=1e-12)
    assert back.velocity == pytest.approx(s.velocity, abs=1e-12)
    assert to_world(s, pose).euler[2] == pytest.approx(0.3 + math.radians(37.0), abs=1e-12)


def test_flight_into_a_wall_reports_the_collision_when_the_path_reaches_it():
    """h6 flies at 2 m/s along +x at hover thrust toward the room's east wall (its face at
    x = 4 m): the first sample at which its reach touches the face is the collision's time."""
    engine = MujocoEngine(compose("room", [AF], [Pose()]))
    x0, v = 2.5, 2.0
    start = VehicleState.at_rest(6, position=(x0, 0.0, 1.2), velocity=(v, 0.0, 0.0), rotor_omega2=HOVER)
    engine.run(HeldCommands.constant(HOVER, 1.0), 1.0, start)
    hit = (4.0 - reach_x(AF) - x0) / v  # the path touches the wall face here
    events = engine.events
    assert events, "no collision reported"
    first = events[0]
    assert first.kind == "collision"
    assert first.bodies == ("h6/vehicle", "wall_east")
    assert hit <= first.time_s < hit + engine.dt + 1e-9
    assert first.speed_m_s == pytest.approx(v, rel=1e-9)
    assert engine.collisions()[1][0][0] == pytest.approx(4.0, abs=2.5e-3)  # the contact point: on the wall's face
    assert first.parts and first.parts[0].startswith("h6/")


def test_two_vehicles_flown_into_each_other_report_a_vehicle_vehicle_collision():
    engine = MujocoEngine(compose(None, [AF, AF], [Pose(), Pose()]))
    start = VehicleState(
        np.array([[-1.0, 0.0, 1.2], [1.0, 0.0, 1.2]]), np.array([[1.0, 0, 0, 0]] * 2),
        np.array([[1.0, 0, 0], [-1.0, 0, 0]]), np.zeros((2, 3)), np.tile(HOVER, (2, 1)),
    )
    engine.run(HeldCommands.constant(HOVER, 1.0), 1.0, start)
    hit = (2.0 - 2 * reach_x(AF)) / 2.0  # closing at 2 m/s from 2 m apart
    first = engine.events[0]
    assert first.bodies == ("h6_1/vehicle", "h6_2/vehicle")
    assert first.vehicle == 0
    assert hit <= first.time_s < hit + engine.dt + 1e-9
    assert first.speed_m_s == pytest.approx(2.0, rel=1e-4)  # the discs' normal is a hair off x


def test_a_formation_each_with_its_own_reference():
    """Four h6 on a grid around the room's spawn site hold hover_hold each at its own place."""
    r = fly_in_world("room", [AF] * 4, formation(4, Spawn(site="spawn"), AF), "hover_hold", duration=1.0,
                     with_crosscheck=False)
    w = r.world
    assert w.names == ["h6_1", "h6_2", "h6_3", "h6_4"]
    spacing = 5.0 * float(np.max(np.linalg.norm(AF.positions[:, :2], axis=1)))
    ends = np.array([t.position[-1] for t in w.trajectories])
    expected = np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]]) * spacing / 2
    assert ends[:, :2] == pytest.approx(expected, abs=0.02)
    assert ends[:, 2] == pytest.approx(0.02 + 1.0, abs=0.02)  # 1 m above the pad's top
    assert w.events == []


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda: compose("room", [AF], [Spawn(site="spwan")]), "has no site 'spwan' (did you mean 'spawn'?)"),
        (lambda: compose("room", [], []), "N >= 1"),
        (lambda: formation(0, Pose(), AF), ">= 1"),
        (lambda: parse_spawn("1,2"), "x,y,z[,yaw_deg]"),
        (lambda: compose("nosuchscene", [AF], [Pose()]), "unknown scene 'nosuchscene'"),
    ],
)
def test_bad_input_is_one_clear_line(call, needle):
    with pytest.raises(InputError) as exc:
        call()
    message = str(exc.value)
    assert needle in message and "\n" not in message


def test_a_scene_that_does_not_parse_names_the_file_and_mujocos_message(tmp_path):
    bad = tmp_path / "broken.xml"
    bad.write_text("<mujoco><worldbody><geom type='box' size='1 1 1'></worldbody></mujoco>")
    with pytest.raises(InputError) as exc:
        compose(str(bad), [AF], [Pose()])
    message = str(exc.value)
    assert str(bad) in message and "XML" in message and "\n" not in message


def test_a_vehicle_spawned_inside_an_obstacle_is_refused():
    with pytest.raises(InputError) as exc:
        fly_in_world("room", [AF], ["1.8,1.0,0"], "hover_hold", duration=0.1)  # inside the pillar
    message = str(exc.value)
    assert "starts inside 'pillar'" in message and "no room at the spawn pose" in message
    assert "\n" not in message


def test_free_flight_engine_unchanged():
    """The one-vehicle engine keeps contacts off (its model is the airframe's, with no scene)."""
    sim = Simulator(AF)
    assert sim.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT


def _lowest_collision_z(world, data) -> float:
    """The lowest point of the vehicles' collision geoms in ``data`` (after mj_forward), from MuJoCo's
    own geometry: a capsule's end caps, a sphere's bottom, a box's or cylinder's lowest corner."""
    m = world.model
    owner = world.vehicle_of_body()
    low = math.inf
    for g in range(m.ngeom):
        if owner[m.geom_bodyid[g]] < 0 or (m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0):
            continue
        c, R, size = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), m.geom_size[g]
        kind = int(m.geom_type[g])
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            z = c[2] - size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            z = c[2] - abs(R[2, 2]) * size[1] - size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            z = c[2] - abs(R[2, 2]) * size[1] - math.hypot(R[2, 0], R[2, 1]) * size[0]
        else:  # box
            z = c[2] - float(np.abs(R[2]) @ size)
        low = min(low, float(z))
    return low


def test_the_default_mission_in_a_scene_starts_lifted_clear_of_the_spawn_surface():
    """mission starts hovering at z = 0, which in the room put h6's gear 3.1 cm into the floor (the
    run was refused). In a scene its origin is lifted so that the gear's bottom is 1 cm above the
    spawn point (the pad's site, z = 0.02 m): checked on MuJoCo's own geoms. It flies the mission
    as it does alone (same metrics, the same path lifted), touching nothing."""
    r = fly_in_world("room", [AF], [Spawn(site="spawn")], "mission", duration=1.0, with_crosscheck=False)
    lift = r.world.lifts[0]
    assert lift == pytest.approx(gear_dimensions(AF)["height"] + START_CLEARANCE_M, abs=1e-12)
    assert lowest_collision_point(AF) == pytest.approx(-gear_dimensions(AF)["height"], abs=1e-12)
    assert r.world.poses[0].position == pytest.approx((0.0, 0.0, 0.02 + lift), abs=1e-12)
    d = mujoco.MjData(r.world.world.model)
    vehicle = r.world.world.vehicles[0]
    d.qpos[vehicle.qposadr : vehicle.qposadr + 3] = r.trajectory.position[0]
    d.qpos[vehicle.qposadr + 3 : vehicle.qposadr + 7] = r.trajectory.quaternion[0]
    mujoco.mj_forward(r.world.world.model, d)
    assert _lowest_collision_z(r.world.world, d) == pytest.approx(0.02 + START_CLEARANCE_M, abs=1e-9)
    assert r.world.events == []
    described = r.world.describe()["vehicles"][0]
    assert described["spawn"]["position_m"] == pytest.approx([0.0, 0.0, 0.02], abs=1e-12)  # as placed
    assert described["lift_m"] == lift
    alone = fly(AF, "mission", duration=1.0, with_crosscheck=False)
    for key, value in alone.metrics.items():
        assert r.metrics[key] == pytest.approx(value, abs=1e-9), key
    shifted = alone.trajectory.position + np.array([0.0, 0.0, 0.02 + lift])
    assert np.max(np.abs(r.trajectory.position - shifted)) < 1e-9


def test_a_start_high_enough_or_on_the_ground_is_not_lifted():
    """hover_hold starts 1 m up: not moved (step_xyz from 1 m flies the one-vehicle engine's path
    bit for bit in the room: test_free_flight_in_a_scene_is_the_one_vehicle_engine_exactly); at
    2 cm it is. takeoff_land stands on the surface: not moved. In an empty world (no floor) nothing
    is lifted."""
    params = get_scenario("takeoff_land").params(None)
    assert start_lift(AF, get_scenario("takeoff_land").build(AF, params, 10.0)) == 0.0
    params = get_scenario("hover_hold").params(None)
    assert start_lift(AF, get_scenario("hover_hold").build(AF, params, 1.0)) == 0.0
    low = get_scenario("hover_hold").params({"height": 0.02})
    assert start_lift(AF, get_scenario("hover_hold").build(AF, low, 1.0)) == pytest.approx(
        gear_dimensions(AF)["height"] + START_CLEARANCE_M - 0.02, abs=1e-12)
    r = fly_in_world(None, [AF], ["0,0,0"], "mission", duration=0.2, with_crosscheck=False)
    assert r.world.lifts == [0.0] and r.trajectory.position[0, 2] == 0.0


def test_a_lifted_start_inside_an_obstacle_is_still_refused():
    """The lift is relative to the spawn point, not a search for room: the mission spawned at the
    pillar (2.5 m tall) starts 6.1 cm up, still inside it."""
    with pytest.raises(InputError) as exc:
        fly_in_world("room", [AF], ["1.8,1.0,0"], "mission", duration=0.1)
    message = str(exc.value)
    assert "starts inside 'pillar'" in message and "no room at the spawn pose" in message
    assert "the vehicle at (1.8, 1, 0.061) m, its start lifted 6.1 cm clear of the spawn surface" in message


def test_a_prepared_setup_in_a_scene_is_lifted_as_a_flight_is():
    """A setup built already (a sweep point's) flown in a scene is lifted the same way."""
    sc = get_scenario("mission")
    setup = sc.build(AF, sc.params(None), 0.3)
    flown = fly_in_world("field", [AF], [None], sc, duration=0.3, setups=[setup], with_crosscheck=False)
    w = flown.world
    assert w.lifts[0] == pytest.approx(gear_dimensions(AF)["height"] + START_CLEARANCE_M, abs=1e-12)
    assert w.events == [] and w.ended_at is None
    local = trajectory_to_local(w.trajectories[0], w.poses[0])
    assert local.position[0] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)  # the scenario's frame
