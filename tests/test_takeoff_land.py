"""Take-off and landing: lift-off when the thrust crosses the weight, ``takeoff_land`` on every
shipped airframe, the landing after the mission, the cross-check over the airborne intervals,
and the free flight of the paper's scenarios left as it was."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from conftest import SHIPPED

import mjrotor
from mjrotor.cli.run import main
from mjrotor.control.takeoff import DISARMED, FLIGHT, IDLE, LAND, SPINUP
from mjrotor.model.cas import hover_allocation
from mjrotor.model.collision import standing_height
from mjrotor.physics.contacts import LIFTOFF, TOUCHDOWN, ContactEvents
from mjrotor.physics.engine import Simulator
from mjrotor.physics.forcemodel import Effects, rotor_radii
from mjrotor.recording.flight import scenario_events
from mjrotor.scenarios.flight import fly
from mjrotor.types.state import VehicleState
from mjrotor.util.constants import GRAVITY

# a short take-off and landing (coarse 2 ms physics step, 500 Hz control): 0.5 s on the ground
# (idle, spin-up), a 0.6 s climb to 0.3 m, 0.3 s of hover, the descent at 0.3 m/s, disarm
SHORT = {"height": 0.3, "climb_time": 0.6, "hover_time": 0.3, "idle_time": 0.2, "spinup_time": 0.3}
SHORT_S = 3.3


class Ramp:
    """Every rotor's command ramped from 0 in proportion to its hover command (t / ``T``) x ``top``."""

    def __init__(self, omega2_hover: np.ndarray, T: float, top: float, period: float) -> None:
        self.w2, self.T, self.top, self.period = omega2_hover, T, top, period

    def __call__(self, t: float, state) -> np.ndarray:
        return self.w2 * (self.top * t / self.T)


@pytest.mark.parametrize("ground_effect", [False, True])
def test_lift_off_when_the_thrust_crosses_the_weight(ground_effect):
    """Thrust ramped slowly from 0 on the ground: the lift-off event comes when the summed
    vertical thrust (with the ground effect, Cheeseman-Bennett, when it acts) reaches m g."""
    af = mjrotor.load_airframe("x4")
    sim = Simulator(af, ground=0.0, effects=Effects(ground_effect=ground_effect))
    init = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, standing_height(af)))
    events = ContactEvents(sim, init)
    traj = sim.run(Ramp(hover_allocation(af).omega2, 4.0, 1.3, sim.dt), 3.5, init, observers=[events])
    (lift,) = [e for e in events.events if e.kind == LIFTOFF]
    i = int(np.searchsorted(traj.time, lift.time_s - 1e-9))
    w2 = traj.omega[i] ** 2
    factor = 1.0
    if ground_effect:
        R = rotor_radii(af)
        hub = traj.position[i, 2] + af.positions[:, 2]
        factor = 1.0 / (1.0 - (R / (4.0 * np.maximum(hub, R / 2))) ** 2)
    thrust = float(np.sum(af.b * w2 * factor * af.axes[:, 2]))
    assert thrust == pytest.approx(af.mass * GRAVITY, rel=0.01)
    # and not before: a tenth of a second earlier the thrust was short of the weight by more than 1 %
    j = int(np.searchsorted(traj.time, lift.time_s - 0.1))
    early = float(np.sum(af.b * traj.omega[j] ** 2 * factor * af.axes[:, 2]))
    assert early < 0.99 * af.mass * GRAVITY
    assert np.all(traj.position[: j + 1, 2] < standing_height(af) + 1e-4)  # on its gear until then


@pytest.mark.parametrize("name", SHIPPED)
def test_takeoff_land_on_every_shipped_airframe(name):
    af = mjrotor.load_airframe(name)
    r = fly(af, "takeoff_land", duration=SHORT_S, params=SHORT, timestep=0.002, with_crosscheck=False)
    m = r.metrics
    phases = [p for _, p in r.setup.commands.log]
    assert phases == [IDLE, SPINUP, FLIGHT, LAND, DISARMED]
    assert [e.kind for e in r.events] == [LIFTOFF, TOUCHDOWN] and not m["crashed"]
    assert SHORT["idle_time"] + SHORT["spinup_time"] <= m["liftoff_time_s"] < 1.0  # after the spin-up
    assert r.trajectory.position[:, 2].max() == pytest.approx(standing_height(af) + SHORT["height"], abs=0.03)
    assert 0.0 < m["touchdown_vertical_speed_m_s"] < 0.5
    assert m["landing_position_error_m"] < 0.05
    assert m["rotors_stopped"] and m["final_max_rotor_speed_rad_s"] < 1.0
    assert m["landed_detected_s"] > m["touchdown_time_s"]
    assert r.trajectory.position[-1, 2] == pytest.approx(standing_height(af), abs=2e-3)  # back on its gear


def test_takeoff_land_in_a_wind_lands_near_the_take_off_point():
    """A steady 2 m/s side wind on the airframe that feels the air: the landing point is off the
    take-off point, by less than 5 cm."""
    from mjrotor.physics.wind import as_wind

    af = mjrotor.load_airframe("h6")
    r = fly(af, "takeoff_land", duration=SHORT_S, params=SHORT, timestep=0.002, with_crosscheck=False,
            wind=as_wind((2.0, 0.0, 0.0)))
    m = r.metrics
    assert 0.0 < m["landing_position_error_m"] < 0.05
    assert m["touchdown_vertical_speed_m_s"] < 0.5 and m["rotors_stopped"]
    texts = [e.text for e in scenario_events(r)]  # the recording's event log
    assert "lift-off" in texts and any(t.startswith("touch-down: ") for t in texts)
    assert "landed (detected): disarmed, the rotors spin down" in texts


def test_takeoff_land_json_cross_checks_the_airborne_interval(capsys):
    """``--json``: the events, the landing metrics, and the cross-check over the flight in the air
    only (exact there), with the intervals in contact listed."""
    argv = ["x4", "--scenario", "takeoff_land", "--duration", str(SHORT_S), "--no-record", "--json"]
    argv += [f"--param={k}={v}" for k, v in SHORT.items()]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ground_z_m"] == 0.0 and data["contacts"] is True
    kinds = [e["kind"] for e in data["events"]]
    assert kinds == [LIFTOFF, TOUCHDOWN]
    lift, touch = data["events"]
    cc = data["crosscheck"]
    spans = cc["contact_intervals"]
    assert len(spans) == 2 and spans[0][0] == 0.0 and spans[-1][1] == pytest.approx(SHORT_S)
    assert spans[0][1] == pytest.approx(lift["time_s"], abs=0.002)  # on the ground until the lift-off
    assert spans[1][0] == pytest.approx(touch["time_s"], abs=0.002)  # and from the touch-down
    assert cc["seconds"] == pytest.approx(spans[1][0] - spans[0][1], abs=1e-9)
    assert cc["max_position_error_m"] < 1e-9 and cc["max_attitude_error_rad"] < 1e-9
    assert data["metrics"]["touchdown_vertical_speed_m_s"] < 0.5 and data["metrics"]["rotors_stopped"] is True


def test_mission_land_lands_after_the_mission():
    """The mission from the ground: the same figure-eight as the free-flight mission (tracked as
    closely), then the landing at the take-off point."""
    p = {"height": 0.5, "land_height": 0.2, "climb_time": 1.0, "size": 0.3, "period": 3.0, "laps": 1.0,
         "ramp": 0.5}
    af = mjrotor.load_airframe("x4")
    r = fly(af, "mission_land", duration=8.0, params={**p, "idle_time": 0.2, "spinup_time": 0.3}, timestep=0.002,
            with_crosscheck=False)
    m = r.metrics
    assert [e.kind for e in r.events] == [LIFTOFF, TOUCHDOWN]
    assert [ph for _, ph in r.setup.commands.log] == [IDLE, SPINUP, FLIGHT, LAND, DISARMED]
    assert m["rmse_position_m"] < 0.01  # it flew the mission (the whole flight against its reference)
    assert m["touchdown_vertical_speed_m_s"] < 0.5 and m["landing_position_error_m"] < 0.05 and m["rotors_stopped"]
    free = fly(af, "mission", duration=6.5, params=p, timestep=0.002, with_crosscheck=False).metrics
    assert m["max_position_error_m"] == pytest.approx(free["max_position_error_m"], rel=0.05)  # the figure-eight's


def test_a_ground_scenario_needs_the_ground():
    af = mjrotor.load_airframe("x4")
    free = replace(af, simulation=replace(af.simulation, ground=False))
    with pytest.raises(mjrotor.InputError, match="'takeoff_land' starts on the ground: it needs a world with the "
                       "ground .*simulation.ground: false"):
        fly(free, "takeoff_land", duration=1.0)


def test_the_paper_scenarios_stay_in_free_flight():
    """The scenarios that start in the air fly without a ground, as before: no contacts, no
    contact intervals, the cross-check exact over the whole flight."""
    r = fly(mjrotor.load_airframe("h6"), "hover_hold", duration=1.0)
    assert r.events == [] and r.crosscheck is not None and r.crosscheck.contact_intervals == ()
    assert r.crosscheck.seconds == pytest.approx(1.0) and r.crosscheck.max_position_error_m < 1e-9
    assert r.trajectory.meta.get("ground") is None


def test_takeoff_land_on_the_rooms_landing_pad():
    """In a scene: from the room's pad (its site ``spawn``) and back onto it; the touch-down is
    the collision with the pad after the lift-off."""
    from mjrotor.scenarios.in_world import fly_in_world

    af = mjrotor.load_airframe("x4")
    r = fly_in_world("room", [af], ["spawn"], "takeoff_land", duration=SHORT_S, params=SHORT, timestep=0.002,
                     with_crosscheck=False)
    m = r.metrics
    assert [(e.kind, e.bodies[1]) for e in r.world.events] == [("collision", "landing_pad")]
    assert SHORT["idle_time"] + SHORT["spinup_time"] < m["liftoff_time_s"] < m["touchdown_time_s"]
    assert 0.0 < m["touchdown_vertical_speed_m_s"] < 0.5 and m["landing_position_error_m"] < 0.05
    assert m["rotors_stopped"] and not m["crashed"]


@pytest.mark.parametrize("param, message", [
    ("height=-1", "takeoff_land: height must be > 0 m (the climb above the take-off point), got -1.0"),
    ("land_speed=0", "takeoff_land: land_speed must be > 0 m/s, got 0.0"),
    ("spinup_time=0", "takeoff_land: spinup_time must be > 0 s, got 0.0"),
    ("idle_time=-0.5", "takeoff_land: idle_time must be >= 0 s, got -0.5"),
])
def test_bad_takeoff_land_parameters_are_one_line_errors(capsys, param, message):
    assert main(["x4", "--scenario", "takeoff_land", "--param", param, "--no-record"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [f"error: {message}"]


def test_a_sweep_refuses_a_ground_scenario(tmp_path, capsys):
    from mjrotor.cli.sweep import main as sweep_main

    spec = tmp_path / "s.yaml"
    spec.write_text("name: t\nairframes: [x4]\nscenarios: [takeoff_land]\n")
    assert sweep_main([str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"error: {spec}:3: scenarios[0]: scenario 'takeoff_land' starts on the ground: a sweep flies it "
                   "in a scene only (scene: room, field or an MJCF file with a floor), or fly it with mjrotor run "
                   "AIRFRAME --scenario takeoff_land (docs/world.md)")


def test_a_ground_scenario_in_an_empty_world_is_refused(capsys):
    assert main(["x4", "--vehicles", "2", "--scenario", "takeoff_land", "--no-record"]) == 2
    assert capsys.readouterr().err.strip() == (
        "error: scenario 'takeoff_land' starts on the ground, and an empty world has none: give a scene with a "
        "floor (--scene room, --scene field or an MJCF file)")


def test_a_flight_cut_before_the_landing_says_why_its_landing_metrics_are_null(capsys):
    argv = ["x4", "--scenario", "takeoff_land", "--duration", "1.5", "--dt", "0.002", "--no-record",
            "--no-crosscheck", "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["metrics"]["touchdown_vertical_speed_m_s"] is None and data["metrics"]["rotors_stopped"] is False
    assert data["null_reasons"]["metrics.touchdown_vertical_speed_m_s"] == (
        "the vehicle did not touch down after its lift-off before the end of the flight")


def test_in_a_batch_the_vehicle_on_the_ground_is_left_out_and_the_one_in_the_air_compared():
    from mjrotor.physics.crosscheck import StreamingCrossCheck
    from mjrotor.physics.engine import BatchSimulator

    af = mjrotor.load_airframe("x4")
    sim = BatchSimulator([af, af], ground=0.0)
    w2 = hover_allocation(af).omega2
    init = VehicleState(np.array([[0.0, 0.0, standing_height(af)], [0.0, 0.0, 1.0]]), np.tile([1.0, 0, 0, 0], (2, 1)),
                        np.zeros((2, 3)), np.zeros((2, 3)), np.stack([np.zeros(4), w2]), 0.0)
    cmd = np.stack([np.zeros((500, 4)), np.tile(w2 * 1.01, (500, 1))])  # one resting, one climbing slowly
    check = StreamingCrossCheck(sim, init)
    sim.run(cmd, 0.5, init, observers=[check])
    cc = check.result()
    assert cc.contact_intervals == ((0.0, 0.5),) and cc.seconds == 0.0  # a vehicle touched throughout
    assert cc.n_samples == 500 and cc.max_position_error_m < 1e-12  # the one in the air, every step


def test_a_sweep_flies_takeoff_land_in_a_scene(tmp_path):
    """A sweep point in the room: the landing metrics from the world's events, the cross-check
    over the airborne intervals, exact there."""
    from mjrotor.sweep import expand, load_sweep
    from mjrotor.sweep.worker import Task, run_task

    spec = tmp_path / "s.yaml"
    params = ", ".join(f"{k}: {v}" for k, v in SHORT.items())
    spec.write_text(f"airframes: [x4]\nscenarios:\n  - {{name: takeoff_land, duration: {SHORT_S}, scene: room, "
                    f"params: {{{params}}}}}\n")
    (point,) = expand(load_sweep(spec))
    row = run_task(Task((point,), point.backend)).rows[0]
    assert row["status"] == "ok"
    assert 0.0 < row["metric.touchdown_vertical_speed_m_s"] < 0.5 and row["metric.landing_position_error_m"] < 0.05
    assert row["metric.rotors_stopped"] is True
    assert row["crosscheck.contact_s"] > 0 and row["crosscheck.max_position_error_m"] < 1e-9
