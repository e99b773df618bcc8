"""Record a flown scenario: what :func:`mjrotor.scenarios.flight.fly` returned, in one call.

    from mjrotor.recording import record_flight
    result = mjrotor.fly(af, "mission", with_crosscheck=False)
    record_flight("runs/h6_mission.rrd", result)

The target path (closed-loop scenarios), the controller's gains, the electrical power (airframes
with a power train) and the scenario's events (its reference's phases, a rotor failure) are taken
from the result; ``analytic`` adds the cross-check error series. ``mjrotor run`` records this way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..control.reference import Reference
from ..performance.figures import electrical_power_series
from ..scenarios.flight import FlightResult
from ..types.trajectory import Trajectory
from .events import Event, failure_events, reference_events
from .world import WorldRecording
from .writer import write_recording


def flight_target(result: FlightResult) -> np.ndarray | None:
    """(T, 3) the position a closed-loop scenario's controller was asked to follow, sampled at the
    trajectory's times; None for open-loop flights (no ``reference`` with ``sample`` in the setup)."""
    ref = result.setup.info.get("reference")
    sample = getattr(ref, "sample", None)
    if sample is None:
        return None
    positions, _yaw = sample(result.trajectory.time)
    positions = np.asarray(positions, dtype=float)
    return positions if positions.shape == (result.trajectory.n_samples, 3) else None


def scenario_events(result: FlightResult) -> list[Event]:
    """The scenario's own events: its reference's phases, a rotor failure with its detection, and
    on the ground the contact events (touch-down, lift-off, crash) and the landing's detection."""
    ref = result.setup.info.get("reference")
    events = reference_events(ref, result.trajectory) if isinstance(ref, Reference) else []
    return events + failure_events(result.setup.commands, result.trajectory) + ground_events(result)


def ground_events(result: FlightResult) -> list[Event]:
    """A flight on the ground's contact events and its landing's detection (a flight in a world
    records its collisions with the world)."""
    out = []
    for e in result.events:
        if e.kind == "touchdown":
            out.append(Event(e.time_s, f"touch-down: {e.vertical_speed_m_s:.3g} m/s vertical ({', '.join(e.parts)})"))
        elif e.kind == "liftoff":
            out.append(Event(e.time_s, "lift-off"))
        elif e.kind == "crash":
            out.append(Event(e.time_s, f"crash ({e.cause}): {' hit '.join(e.bodies)} at {e.speed_m_s:.3g} m/s",
                             "ERROR"))
        else:
            out.append(Event(e.time_s, f"{e.kind}: {' hit '.join(e.bodies)} at {e.speed_m_s:.3g} m/s", "WARN"))
    landed = getattr(result.setup.commands, "landed_at", None)
    if landed is not None:
        out.append(Event(float(landed), "landed (detected): disarmed, the rotors spin down"))
    return out


def record_flight(
    path: str | Path,
    result: FlightResult,
    *,
    analytic: Trajectory | None = None,
    run_info: dict | None = None,
    summary_text: str | None = None,
    recording_id: str | None = None,
) -> Path:
    """Write ``result``'s flight to ``path`` (an ``.rrd``, atomically) and return the path."""
    gains = result.setup.info.get("gains")
    info = run_info if run_info is not None else {
        "airframe": result.airframe.name, "scenario": result.scenario.name, "params": result.params,
        "duration_s": result.trajectory.duration,
    }  # fmt: skip
    return write_recording(
        path,
        result.airframe,
        result.trajectory,
        analytic=analytic,
        target_position=flight_target(result),
        controller_text=gains if isinstance(gains, str) and gains else None,
        electrical_power=electrical_power_series(result.airframe, result.trajectory.omega),
        run_info=info,
        summary_text=summary_text,
        events=scenario_events(result),
        recording_id=recording_id,
        world=world_recording(result),
    )


def world_recording(result: FlightResult) -> WorldRecording | None:
    """The scene, the other vehicles and the collisions of a flight in a world (None otherwise)."""
    w = result.world
    if w is None:
        return None
    others = list(zip(w.names[1:], w.airframes[1:], w.trajectories[1:], strict=True))
    return WorldRecording(w.geometry, others, list(w.events), list(w.collision_points))
