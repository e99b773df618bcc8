"""Divergence checks of a flight, written once for every engine.

A run stops with :class:`~mjrotor.errors.SimulationError` at the first recorded state that is
non-finite, leaves the bounding box, or at a MuJoCo warning of a bad state; the message names
the vehicle (in a batch), the time and the last good state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..util.errors import InputError, SimulationError
from ..util.rotations import quat_to_euler


@dataclass(frozen=True)
class Bounds:
    """The box a run must stay in; leaving it stops the run."""

    position_m: float = 1.0e4
    speed_m_s: float = 1.0e3
    rate_rad_s: float = 1.0e4


MAX_STEPS = 100_000_000  # physics steps one run may take (27.8 h of flight at 1 kHz; days of wall time)


def steps_for(duration: float, dt: float) -> int:
    """The number of physics steps of ``duration`` seconds (a positive whole number, at most
    :data:`MAX_STEPS`: a longer run is refused before anything is allocated)."""
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration!r}")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError(f"timestep must be a positive number of seconds, got {dt!r}")
    steps = duration / dt
    if not steps < MAX_STEPS + 0.5:
        raise InputError(
            f"a flight of {duration:g} s at a timestep of {dt:g} s is {steps:.3g} physics steps, more than the "
            f"{MAX_STEPS:.0e} one run may take; shorten the duration or lengthen the timestep"
        )
    n = int(round(steps))
    if n < 1:
        raise InputError(f"duration {duration} s is shorter than one step ({dt} s)")
    return n


def steps_per_tick(period: float, dt: float) -> int:
    """Physics steps per control period; the period must be a whole number of steps."""
    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        raise InputError(f"control period must be a positive number of seconds, got {period!r}")
    k = int(round(period / dt))
    if k < 1 or abs(k * dt - period) > 1e-9 * max(period, 1.0):
        raise InputError(f"control period {period} s must be a whole number of physics steps ({dt} s)")
    return k


def first_bad(
    time: np.ndarray, position: np.ndarray, quaternion: np.ndarray, velocity: np.ndarray, omega: np.ndarray,
    bounds: Bounds,
) -> tuple[int, int, str] | None:
    """(vehicle, sample, why) of the first bad sample of arrays (B, T, ...), or None."""
    finite = (
        np.isfinite(position).all(-1) & np.isfinite(quaternion).all(-1)
        & np.isfinite(velocity).all(-1) & np.isfinite(omega).all(-1)
    )
    with np.errstate(invalid="ignore", over="ignore"):
        outside = (
            (np.abs(position).max(-1) > bounds.position_m)
            | (np.linalg.norm(velocity, axis=-1) > bounds.speed_m_s)
            | (np.linalg.norm(omega, axis=-1) > bounds.rate_rad_s)
        )
    bad = ~finite | outside
    if not bad.any():
        return None
    # the earliest sample over all vehicles, then the lowest vehicle index
    t_index = int(np.argmax(bad.any(axis=0)))
    vehicle = int(np.argmax(bad[:, t_index]))
    why = (
        "the state became non-finite (NaN or inf)"
        if not finite[vehicle, t_index]
        else f"the vehicle left the bounding box ({bounds})"
    )
    return vehicle, t_index, why


def diverged(
    why: str,
    time_bad: float,
    last_good: dict,
    vehicle: int | None,
) -> SimulationError:
    """The error of a run that diverged, with the last good state."""
    who = f"vehicle {vehicle}: " if vehicle is not None else ""
    r6 = lambda key, digits=6: np.round(last_good[key], digits).tolist()  # noqa: E731
    return SimulationError(
        f"simulation diverged at t = {time_bad:.6g} s: {who}{why}; last good state at t = {last_good['time']:.6g} s: "
        f"position {r6('position')} m, euler {r6('euler_deg', 3)} deg, "
        f"velocity {r6('velocity')} m/s, omega^B {r6('omega_body')} rad/s",
        time=time_bad,
        state=last_good,
    )


def describe_state(time: float, position, quaternion, velocity, omega) -> dict:
    return {
        "time": float(time),
        "position": np.asarray(position, dtype=float).tolist(),
        "euler_deg": np.degrees(quat_to_euler(np.asarray(quaternion, dtype=float))).tolist(),
        "velocity": np.asarray(velocity, dtype=float).tolist(),
        "omega_body": np.asarray(omega, dtype=float).tolist(),
    }
