"""Open-loop scenarios, registered with :func:`.registry.register` on import.

Open-loop scenarios (the paper's "series of open loop simulations"):

* ``hover`` - the exact hover allocation Omega = Gamma^+ [0 0 m g 0 0 0] (eq. 20), held;
* ``climb_max`` - from hover, every rotor commanded to w_max (the paper's Fig. 7);
* ``step_roll``, ``step_pitch``, ``torque_step_yaw`` - from hover, a differential torque step through
  the allocator (thrust kept at m g) for ``step_duration``, then hover commands again;
* ``spin_up`` - yaw from rest under a constant allocated yaw torque;
* ``gust`` - hover commands under a 1 - cos gust of force;
* ``demo`` - hover, max-thrust climb, then roll, pitch and yaw doublets: the open-loop show flight.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import allocate, cas_matrix, control_authority
from ..physics.disturbance import Disturbance
from ..types.commands import HeldCommands
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from ..util.constants import GRAVITY
from ..util.errors import InputError
from .everystep import Reduction
from .registry import Scenario, ScenarioSetup, hover_omega2, hover_start, register

COMMAND_PERIOD = 0.002  # s: open-loop profiles are sampled at 500 Hz


# ---------------------------------------------------------------------------------------------
# helpers


def torque_command(airframe: Airframe, axis: int, fraction: float) -> np.ndarray:
    """Omega for thrust m g plus ``fraction`` of the hover-feasible torque about body axis 0/1/2."""
    gamma = cas_matrix(airframe)
    u = np.array([0.0, 0.0, airframe.weight, 0.0, 0.0, 0.0])
    hover = hover_omega2(airframe)
    # the torque that keeps every rotor within [0, w_max^2] around hover, along this axis
    unit = np.zeros(6)
    unit[3 + axis] = 1.0
    direction = allocate(gamma, unit).omega2
    limits = []
    for h, dlt, top in zip(hover, direction, airframe.omega_max**2, strict=True):
        if dlt > 0:
            limits.append((top - h) / dlt)
        elif dlt < 0:
            limits.append(h / -dlt)
    feasible = min(limits) if limits else 0.0
    u[3 + axis] = fraction * feasible
    return np.clip(allocate(gamma, u).omega2, 0.0, airframe.omega_max**2)


def _segments(pieces: list[tuple[float, np.ndarray]]) -> HeldCommands:
    return HeldCommands.segments(pieces, COMMAND_PERIOD)


def _sample_at(traj: Trajectory, t: float) -> int:
    return int(np.argmin(np.abs(traj.time - t)))


def _endpoints(af: Airframe, setup: ScenarioSetup, p: dict) -> dict[str, Reduction]:
    """No reductions: the metrics use only the first and the last samples (always kept)."""
    return {}


# ---------------------------------------------------------------------------------------------
# open-loop scenarios


def _hover(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    return ScenarioSetup(hover_start(af, p["height"]), HeldCommands.constant(hover_omega2(af), duration))


def _hover_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    drift = np.linalg.norm(traj.position - traj.position[0], axis=1)
    return {"max_drift_m": float(drift.max()), "hover_omega_rad_s": float(np.sqrt(hover_omega2(af)).mean())}


def _hover_every_step(af: Airframe, setup: ScenarioSetup, p: dict) -> dict[str, Reduction]:
    p0 = np.asarray(setup.initial.position, dtype=float)
    return {"max_drift_m": ("max", lambda s: np.linalg.norm(s.position - p0, axis=1))}


def _climb(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    return ScenarioSetup(hover_start(af, p["height"]), HeldCommands.constant(af.omega_max**2, duration))


def climb_prediction(af: Airframe, t: np.ndarray) -> np.ndarray:
    """z - z0 of the max-thrust climb from hover: 1/2 (F_max/m - g) t^2 without motor lag, and the
    exact solution under a first-order lag of w^2 (the paper's motor) or of w (mjrotor's default),
    with the spin-up time constant tau (one for all rotors).

    Lag of w^2: a(t) = (F_max/m - g)(1 - e^(-t/tau)). Lag of w: w_i(t) = W_i + D_i e^(-t/tau) with
    W_i = w_max, D_i = w_hover,i - w_max, so the thrust holds e^(-t/tau) and e^(-2t/tau) terms, each
    integrated twice: G(tau) = int_0^t int_0^s e^(-u/tau) du ds = tau t + tau^2 (e^(-t/tau) - 1)."""
    t = np.asarray(t, dtype=float)
    gz = cas_matrix(af)[2]  # b_i a_i,z: the vertical thrust per w_i^2
    f_max = float(gz @ af.omega_max**2)
    a = f_max / af.mass - GRAVITY
    taus = np.unique([r.propulsion.tau_up for r in af.rotors])
    if len(taus) != 1:
        raise InputError("climb prediction needs one motor time constant for all rotors")
    tau = float(taus[0])
    if tau == 0:
        return 0.5 * a * t**2
    if af.motor_model == "omega2":
        return a * (0.5 * t**2 - tau * t + tau**2 * -np.expm1(-t / tau))

    def G(tc: float) -> np.ndarray:
        return tc * t + tc**2 * np.expm1(-t / tc)

    W = af.omega_max
    D = np.sqrt(hover_omega2(af)) - W
    z = np.zeros_like(t)
    for g, w, dw in zip(gz, W, D, strict=True):
        z += g * (0.5 * w * w * t**2 + 2.0 * w * dw * G(tau) + dw * dw * G(0.5 * tau))
    return z / af.mass - 0.5 * GRAVITY * t**2


def _climb_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    t = traj.time - traj.time[0]
    dz = traj.position[:, 2] - traj.position[0, 2]
    f_max = float(cas_matrix(af)[2] @ af.omega_max**2)
    return {
        "max_vertical_accel_m_s2": f_max / af.mass - GRAVITY,
        "climb_height_m": float(dz[-1]),
        "predicted_climb_height_m": float(climb_prediction(af, t[-1:])[0]),
        "final_vertical_speed_m_s": float(traj.velocity[-1, 2]),
    }


def _step(axis: int) -> Callable[[Airframe, dict, float], ScenarioSetup]:
    def build(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
        hover = hover_omega2(af)
        step = torque_command(af, axis, p["fraction"])
        t0, dt_step = p["step_time"], p["step_duration"]
        rest = max(duration - t0 - dt_step, COMMAND_PERIOD)
        return ScenarioSetup(
            hover_start(af, p["height"]),
            _segments([(t0, hover), (dt_step, step), (rest, hover)]),
            info={"step_omega2": step, "axis": axis},
        )

    return build


def _step_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    axis = setup.info["axis"]
    torque = float((cas_matrix(af) @ setup.info["step_omega2"])[3 + axis])
    i0, i1 = (
        _sample_at(traj, traj.time[0] + p["step_time"]),
        _sample_at(traj, traj.time[0] + p["step_time"] + p["step_duration"]),
    )
    rate_change = float(traj.omega_body[i1, axis] - traj.omega_body[i0, axis])
    return {
        "step_torque_nm": torque,
        "predicted_angular_accel_rad_s2": torque / float(af.inertia[axis, axis]),
        "measured_mean_angular_accel_rad_s2": rate_change / max(p["step_duration"], 1e-12),
        "final_euler_deg": np.degrees(traj.euler[-1]).tolist(),
    }


def _spin_up(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    cmd = torque_command(af, 2, p["fraction"])
    start = VehicleState.at_rest(af.n_rotors, position=(0.0, 0.0, p["height"]), rotor_omega2=cmd)
    return ScenarioSetup(start, HeldCommands.constant(cmd, duration), info={"step_omega2": cmd})


def _spin_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    tau = float((cas_matrix(af) @ setup.info["step_omega2"])[5])
    t = traj.time[-1] - traj.time[0]
    return {
        "yaw_torque_nm": tau,
        "predicted_yaw_accel_rad_s2": tau / float(af.inertia[2, 2]),
        "measured_yaw_accel_rad_s2": float((traj.omega_body[-1, 2] - traj.omega_body[0, 2]) / t),
        "final_yaw_rate_rad_s": float(traj.omega_body[-1, 2]),
    }


def _gust(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    dist = Disturbance(
        force=np.array([p["force_x"], p["force_y"], 0.0]), profile="gust", start=p["start"], duration=p["gust_duration"]
    )
    return ScenarioSetup(hover_start(af, p["height"]), HeldCommands.constant(hover_omega2(af), duration), dist)


def _gust_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    disp = np.linalg.norm(traj.position[:, :2] - traj.position[0, :2], axis=1)
    # open loop: the gust's impulse over the mass is the drift velocity it leaves
    impulse = 0.5 * p["gust_duration"] * np.hypot(p["force_x"], p["force_y"])
    return {
        "max_horizontal_displacement_m": float(disp.max()),
        "predicted_drift_speed_m_s": impulse / af.mass,
        "final_horizontal_speed_m_s": float(np.linalg.norm(traj.velocity[-1, :2])),
    }


def _gust_every_step(af: Airframe, setup: ScenarioSetup, p: dict) -> dict[str, Reduction]:
    p0 = np.asarray(setup.initial.position, dtype=float)
    return {"max_horizontal_displacement_m": ("max", lambda s: np.linalg.norm(s.position[:, :2] - p0[:2], axis=1))}


def _demo(af: Airframe, p: dict, duration: float) -> ScenarioSetup:
    hover = hover_omega2(af)
    climb = af.omega_max**2
    f = p["fraction"]
    d = p["doublet"]
    # climb, then brake at reduced thrust until the climb speed is (about) cancelled
    f_max = float(cas_matrix(af)[2] @ climb)
    if f_max <= af.weight:
        raise InputError(f"demo: {af.name} cannot climb (max thrust {f_max:.3f} N <= weight {af.weight:.3f} N)")
    for key in ("climb_duration", "doublet"):
        if p[key] <= 0:
            raise InputError(f"demo: {key} must be positive, got {p[key]}")
    climb_speed = (f_max / af.mass - GRAVITY) * p["climb_duration"]
    brake_fraction = 0.3
    brake_time = climb_speed / ((1.0 - brake_fraction) * GRAVITY)
    pieces = [(1.0, hover), (p["climb_duration"], climb), (brake_time, brake_fraction * hover), (1.0, hover)]
    for axis in (0, 1, 2):
        pieces += [(d, torque_command(af, axis, f)), (d, torque_command(af, axis, -f)), (0.5, hover)]
    used = sum(x for x, _ in pieces)
    if duration > used:
        pieces.append((duration - used, hover))
    return ScenarioSetup(hover_start(af, p["height"]), _segments(pieces), info={"pieces": len(pieces)})


def _demo_metrics(af: Airframe, traj: Trajectory, setup: ScenarioSetup, p: dict) -> dict:
    return {
        "max_height_m": float(traj.position[:, 2].max()),
        "max_tilt_deg": float(np.degrees(np.max(np.abs(traj.euler[:, :2])))),
        "max_vertical_accel_m_s2": float(control_authority(af).max_thrust_n / af.mass - GRAVITY),
    }


def _demo_every_step(af: Airframe, setup: ScenarioSetup, p: dict) -> dict[str, Reduction]:
    return {
        "max_height_m": ("max", lambda s: s.position[:, 2]),
        "max_tilt_deg": ("max", lambda s: np.degrees(np.max(np.abs(s.euler[:, :2]), axis=1))),
    }


register(Scenario("hover", "exact hover allocation, held", 10.0, _hover, {"height": 1.0}, _hover_metrics,
                  every_step=_hover_every_step))
register(
    Scenario(
        "climb_max", "every rotor at w_max from hover (paper Fig. 7)", 1.0, _climb, {"height": 1.0}, _climb_metrics,
        every_step=_endpoints,
    )
)
for _axis, _name in enumerate(("roll", "pitch", "yaw")):
    register(
        Scenario(
            # the closed-loop yaw setpoint step of mjrotor.control is "step_yaw"
            "torque_step_yaw" if _name == "yaw" else f"step_{_name}",
            f"open-loop {_name} torque step through the allocator",
            1.5,
            _step(_axis),
            {"height": 1.0, "fraction": 0.1, "step_time": 0.5, "step_duration": 0.05},
            _step_metrics,
        )
    )
register(
    Scenario(
        "spin_up",
        "yaw from rest under a constant allocated yaw torque",
        2.0,
        _spin_up,
        {"height": 1.0, "fraction": 0.5},
        _spin_metrics,
        every_step=_endpoints,
    )
)
register(
    Scenario(
        "gust",
        "hover commands under a 1 - cos gust of force",
        2.0,
        _gust,
        {"height": 1.0, "force_x": 1.0, "force_y": 0.0, "start": 0.5, "gust_duration": 0.5},
        _gust_metrics,
        every_step=_gust_every_step,
    )
)
register(
    Scenario(
        "demo",
        "open-loop show flight: hover, max-thrust climb, roll/pitch/yaw doublets",
        8.0,
        _demo,
        {"height": 1.0, "fraction": 0.15, "doublet": 0.08, "climb_duration": 0.4},
        _demo_metrics,
        every_step=_demo_every_step,
    )
)
