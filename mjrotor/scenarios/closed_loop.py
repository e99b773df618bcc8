"""Closed-loop scenarios, registered with :func:`.registry.register` on import.

Every one flies :class:`~mjrotor.control.position_cascade.CascadeController` at ``rate`` Hz (500 by
default) on the airframe's physics step (1 kHz RK4 in the shipped files):

* ``hover_hold`` - hold a hover under a 1 - cos gust of ``gust_force`` N (peak) lasting ``gust_duration`` s
  (``gust_profile=pulse``: a square pulse of that force instead);
* ``step_xyz`` - the setpoint jumps by (dx, dy, dz) = (1, 1, 1) m; per-axis step metrics;
* ``step_yaw`` - the yaw setpoint jumps by ``yaw_deg`` (the open-loop yaw torque step is
  ``torque_step_yaw`` in :mod:`.open_loop`);
* ``figure8`` - a figure-eight (lemniscate) at ``size`` m and ``period`` s per lap, ramped in and out;
* ``motor_failure`` - rotor ``rotor`` (default: the highest-numbered) fails at ``fail_time``;
* ``mission`` - take-off, a figure-eight, descent to a landing-height hover (the closed-loop
  default; free flight: it starts in a hover at z = 0, the paper's world);
* ``mission_land`` - the mission from the ground with the rotors stopped, then a landing at the
  take-off point and disarm (a world with the ground; :mod:`mjrotor.control.takeoff`);
* ``takeoff_land`` - at rest on the ground, rotors stopped: spin up, lift off, climb to ``height``,
  hover ``hover_time``, descend, touch down, disarm (:mod:`mjrotor.control.takeoff`);
* ``track`` - any reference: ``reference=FILE.yaml``, ``waypoints="x,y,z;..."`` or ``setpoint="x,y,z"``.
"""

from __future__ import annotations

import math

import numpy as np

from ..control.allocator import Allocator
from ..control.failure import RotorFailure
from ..control.metrics import step_response, tilt_deg, tilt_of, tracking
from ..control.position_cascade import CascadeController
from ..control.reference import Chain, FigureEight, Hold, Reference, Steps, Waypoint, Waypoints, end_point
from ..control.refspec import load_reference, setpoint_from_text, waypoints_from_text
from ..control.takeoff import GroundPhases, rotors_stopped
from ..model.airframe import Airframe
from ..model.collision import standing_height
from ..performance.demand import rotor_metrics
from ..physics.disturbance import Disturbance
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from ..util.errors import InputError
from .everystep import Reduction, Samples
from .registry import Scenario, ScenarioSetup, hover_start, register


def _period(p: dict) -> float:
    rate = p["rate"]
    if not (math.isfinite(rate) and rate > 0):
        raise InputError(f"rate must be a positive control rate in Hz, got {rate!r}")
    return 1.0 / rate


def _before_end(name: str, key: str, t: float, duration: float) -> None:
    if not 0.0 <= t < duration:
        raise InputError(f"{name}: {key} = {t:g} s must lie within the flight (0 to {duration:g} s); "
                         "lengthen --duration or move the event")


def _controller(af: Airframe, ref: Reference, p: dict) -> CascadeController:
    return CascadeController(af, ref, period=_period(p))


def _setup(af: Airframe, ref: Reference, p: dict, start=None, policy=None, **info) -> ScenarioSetup:
    ctrl = _controller(af, ref, p)
    initial = start or hover_start(af, p["height"])
    info.update(reference=ref, controller=ctrl, gains=ctrl.gains.describe())
    return ScenarioSetup(initial, policy(ctrl) if policy else ctrl, info.pop("disturbance", None), info)


def _common(traj: Trajectory, af: Airframe | None = None) -> dict:
    """The tilt, and what the flight asked of the airframe's rotors (mjrotor.performance.demand)."""
    out: dict = {"max_tilt_deg": float(tilt_deg(traj).max())}
    if af is not None:
        out.update(rotor_metrics(af, traj))
    return out


# -- hover_hold ----------------------------------------------------------------------------------
def _hover_hold(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    if p["gust_profile"] not in ("gust", "pulse"):
        raise InputError(f"hover_hold: gust_profile must be gust (1 - cos) or pulse, got {p['gust_profile']!r}")
    gust = Disturbance(
        force=np.array([p["gust_force"] * math.cos(math.radians(p["gust_heading_deg"])),
                        p["gust_force"] * math.sin(math.radians(p["gust_heading_deg"])), 0.0]),
        profile=p["gust_profile"], start=p["gust_start"], duration=p["gust_duration"],
    )
    return _setup(af, Hold((0.0, 0.0, p["height"])), p, disturbance=gust)


def _tracking_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    return {**tracking(traj, setup.info["reference"]), **_common(traj, af)}


def _tracking_every_step(af: Airframe, setup: ScenarioSetup, p: dict) -> dict[str, Reduction]:
    """:func:`_tracking_metrics`' reductions, over every step of a thinned flight."""
    ref = setup.info["reference"]

    def error(s: Samples) -> np.ndarray:
        pos_ref, _ = ref.sample(s.time)
        return np.linalg.norm(s.position - pos_ref, axis=1)

    return {
        "max_position_error_m": ("max", error),
        "rmse_position_m": ("rms", error),
        "max_tilt_deg": ("max", lambda s: tilt_of(s.quaternion)),
    }


def _figure8_every_step(af: Airframe, setup: ScenarioSetup, p: dict) -> dict[str, Reduction]:
    speed: Reduction = ("max", lambda s: np.linalg.norm(s.velocity, axis=1))
    return {**_tracking_every_step(af, setup, p), "max_speed_m_s": speed}


# -- steps ---------------------------------------------------------------------------------------
def _step_xyz(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    h, t = p["height"], p["step_time"]
    _before_end("step_xyz", "step_time", t, duration)
    if p["dx"] == p["dy"] == p["dz"] == 0:
        raise InputError("step_xyz: dx, dy and dz are all 0; nothing to step")
    target = (p["dx"], p["dy"], h + p["dz"])
    ref = Steps([(0.0, (0.0, 0.0, h), 0.0), (t, target, 0.0)])
    return _setup(af, ref, p, start_point=(0.0, 0.0, h), target=target)


def _step_xyz_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    start, target = setup.info["start_point"], setup.info["target"]
    out: dict = {}
    axes = [i for i in range(3) if target[i] != start[i]]
    for i in axes:
        r = step_response(traj.time, traj.position[:, i], p["step_time"], start[i], target[i])
        for key, value in r.items():
            out[f"{key}_{'xyz'[i]}"] = value
    for key in ("overshoot_pct", "rise_time_s", "settling_time_s"):
        out[key] = max(out[f"{key}_{'xyz'[i]}"] for i in axes)  # the worst axis (nan if one never settled)
    out["final_position_error_m"] = float(np.linalg.norm(traj.position[-1] - np.array(target)))
    return {**out, **_common(traj, af)}


def _step_yaw(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    h, t = p["height"], p["step_time"]
    _before_end("step_yaw", "step_time", t, duration)
    yaw = math.radians(p["yaw_deg"])
    if yaw == 0 or abs(p["yaw_deg"]) >= 180:
        raise InputError(f"step_yaw: yaw_deg must be non-zero and within (-180, 180), got {p['yaw_deg']}")
    ref = Steps([(0.0, (0.0, 0.0, h), 0.0), (t, (0.0, 0.0, h), yaw)])
    return _setup(af, ref, p, target_yaw=yaw)


def _step_yaw_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    yaw = np.unwrap(traj.euler[:, 2])
    out = step_response(traj.time, yaw, p["step_time"], 0.0, setup.info["target_yaw"])
    out["max_position_error_m"] = tracking(traj, setup.info["reference"])["max_position_error_m"]
    return {**out, **_common(traj, af)}


# -- figure8 -------------------------------------------------------------------------------------
def _figure(p: dict, center) -> FigureEight:
    return FigureEight(center, size=p["size"], period=p["period"], laps=p["laps"], ramp=p["ramp"])


def _figure8(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    return _setup(af, _figure(p, (0.0, 0.0, p["height"])), p)


def _figure8_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    out = _tracking_metrics(af, traj, setup, p)
    out["max_speed_m_s"] = float(np.linalg.norm(traj.velocity, axis=1).max())
    return out


# -- motor_failure -------------------------------------------------------------------------------
def _motor_failure(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    k = int(p["rotor"]) or af.n_rotors
    if not 1 <= k <= af.n_rotors:
        raise InputError(f"motor_failure: rotor must be 1..{af.n_rotors} for {af.name} (0: the last), got {p['rotor']}")
    # say so plainly before flying when the rotors left cannot control the vehicle (raises ControlError)
    Allocator.for_airframe(af).fail(k - 1)
    if p["detect_delay"] < 0:
        raise InputError("motor_failure: detect_delay must be >= 0 s")
    _before_end("motor_failure", "fail_time", p["fail_time"], duration)
    ref = Hold((0.0, 0.0, p["height"]))
    return _setup(
        af, ref, p, policy=lambda c: RotorFailure(c, k - 1, p["fail_time"], p["detect_delay"]), failed_rotor=k
    )


def _motor_failure_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    after = tracking(traj, setup.info["reference"], since=p["fail_time"])
    i0 = int(np.searchsorted(traj.time, p["fail_time"] - 1e-12))
    yaw = np.unwrap(traj.euler[:, 2])
    return {
        "failed_rotor": setup.info["failed_rotor"],
        **after,
        "yaw_drift_deg": float(np.degrees(np.max(np.abs(yaw[i0:] - yaw[i0])))),
        "final_speed_m_s": float(np.linalg.norm(traj.velocity[-1])),
        **_common(traj, af),
    }


# -- mission (the closed-loop default) -----------------------------------------------------------
def mission_reference(p: dict, ground: float = 0.0, land: bool = False) -> Reference:
    """Take-off from ``ground`` to ``height``, a figure-eight there, descent to ``land_height``
    (``land``: the landing follows, so the descent ends there without a hold)."""
    h, low = p["height"], p["land_height"]
    up = Waypoints((0.0, 0.0, ground), [Waypoint((0.0, 0.0, h), duration=p["climb_time"], hold=0.5)])
    fig = _figure(p, (0.0, 0.0, h))
    down = Waypoints((0.0, 0.0, h), [Waypoint((0.0, 0.0, low), duration=p["climb_time"])])
    return Chain([up, fig, down] if land else [up, fig, down, Hold((0.0, 0.0, low))])


def on_the_ground(af: Airframe) -> VehicleState:
    """At rest standing on the landing gear at the origin, rotors stopped."""
    return VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, standing_height(af)))


def _require(name: str, p: dict, key: str, positive: bool, unit: str) -> None:
    """InputError unless parameter ``key`` is > 0 (``positive``) or >= 0."""
    value = p[key]
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and (
        value > 0 if positive else value >= 0)
    if not ok:
        raise InputError(f"{name}: {key} must be {'> 0' if positive else '>= 0'} {unit}, got {value!r}")


def _ground_setup(af: Airframe, flight: Reference, p: dict, name: str, **info) -> ScenarioSetup:
    _require(name, p, "idle_time", False, "s")
    _require(name, p, "spinup_time", True, "s")
    _require(name, p, "land_speed", True, "m/s")
    start = on_the_ground(af)
    ctrl = _controller(af, flight, p)
    phases = GroundPhases(ctrl, flight, start, idle_time=p["idle_time"], spinup_time=p["spinup_time"],
                          land_speed=p["land_speed"])
    info.update(reference=phases.reference, controller=ctrl, gains=ctrl.gains.describe(), phases=phases,
                needs_ground=True, home=start.position.copy())
    return ScenarioSetup(start, phases, None, info)


def _mission(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    """Free flight: from a hover at z = 0 to a hover at ``land_height`` (the paper's world, exact
    cross-check)."""
    return _setup(af, mission_reference(p), p, start=hover_start(af, 0.0))


def _mission_land(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    """The mission from the ground, rotors stopped, and a landing after its descent."""
    return _ground_setup(af, mission_reference(p, standing_height(af), land=True), p, "mission_land")


def _mission_land_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    return {**_tracking_metrics(af, traj, setup, p), **_landing_metrics(af, traj, setup)}


# -- takeoff_land --------------------------------------------------------------------------------
def _takeoff_land(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    z0 = standing_height(af)
    _require("takeoff_land", p, "height", True, "m (the climb above the take-off point)")
    _require("takeoff_land", p, "climb_time", True, "s")
    _require("takeoff_land", p, "hover_time", False, "s")
    flight = Waypoints((0.0, 0.0, z0), [Waypoint((0.0, 0.0, z0 + p["height"]), duration=p["climb_time"],
                                                 hold=p["hover_time"])])
    return _ground_setup(af, flight, p, "takeoff_land")


LIFTOFF_RISE_M = 1e-4  # m: a world's lift-off, the COG this far above its start (at rest it stands within ~0.01 mm)


def _risen(traj: Trajectory, z0: float) -> float | None:
    above = np.flatnonzero(traj.position[:, 2] > z0 + LIFTOFF_RISE_M)
    return float(traj.time[above[0]]) if above.size else None


def _landing_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup) -> dict:
    """Lift-off time, touch-down vertical speed, landing position error, the phases' times.

    From the contact events: the lift-off event, the last touch-down after it. In a world (a
    scene), whose events are collisions, the lift-off is the first sample with the COG
    :data:`LIFTOFF_RISE_M` above its start and the touch-down the first collision after it."""
    events = setup.info.get("contact_events", [])
    phases: GroundPhases = setup.info["phases"]
    lift = next((e for e in events if e.kind == "liftoff"), None)
    lift_s = lift.time_s if lift is not None else _risen(traj, float(setup.info["home"][2]))
    after = [e for e in events if e.kind == "touchdown" and (lift_s is None or e.time_s > lift_s)]
    if lift is None and not after and lift_s is not None:  # a world's collision events
        after = [e for e in events if e.kind == "collision" and e.time_s > lift_s][:1]
    land = after[-1] if after else None
    crash = next((e for e in events if e.kind == "crash"), None)
    home = setup.info["home"]
    return {
        "liftoff_time_s": float(lift_s) if lift_s is not None else math.nan,
        "touchdown_time_s": float(land.time_s) if land else math.nan,
        "touchdown_vertical_speed_m_s": float(-land.vertical_speed_m_s) if land else math.nan,
        "landing_position_error_m": float(np.linalg.norm(traj.position[-1, :2] - home[:2])) if land else math.nan,
        "landed_detected_s": math.nan if phases.landed_at is None else float(phases.landed_at),
        "rotors_stopped": rotors_stopped(traj.omega[-1] ** 2),
        "final_max_rotor_speed_rad_s": float(np.abs(traj.omega[-1]).max()),
        "crashed": crash is not None,
    }


def _takeoff_land_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    return {**_landing_metrics(af, traj, setup), **_common(traj, af)}


# -- track: any reference ------------------------------------------------------------------------
def _track(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    start = (0.0, 0.0, p["height"])
    given = [k for k in ("reference", "waypoints", "setpoint") if p[k]]
    if len(given) != 1:
        raise InputError("track: give exactly one of reference=FILE.yaml, waypoints='x,y,z;...' or setpoint='x,y,z'")
    if p["reference"]:
        ref = load_reference(p["reference"], start)
    elif p["waypoints"]:
        ref = waypoints_from_text(p["waypoints"], start, speed=p["speed"], hold=p["hold"])
    else:
        ref = setpoint_from_text(p["setpoint"])
    return _setup(af, ref, p, end=end_point(ref))


BASE = {"height": 1.0, "rate": 500.0}
GROUND = {"idle_time": 0.5, "spinup_time": 0.5, "land_speed": 0.3}  # mjrotor.control.takeoff.GroundPhases

register(Scenario(
    "hover_hold", "closed loop: hold a hover under a 1 N, 0.5 s (1 - cos) gust", 2.5, _hover_hold,
    {**BASE, "gust_force": 1.0, "gust_heading_deg": 0.0, "gust_start": 0.5, "gust_duration": 0.5,
     "gust_profile": "gust"},
    _tracking_metrics, closed_loop=True, every_step=_tracking_every_step,
))
register(Scenario(
    "step_xyz", "closed loop: setpoint step of (dx, dy, dz) = (1, 1, 1) m", 3.0, _step_xyz,
    {**BASE, "dx": 1.0, "dy": 1.0, "dz": 1.0, "step_time": 0.5}, _step_xyz_metrics, closed_loop=True,
))
register(Scenario(
    "step_yaw", "closed loop: yaw setpoint step", 3.0, _step_yaw,
    {**BASE, "yaw_deg": 90.0, "step_time": 0.5}, _step_yaw_metrics, closed_loop=True,
))
register(Scenario(
    "figure8", "closed loop: figure-eight tracking", 8.0, _figure8,
    {**BASE, "size": 1.0, "period": 5.0, "laps": 1.0, "ramp": 2.0}, _figure8_metrics, closed_loop=True,
    every_step=_figure8_every_step,
))
register(Scenario(
    "motor_failure", "closed loop: a rotor fails (default the highest-numbered) at fail_time", 5.0, _motor_failure,
    {**BASE, "rotor": 0, "fail_time": 2.0, "detect_delay": 0.05}, _motor_failure_metrics, closed_loop=True,
))
register(Scenario(
    "mission", "closed loop: take-off, figure-eight, descent to landing-height hover", 14.0, _mission,
    {**BASE, "height": 1.5, "land_height": 0.3, "climb_time": 2.5, "size": 1.0, "period": 5.0, "laps": 1.0,
     "ramp": 2.0},
    _tracking_metrics, closed_loop=True, every_step=_tracking_every_step,
))
register(Scenario(
    "mission_land", "closed loop: the mission from the ground, rotors stopped, with a landing and disarm", 16.0,
    _mission_land, {**BASE, **GROUND, "height": 1.5, "land_height": 0.3, "climb_time": 2.5, "size": 1.0,
                    "period": 5.0, "laps": 1.0, "ramp": 2.0},
    _mission_land_metrics, closed_loop=True, on_ground=True,
))
register(Scenario(
    "takeoff_land", "closed loop: at rest on the ground: spin up, lift off, hover, land, spin down", 10.0,
    _takeoff_land, {**BASE, **GROUND, "climb_time": 2.0, "hover_time": 2.0}, _takeoff_land_metrics,
    closed_loop=True, on_ground=True,
))
register(Scenario(
    "track", "closed loop: a reference from reference=FILE.yaml, waypoints='x,y,z;...' or setpoint='x,y,z'", 10.0,
    _track, {**BASE, "reference": "", "waypoints": "", "setpoint": "", "speed": 1.0, "hold": 0.0},
    _tracking_metrics, closed_loop=True, every_step=_tracking_every_step,
))


GUST_RESPONSE = {"gust_force": 1.0, "gust_duration": 0.5}  # hover_hold's defaults: 1 N, 0.5 s, 1 - cos


def gust_response(af: Airframe, **fly_options) -> dict:
    """The worst tracking error of ``af`` in hover under hover_hold's standard gust (1 N for 0.5 s,
    1 - cos): the figure that tells airframes apart where the controller's exact inversion of each
    airframe's model makes unsaturated tracking alike (the same force moves a lighter vehicle more)."""
    from .flight import fly

    r = fly(af, "hover_hold", with_crosscheck=False, battery=False, **fly_options)
    return {"max_position_error_m": r.metrics["max_position_error_m"], "max_tilt_deg": r.metrics["max_tilt_deg"],
            "gust": f"{GUST_RESPONSE['gust_force']:g} N for {GUST_RESPONSE['gust_duration']:g} s (1 - cos) along x, "
                    "in hover (scenario hover_hold)"}


def tracking_note(metrics: dict, model_name: str, air_acts: bool) -> str | None:
    """One line on why the tracking error is what it is (None for a flight without rotor metrics)."""
    if "time_saturated_s" not in metrics:
        return None
    sat = metrics["time_saturated_s"]
    if sat > 0:
        return (f"tracking: rotors saturated for {sat:.3g} s, so the allocator could not give the controller its "
                "demand there: this airframe's limits shaped the tracking error")
    why = ("the position error is the same on every airframe that does not saturate (to about 1e-4 of it: what "
           "is left is the motors' lag and the rotors' inertia)" if not air_acts else
           "the position error differs between airframes only through the drag the controller does not model")
    return ("tracking: no rotor saturated, and the controller inverts this airframe's own model (its gains come from "
            f"its mass, inertia and Gamma_B), so {why}; the rotor speed, power, margins and gust figures tell "
            "airframes apart")
