"""Flight phases on the ground: idle, spin-up, take-off, flight, landing, land detection, disarm.

:class:`GroundPhases` wraps the position controller as the policy the simulator calls, the way a
flight controller's commander does:

* ``idle`` - on the ground, disarmed: every motor commanded 0 (stopped);
* ``spinup`` - armed: the collective is ramped open loop from 0 to ``spinup_fraction`` of the
  hover thrust over ``spinup_time`` (the vehicle stays on its gear);
* ``flight`` - the controller flies ``flight`` (a reference that starts at the take-off point at
  time 0 of the phase), take-off included (``airborne`` is set when the COG rises
  ``liftoff_height`` above its start);
* ``land`` - at the end of ``flight`` (or at ``land_time``), the reference descends from where
  the flight ended at ``land_speed`` straight down past the take-off height (so that the vehicle
  is pressed gently onto the ground rather than hovering just above it);
* land detection - the controller sees only the state: landed when the COG is within
  ``detect_height`` of the take-off height, or the descent reference is ``PRESSED_BELOW`` under a
  vehicle that does not follow it (the ground holds it: how a flight controller on a barometric
  height tells, its height being noisier than ``detect_height``), and its vertical speed stays below
  ``detect_speed``
  for ``detect_time``;
* ``disarmed`` - every motor commanded 0: the rotors brake to a stop.

The phase changes are kept in :attr:`GroundPhases.log` (time, phase) for the metrics and the
recording. The ground height is the take-off point's: the vehicle lands where it took off.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..model.cas import hover_allocation
from ..types.state import VehicleState
from .loop import (
    O_AIRBORNE,
    O_LANDED,
    W_AIR,
    W_AIR_Z,
    W_HEIGHT,
    W_HOME_Z,
    W_LAND,
    W_PRESSED,
    W_SPEED,
    W_STILL,
    W_TIME,
    CompiledLoop,
    Pilot,
)
from .position_cascade import CascadeController
from .reference import Reference, ReferenceSample, at_rest, sample_rows

IDLE, SPINUP, FLIGHT, LAND, DISARMED = "idle", "spinup", "flight", "land", "disarmed"
PRESSED_BELOW = 0.1  # m: the descent reference this far below the vehicle that does not follow it: on the ground
TICK = 1e-9  # s


class Descent(Reference):
    """Straight down from ``start`` at ``speed`` m/s to ``floor`` (then holding there), reaching
    that speed from rest with a constant acceleration over ``ramp`` s."""

    def __init__(self, start, yaw: float, speed: float, floor: float, ramp: float = 0.5) -> None:
        self.start = tuple(float(x) for x in start)
        self.yaw, self.speed, self.floor, self.ramp = float(yaw), float(speed), float(floor), float(ramp)
        drop = self.start[2] - self.floor
        self.duration = max(drop / self.speed + 0.5 * self.ramp, self.ramp) if self.speed > 0 else 0.0

    def samples(self, times: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, dtype=float))
        x, y, z0 = self.start
        v, T = self.speed, self.ramp
        speeding = t < T  # accelerate uniformly to the descent speed
        dz = np.where(speeding, 0.5 * v * t * t / T, 0.5 * v * T + v * (t - T))
        vz, az = np.where(speeding, v * t / T, v), np.where(speeding, v / T, 0.0)
        z = z0 - dz
        down = z <= self.floor  # then holding at the floor
        return sample_rows(x, y, np.where(down, self.floor, z), 0.0, 0.0, np.where(down, 0.0, -vz), 0.0, 0.0,
                     np.where(down, 0.0, -az), self.yaw, 0.0)

    def phases(self) -> list[tuple[float, str]]:
        return [(0.0, f"descend at {self.speed:.3g} m/s to land")]


class GroundPhases:
    """Policy: ``controller`` flying ``flight`` from the ground and landing after it (see module docs)."""

    def __init__(
        self,
        controller: CascadeController,
        flight: Reference,
        start: VehicleState,
        *,
        idle_time: float = 0.5,
        spinup_time: float = 0.5,
        spinup_fraction: float = 0.5,
        land_time: float | None = None,
        land_speed: float = 0.3,
        liftoff_height: float = 0.02,
        detect_height: float = 0.03,
        detect_speed: float = 0.1,
        detect_time: float = 0.3,
    ) -> None:
        self.controller = controller
        self.period = controller.period
        self.flight = flight
        self.start = start
        self.home = np.asarray(start.position, dtype=float).copy()
        self.t_spinup = float(idle_time)
        self.t_flight = self.t_spinup + float(spinup_time)
        self.t_land = self.t_flight + (flight.duration if land_time is None else float(land_time))
        self.spinup_time = float(spinup_time)
        self.spinup = hover_allocation(controller.airframe).omega2 * float(spinup_fraction)
        self.land_speed = float(land_speed)
        self.liftoff_height = float(liftoff_height)
        self.detect_height, self.detect_speed, self.detect_time = (
            float(detect_height), float(detect_speed), float(detect_time))
        self.phase = IDLE
        self.log: list[tuple[float, str]] = [(float(start.time), IDLE)]
        self.airborne_at: float | None = None
        self.landed_at: float | None = None
        self._still_since: float | None = None
        end = flight.evaluate(flight.duration)
        # the controller's descent goes on below the take-off height (it presses the gear down
        # gently); the reference of the metrics and the recording stops there
        self._descent = Descent(end.position, end.yaw, self.land_speed, float(self.home[2]) - 0.5)
        self.reference = GroundReference(self, Descent(end.position, end.yaw, self.land_speed, float(self.home[2])))
        self._n = controller.n_rotors

    def _enter(self, t: float, phase: str) -> None:
        self.phase = phase
        self.log.append((t, phase))

    def _advance_by_time(self, t: float) -> None:
        """The phase changes due by ``t``: spin-up, flight, landing (each at its time, less a tick's rounding)."""
        if self.phase == IDLE and t >= self.t_spinup - TICK:
            self._enter(t, SPINUP)
        if self.phase == SPINUP and t >= self.t_flight - TICK:
            self._enter(t, FLIGHT)
        if self.phase == FLIGHT and t >= self.t_land - TICK:
            self._enter(t, LAND)

    def reference_at(self, t: float) -> ReferenceSample:
        """The controller's reference at ``t`` (flight or descent)."""
        if t >= self.t_land - TICK:
            return self._descent.evaluate(t - self.t_land)
        return self.flight.evaluate(max(t - self.t_flight, 0.0))

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        self._advance_by_time(t)
        z, vz = float(state.position[2]), float(state.velocity[2])
        if self.airborne_at is None and self.phase in (FLIGHT, LAND) and z > self.home[2] + self.liftoff_height:
            self.airborne_at = t
        if self.phase == LAND and self._landed(t, z, vz, self.reference_at(t).pz):
            self.landed_at = t
            self._enter(t, DISARMED)
        if self.phase in (IDLE, DISARMED):
            return np.zeros(self._n)
        if self.phase == SPINUP:
            return self.spinup * min(max((t - self.t_spinup) / self.spinup_time, 0.0), 1.0)
        return self.controller.command(state, self.reference_at(t))

    def _landed(self, t: float, z: float, vz: float, z_ref: float) -> bool:
        # down: near the take-off height, or (a height from a barometer or a GPS, noisier than
        # detect_height) held up by the ground while the descent reference is well below it
        down = z < self.home[2] + self.detect_height or z_ref < z - PRESSED_BELOW
        if down and abs(vz) < self.detect_speed:
            if self._still_since is None:
                self._still_since = t
            return t - self._still_since >= self.detect_time - TICK
        self._still_since = None
        return False

    # -- flown compiled (mjrotor.control.loop) --------------------------------------------------
    def reference_samples(self, times: np.ndarray) -> np.ndarray:
        """:meth:`reference_at` at each of ``times`` (T,): (T, 11) rows."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        landing = t >= self.t_land - TICK
        out = np.empty((len(t), 11))
        if landing.any():
            out[landing] = self._descent.samples(t[landing] - self.t_land)
        if not landing.all():
            out[~landing] = self.flight.samples(np.maximum(t[~landing] - self.t_flight, 0.0))
        return out

    def pilot(self, engine: Any, vehicles: list[int] | None = None, one: bool | None = None) -> Pilot | None:
        if type(self).__call__ is not GroundPhases.__call__:
            return None
        p = self.controller.pilot(engine, vehicles, one)
        if p is None or len(p.vehicles) != 1:  # the phases watch one vehicle
            return None
        p.reference = self.reference_samples
        return p.wrap(_Phasing(self))

    def compiled_loop(self, engine: Any) -> CompiledLoop | None:
        p = self.pilot(engine)
        return None if p is None else p.loop(engine, [p])

    def phases(self) -> list[tuple[float, str]]:
        """The reference's phases on the flight's clock, with the ground phases."""
        out = [(0.0, "idle on the ground, motors stopped"), (self.t_spinup, "spin up (armed)"),
               (self.t_flight, "take off")]
        out += [(self.t_flight + t, text) for t, text in self.flight.phases()]
        out.append((self.t_land, f"land: descend at {self.land_speed:.3g} m/s, then disarm"))
        return out


class _Phasing:
    """What :class:`GroundPhases` does in a compiled loop: its phase changes by time (events), the
    commands of each phase, and its lift-off and land detection (run compiled, tick by tick)."""

    def __init__(self, phases: GroundPhases) -> None:
        self.g = phases

    def next_event(self, t: float) -> float:
        g = self.g
        ahead = {IDLE: g.t_spinup, SPINUP: g.t_flight, FLIGHT: g.t_land}.get(g.phase, math.inf)
        return ahead if t < ahead - TICK else math.inf

    def at(self, t: float, rotor_omega2: np.ndarray) -> None:
        self.g._advance_by_time(t)

    def prepare(self, pilot: Pilot, t: float) -> None:
        g = self.g
        if g.phase in (IDLE, DISARMED):
            pilot.given = lambda ticks: np.zeros((len(ticks), g._n))
        elif g.phase == SPINUP:
            pilot.given = lambda ticks: g.spinup[None, :] * np.minimum(
                np.maximum((ticks - g.t_spinup) / g.spinup_time, 0.0), 1.0)[:, None]
        w = pilot.watch
        w[W_AIR] = 1.0 if g.airborne_at is None and g.phase in (FLIGHT, LAND) else 0.0
        w[W_AIR_Z] = g.home[2] + g.liftoff_height
        w[W_LAND] = 1.0 if g.phase == LAND else 0.0
        w[W_HOME_Z], w[W_HEIGHT], w[W_PRESSED] = g.home[2], g.detect_height, PRESSED_BELOW
        w[W_SPEED], w[W_TIME] = g.detect_speed, g.detect_time
        w[W_STILL] = math.nan if g._still_since is None else g._still_since

    def finish(self, pilot: Pilot, ticks: np.ndarray, out: np.ndarray, watch: np.ndarray) -> None:
        g = self.g
        if out[0, O_AIRBORNE] >= 0 and g.airborne_at is None:
            g.airborne_at = float(ticks[out[0, O_AIRBORNE]])
        if g.phase == LAND:
            still = float(watch[0, W_STILL])
            g._still_since = None if math.isnan(still) else still
        if out[0, O_LANDED] >= 0 and g.phase == LAND:
            t = float(ticks[out[0, O_LANDED]])
            g.landed_at = t
            g._enter(t, DISARMED)


class GroundReference(Reference):
    """Where the vehicle of a :class:`GroundPhases` should be: at the take-off point until the
    flight starts, the flight, the descent down to the take-off height (metrics, recording)."""

    def __init__(self, phases: GroundPhases, descent: Descent) -> None:
        self.p = phases
        self.descent = descent
        self.duration = phases.t_land + descent.duration
        h = phases.home
        self._home = at_rest((float(h[0]), float(h[1]), float(h[2])), 0.0)

    def samples(self, times: np.ndarray) -> np.ndarray:
        p, t = self.p, np.atleast_1d(np.asarray(times, dtype=float))
        out = np.repeat(np.array([self._home], dtype=float), len(t), axis=0)
        flying, landing = (t >= p.t_flight) & (t < p.t_land), t >= p.t_land
        if flying.any():
            out[flying] = p.flight.samples(t[flying] - p.t_flight)
        if landing.any():
            out[landing] = self.descent.samples(t[landing] - p.t_land)
        return out

    def phases(self) -> list[tuple[float, str]]:
        return self.p.phases()


def rotors_stopped(omega2: np.ndarray, tolerance_rad_s: float = 1.0) -> bool:
    """Whether every rotor turns slower than ``tolerance_rad_s``."""
    return bool(np.all(np.sqrt(np.maximum(np.asarray(omega2, dtype=float), 0.0)) < tolerance_rad_s))


__all__ = [
    "DISARMED", "FLIGHT", "IDLE", "LAND", "SPINUP", "Descent", "GroundPhases", "GroundReference", "rotors_stopped",
]
