"""Events of a flight for the recording's text log: the moments worth finding on the timeline.

From the trajectory (:func:`flight_events`): the start, each open-loop command segment, rotors
saturating (commanded to ω_max or to zero) as episodes with their length, the highest point, the
largest tilt, the end. From the scenario (:func:`reference_events`, :func:`failure_events`): the
phases of the controller's reference (climb, hold, figure-eight ...) and rotor failures with
their detection. A closed loop changes its commands every control period; that is not an event
and is not listed (nor counted).

Collisions will be listed here when the engine reports contacts.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..control.failure import RotorFailure
from ..control.metrics import tilt_deg
from ..control.reference import Reference
from ..model.airframe import Airframe
from ..types.trajectory import Trajectory

MAX_COMMAND_EVENTS = 40  # more command changes than this is a closed loop or a profile: not listed
SATURATION_RTOL = 1e-9
PEAK_DROP_M, PEAK_WINDOW_S = 0.05, 1.0  # a highest point is an event when z is this much lower on both sides
EPISODE_GAP_S = 0.1  # saturation on and off within this gap is one episode


@dataclass(frozen=True)
class Event:
    time: float  # s, simulated
    text: str
    level: str = "INFO"  # Rerun TextLog level: TRACE DEBUG INFO WARN ERROR CRITICAL


def _edges(flags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices where a boolean series turns on and where it turns off."""
    f = np.asarray(flags, dtype=np.int8)
    d = np.diff(f)
    on = np.flatnonzero(d == 1) + 1
    off = np.flatnonzero(d == -1) + 1
    if f.size and f[0]:
        on = np.concatenate([[0], on])
    return on, off


def episodes(time: np.ndarray, flags: np.ndarray, gap: float = EPISODE_GAP_S) -> list[tuple[int, int | None]]:
    """(first index, index where it ended or None if it lasted to the end) of each run of True
    in ``flags``; runs separated by less than ``gap`` seconds are merged into one."""
    on, off = _edges(flags)
    runs = [(int(a), int(off[k]) if k < len(off) else None) for k, a in enumerate(on)]
    merged: list[tuple[int, int | None]] = []
    for start, end in runs:
        if merged:
            prev_start, prev_end = merged[-1]
            if prev_end is not None and time[start] - time[prev_end] < gap:
                merged[-1] = (prev_start, end)
                continue
        merged.append((start, end))
    return merged


def command_events(traj: Trajectory) -> list[Event]:
    """One event per change of the commanded rotor speeds when they change seldom (open-loop
    segments); nothing for a closed loop, whose commands change every control period."""
    cmd = traj.omega_cmd
    if len(cmd) < 2:
        return []
    changed = np.flatnonzero(np.any(cmd[1:] != cmd[:-1], axis=1)) + 1
    if len(changed) > MAX_COMMAND_EVENTS:
        return []
    return [
        Event(float(traj.time[k]), f"command: ω = {np.array2string(cmd[k], precision=0, separator=', ')} rad/s")
        for k in changed
    ]


def saturation_events(airframe: Airframe, traj: Trajectory) -> list[Event]:
    """Each episode of a rotor commanded to ω_max, to zero, or switched off (a command below
    zero: ``MOTOR_OFF``, e.g. a failed rotor), with how long it lasted."""
    top = airframe.omega_max * (1.0 - SATURATION_RTOL)
    t = traj.time
    events: list[Event] = []
    for i in range(airframe.n_rotors):
        cmd = traj.omega_cmd[:, i]
        for flags, what in (
            (cmd >= top[i], f"at ω_max ({airframe.omega_max[i]:.0f} rad/s)"),
            (cmd == 0.0, "commanded to stop (ω = 0)"),
            (cmd < 0.0, "switched off"),
        ):
            for start, end in episodes(t, flags):
                length = "until the end" if end is None else f"for {t[end] - t[start]:.3g} s"
                events.append(Event(float(t[start]), f"saturation: rotor {i + 1} {what} {length}", "WARN"))
    return events


def is_peak(time: np.ndarray, z: np.ndarray, k: int) -> bool:
    """Whether sample k is a distinct peak: z is :data:`PEAK_DROP_M` lower within
    :data:`PEAK_WINDOW_S` before it and within that after it (a plateau's highest sample is not)."""
    before = (time >= time[k] - PEAK_WINDOW_S) & (time < time[k])
    after = (time > time[k]) & (time <= time[k] + PEAK_WINDOW_S)
    if not before.any() or not after.any():
        return False
    return bool(z[k] - z[before].min() > PEAK_DROP_M and z[k] - z[after].min() > PEAK_DROP_M)


def flight_events(airframe: Airframe, traj: Trajectory) -> list[Event]:
    """Start, open-loop command changes, saturation, highest point, largest tilt and end, by time."""
    if traj.n_samples == 0:
        return []
    p0 = traj.position[0]
    events = [
        Event(
            float(traj.time[0]),
            f"start: {airframe.name}, position {np.round(p0, 3).tolist()} m, {traj.n_samples - 1} steps",
        )
    ]
    events += command_events(traj)
    events += saturation_events(airframe, traj)
    top = int(np.argmax(traj.position[:, 2]))
    if is_peak(traj.time, traj.position[:, 2], top):
        events.append(Event(float(traj.time[top]), f"highest point: z = {traj.position[top, 2]:.3f} m"))
    tilt = tilt_deg(traj)
    k = int(np.argmax(tilt))
    if tilt[k] > 1.0:
        events.append(Event(float(traj.time[k]), f"largest tilt: {tilt[k]:.1f} deg"))
    pend, vend = traj.position[-1], traj.velocity[-1]
    events.append(
        Event(
            float(traj.time[-1]),
            f"end: position {np.round(pend, 3).tolist()} m, velocity {np.round(vend, 3).tolist()} m/s, "
            f"euler {np.round(np.degrees(traj.euler[-1]), 2).tolist()} deg",
        )
    )
    return sorted(events, key=lambda e: e.time)


def reference_events(reference: Reference, traj: Trajectory) -> list[Event]:
    """One event per phase of a controller's reference that starts within the flight."""
    t0, t1 = float(traj.time[0]), float(traj.time[-1])
    return [Event(t0 + t, f"phase: {text}") for t, text in reference.phases() if t0 + t <= t1]


def tracking_events(traj: Trajectory, target_position: np.ndarray) -> list[Event]:
    """The moment of the largest distance from the reference position."""
    err = np.linalg.norm(traj.position - target_position, axis=1)
    k = int(np.argmax(err))
    return [Event(float(traj.time[k]), f"largest tracking error: {1000 * err[k]:.1f} mm")] if err[k] > 0 else []


def failure_events(policy: object, traj: Trajectory) -> list[Event]:
    """A :class:`~mjrotor.control.failure.RotorFailure`: when the rotor fails and when the
    controller is told (and reallocates without it)."""
    if not isinstance(policy, RotorFailure):
        return []
    k, t1 = policy.rotor + 1, float(traj.time[-1])
    events = []
    if policy.time <= t1:
        events.append(Event(policy.time, f"failure: rotor {k} fails (its motor is switched off)", "ERROR"))
    if policy.detect_time <= t1:
        delay = 1000 * (policy.detect_time - policy.time)
        events.append(
            Event(policy.detect_time, f"failure detected after {delay:.0f} ms: the controller allocates without "
                  f"rotor {k}", "WARN")
        )
    return events


def wind_events(traj: Trajectory) -> list[Event]:
    """The strongest wind of a flight that carries a non-zero ``wind`` (E-frame, m/s)."""
    wind = traj.wind
    if wind is None or not np.any(wind):
        return []
    speed = np.linalg.norm(np.asarray(wind, dtype=float), axis=1)
    k = int(np.argmax(speed))
    return [Event(float(traj.time[k]), f"strongest wind: {speed[k]:.2f} m/s {np.round(wind[k], 2).tolist()}")]


def sorted_events(events: Iterable[Event]) -> list[Event]:
    return sorted(events, key=lambda e: e.time)
