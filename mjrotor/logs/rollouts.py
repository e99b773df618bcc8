"""Open-loop rollouts of a model along a logged flight, restarted from the logged state.

Every ``restart_every`` s of the log a rollout starts from the logged state (position, attitude,
velocity, body rates, rotor speeds) and flies the logged actuation for the longest horizon; the
restarts fly together, as one batch.

* Per-rotor actuation: full 6-DoF rollouts in MuJoCo (:class:`~mjrotor.physics.engine.BatchSimulator`).
  Logged rotor speeds drive the model directly: the replayed airframe's motor follows its
  command with a time constant of two physics steps (the shortest the engine integrates), and
  the command leads the logged speed by that lag (w_c = w + tau w_dot over each step), so the
  rotor speed flown is the logged one while the motors' reaction torque stays in the model.
  Logged commands go through the airframe's own motor model (w_c = u w_max), from the logged
  speeds where the log has them, else from the steady state of the first command.
* Thrust only: the translational dynamics with the logged attitude, xi_ddot = R f^B - g e3, f^B
  the model's specific force (:mod:`.predict`: thrust, rotor and body drag), integrated with
  classical RK4 at the log's own steps (the attitude is the log's, so it is not predicted).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..model.airframe import Airframe
from ..physics.engine import BatchSimulator
from ..types.state import VehicleState
from ..types.telemetry import FlightLog
from ..util.constants import GRAVITY
from ..util.errors import InputError
from ..util.rotations import quat_to_matrix
from .predict import Inputs, actuation_delay, inputs_of, probe_row, reference_b, wrenches
from .resample import hold, interpolate, interpolate_quaternions

MOTOR_LAG_STEPS = 2  # the replayed motor's time constant, physics steps (the engine's minimum: tau >= 2 dt)
GAP_FACTOR = 5.0  # a step this many times the log's median step is a gap: no rollout crosses one


@dataclass
class Rollouts:
    """B rollouts sampled every ``step`` s from their start (K + 1 samples each)."""

    start: np.ndarray  # (B,) log time each starts at
    step: float  # s between samples
    position: np.ndarray  # (B, K + 1, 3)
    quaternion: np.ndarray | None  # (B, K + 1, 4); None: the attitude is the log's (thrust only)
    valid: np.ndarray  # (B, K + 1) the sample lies within the log and no gap lies before it

    def at(self, horizon: float) -> int:
        k = int(round(horizon / self.step))
        if abs(k * self.step - horizon) > 1e-9 * max(1.0, horizon) or k >= self.position.shape[1]:
            raise InputError(f"horizon {horizon:g} s is not a multiple of the rollouts' {self.step:g} s samples")
        return k


def sample_step(horizons: list[float], dt: float, finest: float = 0.02) -> float:
    """The rollouts' sample step: a whole number of ``dt`` steps that divides every horizon, the
    largest not above ``finest`` s (one ``dt`` at least)."""
    counts = [int(round(h / dt)) for h in horizons]
    if any(c < 1 or abs(c * dt - h) > 1e-9 * max(1.0, h) for c, h in zip(counts, horizons, strict=True)):
        raise InputError(f"--horizons {', '.join(f'{h:g}' for h in horizons)}: each must be a whole number of "
                         f"{dt:g} s steps")
    g = int(np.gcd.reduce(counts))
    best = 1
    for d in range(1, g + 1):
        if g % d == 0 and d * dt <= finest + 1e-12:
            best = d
    return best * dt


def restart_times(log: FlightLog, every: float, horizon: float) -> np.ndarray:
    """Restart times every ``every`` s from the log's start, each with at least one step of log after it."""
    t0, t1 = float(log.time[0]), float(log.time[-1])
    n = int(np.floor((t1 - t0) / every + 1e-9)) + 1
    starts = t0 + every * np.arange(n)
    return starts[starts < t1 - 1e-9]


def _validity(log: FlightLog, starts: np.ndarray, sample_times: np.ndarray) -> np.ndarray:
    """(B, K + 1): sample k of rollout b lies within the log with no gap between its start and it."""
    t = log.time
    dt = np.diff(t)
    median = float(np.median(dt))
    gaps = t[:-1][dt > GAP_FACTOR * median]  # a gap starts after these times
    abs_t = starts[:, None] + sample_times[None, :]
    valid = abs_t <= t[-1] + 1e-9
    for g in gaps:
        valid &= ~((starts[:, None] <= g) & (abs_t > g))
    return valid


def state_at(log: FlightLog, times: np.ndarray, rotor_omega: np.ndarray) -> VehicleState:
    """The logged state at ``times`` (a batch), with the rotor speeds given (B, N)."""
    assert log.position is not None and log.quaternion is not None and log.velocity is not None
    wb = log.omega_body if log.omega_body is not None else np.zeros((log.n_samples, 3))
    return VehicleState(
        interpolate(log.time, log.position, times),
        interpolate_quaternions(log.time, log.quaternion, times),
        interpolate(log.time, log.velocity, times),
        interpolate(log.time, wb, times),
        rotor_omega**2,
        0.0,
    )


def replay_airframe(airframe: Airframe, timestep: float, omega_cap: float) -> Airframe:
    """The airframe whose motors follow their commands with a lag of MOTOR_LAG_STEPS physics
    steps (no idle speed, no slew limit, w_max raised to ``omega_cap`` so that no logged speed is
    clipped), its own motor model (w or w^2) and everything else as given."""
    tau = MOTOR_LAG_STEPS * timestep
    rotors = []
    for r in airframe.rotors:
        p = replace(r.propulsion, motor_time_constant=tau, motor_time_constant_up=None, motor_time_constant_down=None,
                    omega_min=0.0, slew_rate=0.0, omega_max=max(r.propulsion.omega_max, omega_cap))
        rotors.append(replace(r, propulsion=p))
    simulation = replace(airframe.simulation, timestep=timestep)
    return replace(airframe, rotors=tuple(rotors), simulation=simulation)


def _rotor_log(log: FlightLog, airframe: Airframe, actuation: str) -> np.ndarray:
    if actuation == "rotor_speed":
        assert log.rotor_speed is not None
        return log.rotor_speed
    assert log.rotor_command is not None
    return log.rotor_command * airframe.omega_max


def six_dof(log: FlightLog, airframe: Airframe, actuation: str, starts: np.ndarray, horizon: float, step: float,
            timestep: float | None = None, progress: Callable[[int, int], None] | None = None) -> Rollouts:
    """MuJoCo rollouts from the logged states at ``starts`` over ``horizon`` s, sampled every
    ``step`` s (see the module's docstring)."""
    if log.n_rotors != airframe.n_rotors:
        raise InputError(f"{log.source}: the log has {log.n_rotors} rotors, the airframe {airframe.name} "
                         f"{airframe.n_rotors}")
    dt = float(timestep or airframe.simulation.timestep)
    every = max(1, int(round(step / dt)))
    if abs(every * dt - step) > 1e-9:
        raise InputError(f"the rollouts' sample step {step:g} s is not a whole number of {dt:g} s physics steps")
    n_steps = int(round(horizon / dt))
    B, N = len(starts), airframe.n_rotors
    w_log = _rotor_log(log, airframe, actuation)
    s = starts[:, None] + dt * np.arange(n_steps + 1)[None, :]  # (B, n_steps + 1) step boundaries
    lead = actuation_delay(airframe)  # an actuation logged late is read that much ahead
    w_at = interpolate(log.time, w_log, s.ravel() + lead).reshape(B, n_steps + 1, N)
    if actuation == "rotor_speed":
        fly = replay_airframe(airframe, dt, 1.2 * float(np.max(w_log)) + 1.0)
        tau = MOTOR_LAG_STEPS * dt
        if fly.motor_model == "omega2":
            w2 = w_at**2
            cmd = 0.5 * (w2[:, 1:] + w2[:, :-1]) + tau * (w2[:, 1:] - w2[:, :-1]) / dt
        else:
            wc = 0.5 * (w_at[:, 1:] + w_at[:, :-1]) + tau * (w_at[:, 1:] - w_at[:, :-1]) / dt
            cmd = np.maximum(wc, 0.0) ** 2
        initial_w = w_at[:, 0]
    else:  # commands through the airframe's own motor model, held over each step
        fly = replace(airframe, simulation=replace(airframe.simulation, timestep=dt))
        assert log.rotor_command is not None
        u = hold(log.time, log.rotor_command, s[:, :-1].ravel() + lead).reshape(B, n_steps, N)
        cmd = (u * airframe.omega_max) ** 2
        if log.rotor_speed is not None:
            initial_w = interpolate(log.time, log.rotor_speed, starts)
        else:
            initial_w = u[:, 0] * airframe.omega_max
    sim = BatchSimulator(fly, B)
    initial = state_at(log, starts, np.asarray(initial_w, dtype=float))
    traj = sim.run(cmd, n_steps * dt, initial=initial, record_every=every, progress=progress)
    sample_times = step * np.arange(traj.position.shape[1])
    return Rollouts(starts, step, traj.position, traj.quaternion, _validity(log, starts, sample_times))


def _interp_rows(t: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Linear interpolation of rows (T, ...) at times ``at`` (B,)."""
    i = np.clip(np.searchsorted(t, at, side="right") - 1, 0, len(t) - 2)
    w = ((at - t[i]) / (t[i + 1] - t[i]))
    w = np.clip(w, 0.0, 1.0).reshape((-1,) + (1,) * (values.ndim - 1))
    return values[i] * (1.0 - w) + values[i + 1] * w


def translational(log: FlightLog, airframe: Airframe, starts: np.ndarray, horizon: float, step: float,
                  *, nominal: bool = False) -> Rollouts:
    """Rollouts of the translational dynamics with the logged attitude (thrust-only logs):
    RK4 over steps of ``step`` s; ``nominal``: the logged thrust along body z and nothing else."""
    assert log.position is not None and log.velocity is not None and log.quaternion is not None
    inputs = inputs_of(log, airframe, "thrust")
    row = probe_row(airframe)
    mass = airframe.mass
    delay = 0.0 if nominal else actuation_delay(airframe)
    t_log = log.time
    thrust = log.thrust
    assert thrust is not None
    q_log = log.quaternion
    wb_log = inputs.omega_body
    n = airframe.n_rotors
    b_ref = reference_b(airframe)

    def accel(t: np.ndarray, v: np.ndarray) -> np.ndarray:
        q = _interp_rows(t_log, q_log, t)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        R = quat_to_matrix(q)
        T = np.interp(t + delay, t_log, thrust)
        if nominal:
            f = np.zeros((len(t), 3))
            f[:, 2] = T / mass
        else:
            w = np.repeat(np.sqrt(np.clip(T, 0.0, None) / (n * b_ref))[:, None], n, axis=1)
            vb = np.einsum("bji,bj->bi", R, v)
            sample = Inputs(t, R, v, vb, _interp_rows(t_log, wb_log, t), w, np.zeros_like(w))
            f = wrenches(row, sample)[0][:, :3] / mass
        a = np.einsum("bij,bj->bi", R, f)
        a[:, 2] -= GRAVITY
        return a

    K = int(round(horizon / step))
    B = len(starts)
    p = interpolate(t_log, log.position, starts)
    v = interpolate(t_log, log.velocity, starts)
    out = np.zeros((B, K + 1, 3))
    out[:, 0] = p
    t = starts.astype(float).copy()
    h = step
    for k in range(K):
        a1 = accel(t, v)
        v2 = v + 0.5 * h * a1
        a2 = accel(t + 0.5 * h, v2)
        v3 = v + 0.5 * h * a2
        a3 = accel(t + 0.5 * h, v3)
        v4 = v + h * a3
        a4 = accel(t + h, v4)
        p = p + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
        v = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        t = t + h
        out[:, k + 1] = p
    sample_times = step * np.arange(K + 1)
    return Rollouts(starts, step, out, None, _validity(log, starts, sample_times))
