"""Events of a flight, derived from its trajectory, for the recording's text log.

An event is a moment worth finding on the timeline: the start, each change of an open-loop
command segment, a rotor reaching w_max or stopping (saturation), the highest point, the end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.airframe import Airframe
from ..physics.trajectory import Trajectory

MAX_COMMAND_EVENTS = 40  # more command changes than this is a closed loop: not listed one by one
SATURATION_RTOL = 1e-9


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


def command_events(traj: Trajectory) -> list[Event]:
    """One event per change of the commanded rotor speeds (open-loop segments)."""
    cmd = traj.omega_cmd
    if len(cmd) < 2:
        return []
    changed = np.flatnonzero(np.any(cmd[1:] != cmd[:-1], axis=1)) + 1
    if len(changed) > MAX_COMMAND_EVENTS:
        return [Event(float(traj.time[0]), f"rotor commands change {len(changed)} times (closed loop or profile)")]
    events = []
    for k in changed:
        w = cmd[k]
        events.append(
            Event(float(traj.time[k]), f"command: w = {np.array2string(w, precision=0, separator=', ')} rad/s")
        )
    return events


def saturation_events(airframe: Airframe, traj: Trajectory) -> list[Event]:
    """Rotors commanded to w_max or to zero, and back."""
    top = airframe.omega_max * (1.0 - SATURATION_RTOL)
    events: list[Event] = []
    for name, flags, level in (
        ("at w_max", traj.omega_cmd >= top[None, :], "WARN"),
        ("stopped (w = 0)", traj.omega_cmd <= 0.0, "WARN"),
    ):
        for i in range(flags.shape[1]):
            on, off = _edges(flags[:, i])
            if len(on) + len(off) > 2 * MAX_COMMAND_EVENTS:
                events.append(Event(float(traj.time[on[0]]), f"rotor {i + 1} {name} {len(on)} times", level))
                continue
            events += [Event(float(traj.time[k]), f"rotor {i + 1} {name}", level) for k in on]
            events += [Event(float(traj.time[k]), f"rotor {i + 1} no longer {name}") for k in off]
    return events


def flight_events(airframe: Airframe, traj: Trajectory) -> list[Event]:
    """Start, command changes, saturation, highest point and end, sorted by time."""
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
    if 0 < top < traj.n_samples - 1:
        events.append(Event(float(traj.time[top]), f"highest point: z = {traj.position[top, 2]:.3f} m"))
    pend, vend = traj.position[-1], traj.velocity[-1]
    events.append(
        Event(
            float(traj.time[-1]),
            f"end: position {np.round(pend, 3).tolist()} m, velocity {np.round(vend, 3).tolist()} m/s, "
            f"euler {np.round(np.degrees(traj.euler[-1]), 2).tolist()} deg",
        )
    )
    return sorted(events, key=lambda e: e.time)
