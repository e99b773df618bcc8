"""References the controller tracks: setpoints, steps, minimum-jerk waypoint paths, a figure-eight.

Every reference answers :meth:`Reference.evaluate` with a :class:`ReferenceSample`: position,
velocity, acceleration, yaw and yaw rate (E-frame, SI units, yaw in rad), a named tuple of floats
(the cheapest named thing to hand a controller at 500 Hz). :meth:`Reference.sample` evaluates many
times at once for metrics and plots.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..util.errors import InputError

Vec3 = tuple[float, float, float]


class ReferenceSample(NamedTuple):
    """The reference at one instant (E-frame, SI). For a batch, each field may be a (B,) array."""

    px: float  # position, m
    py: float
    pz: float
    vx: float  # velocity, m/s
    vy: float
    vz: float
    ax: float  # acceleration, m/s^2
    ay: float
    az: float
    yaw: float  # rad
    yaw_rate: float  # rad/s

    @property
    def position(self) -> Vec3:
        return (self.px, self.py, self.pz)


def at_rest(position: Vec3, yaw: float) -> ReferenceSample:
    """A sample holding ``position`` and ``yaw``: zero velocity, acceleration and yaw rate."""
    return ReferenceSample(position[0], position[1], position[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, float(yaw), 0.0)


def point_text(p: Sequence[float]) -> str:
    """``(0, 0, 1.5) m``: a position for a phase's description."""
    return "(" + ", ".join(f"{x:.3g}" for x in p) + ") m"


def _yaw_text(yaw: float) -> str:
    return f", yaw {math.degrees(yaw):.4g} deg" if yaw else ""


def _vec3(v: Sequence[float], what: str) -> Vec3:
    a = tuple(float(x) for x in v)
    if len(a) != 3 or not all(math.isfinite(x) for x in a):
        raise InputError(f"{what}: expected 3 finite numbers, got {list(v)!r}")
    return a


class Reference:
    """Base class: a reference trajectory of position and yaw over time."""

    duration: float = 0.0  # s; after it the reference holds its final point

    def evaluate(self, t: float) -> ReferenceSample:
        raise NotImplementedError

    def phases(self) -> list[tuple[float, str]]:
        """The reference's parts as (start time in s, what it asks for), for a recording's events."""
        return [(0.0, type(self).__name__)]

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (T, 3) and yaw (T,) at ``times``."""
        samples = [self.evaluate(float(t)) for t in np.atleast_1d(times)]
        positions = np.array([s.position for s in samples], dtype=float).reshape(-1, 3)
        return positions, np.array([s.yaw for s in samples], dtype=float)


@dataclass(frozen=True)
class Hold(Reference):
    """A fixed setpoint."""

    position: Vec3
    yaw: float = 0.0
    _sample: ReferenceSample = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3(self.position, "setpoint position"))
        object.__setattr__(self, "_sample", at_rest(self.position, self.yaw))

    def evaluate(self, t: float) -> ReferenceSample:
        return self._sample

    def phases(self) -> list[tuple[float, str]]:
        return [(0.0, f"hold {point_text(self.position)}{_yaw_text(self.yaw)}")]


class Steps(Reference):
    """Setpoints that jump: ``[(t0, position, yaw), (t1, position, yaw), ...]`` (t ascending)."""

    def __init__(self, steps: Sequence[tuple[float, Sequence[float], float]]) -> None:
        if not steps:
            raise InputError("steps: need at least one (time, position, yaw)")
        self.times = [float(s[0]) for s in steps]
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise InputError(f"steps: times must increase, got {self.times}")
        self.samples = [at_rest(_vec3(s[1], "step position"), s[2]) for s in steps]
        self.duration = self.times[-1]

    def evaluate(self, t: float) -> ReferenceSample:
        return self.samples[max(bisect.bisect_right(self.times, t) - 1, 0)]

    def phases(self) -> list[tuple[float, str]]:
        return [(t, f"setpoint {point_text(s.position)}{_yaw_text(s.yaw)}") for t, s in zip(self.times, self.samples,
                                                                                           strict=True)]


def min_jerk(s: float) -> tuple[float, float, float]:
    """The minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 on s in [0, 1] and its 1st, 2nd derivatives."""
    s = min(max(s, 0.0), 1.0)
    s2 = s * s
    return s2 * s * (10.0 - 15.0 * s + 6.0 * s2), 30.0 * s2 * (1.0 - s) ** 2, 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)


@dataclass(frozen=True)
class Waypoint:
    position: Vec3
    yaw: float = 0.0  # rad
    duration: float | None = None  # s to get here from the previous point (None: from the speed)
    hold: float = 0.0  # s to stay here before moving on


class Waypoints(Reference):
    """Minimum-jerk segments between waypoints: rest to rest, zero velocity and acceleration at each.

    A segment's duration is the waypoint's own, else distance / ``speed`` times 15/8 (a
    minimum-jerk segment peaks at 15/8 of its mean speed), and never under ``min_segment``."""

    def __init__(
        self, start: Sequence[float], points: Sequence[Waypoint], *, start_yaw: float = 0.0, speed: float = 1.0,
        min_segment: float = 0.5,
    ) -> None:
        if not points:
            raise InputError("waypoints: need at least one waypoint")
        if not (math.isfinite(speed) and speed > 0):
            raise InputError(f"waypoints: speed must be a positive number (m/s), got {speed!r}")
        self.segments: list[tuple[float, float, Vec3, Vec3, float, float]] = []  # t0, T, p0, p1, yaw0, yaw1
        t = 0.0
        p0, yaw0 = _vec3(start, "waypoints start"), float(start_yaw)
        for k, wp in enumerate(points):
            p1 = _vec3(wp.position, f"waypoint {k + 1} position")
            if wp.duration is not None:
                T = float(wp.duration)
                if not (math.isfinite(T) and T > 0):
                    raise InputError(f"waypoint {k + 1}: duration must be a positive number of seconds, got {T!r}")
            else:
                T = max(math.dist(p0, p1) / speed * 15.0 / 8.0, min_segment)
            self.segments.append((t, T, p0, p1, yaw0, float(wp.yaw)))
            t += T
            if wp.hold < 0:
                raise InputError(f"waypoint {k + 1}: hold must be >= 0 s, got {wp.hold}")
            if wp.hold > 0:
                self.segments.append((t, wp.hold, p1, p1, float(wp.yaw), float(wp.yaw)))
                t += wp.hold
            p0, yaw0 = p1, float(wp.yaw)
        self.starts = [s[0] for s in self.segments]
        self.duration = t

    def phases(self) -> list[tuple[float, str]]:
        out = []
        for t0, T, p0, p1, _y0, y1 in self.segments:
            if p0 == p1:
                out.append((t0, f"hold {point_text(p1)} for {T:.3g} s"))
                continue
            vertical = p0[:2] == p1[:2]
            verb = ("climb" if p1[2] > p0[2] else "descend") if vertical else "move"
            out.append((t0, f"{verb} to {point_text(p1)}{_yaw_text(y1)} in {T:.3g} s"))
        return out

    def evaluate(self, t: float) -> ReferenceSample:
        k = max(bisect.bisect_right(self.starts, t) - 1, 0)
        t0, T, p0, p1, y0, y1 = self.segments[k]
        s, ds, dds = min_jerk((t - t0) / T)
        v, a = ds / T, dds / (T * T)
        dx, dy, dz, dyaw = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2], y1 - y0
        return ReferenceSample(
            p0[0] + dx * s, p0[1] + dy * s, p0[2] + dz * s,
            dx * v, dy * v, dz * v,
            dx * a, dy * a, dz * a,
            y0 + dyaw * s, dyaw * v,
        )


class FigureEight(Reference):
    """Lemniscate of Gerono in a horizontal plane: x = A sin(phi), y = (A/2) sin(2 phi).

    The phase speed ramps smoothly from 0 to 2 pi / period over ``ramp`` seconds and back to 0
    at the end (smoothstep on dphi/dt), so the path starts and ends at rest at the centre after
    ``laps`` full laps; duration = laps * period + ramp."""

    def __init__(
        self, center: Sequence[float], size: float = 1.0, period: float = 5.0, laps: float = 1.0,
        ramp: float = 2.0, yaw: float = 0.0,
    ) -> None:
        for name, value in (("size", size), ("period", period), ("laps", laps), ("ramp", ramp)):
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"figure-eight: {name} must be a positive number, got {value!r}")
        self.center = _vec3(center, "figure-eight centre")
        self.size, self.period, self.laps = float(size), float(period), float(laps)
        self.ramp, self.yaw = float(ramp), float(yaw)
        self.omega = 2.0 * math.pi / self.period
        self.duration = self.laps * self.period + self.ramp

    def phases(self) -> list[tuple[float, str]]:
        laps = f"{self.laps:g} lap" + ("" if self.laps == 1 else "s")
        return [(0.0, f"figure-eight around {point_text(self.center)}: {self.size:g} m, {self.period:g} s per lap, "
                      f"{laps}")]

    def phase(self, t: float) -> tuple[float, float, float]:
        """phi, dphi/dt, d2phi/dt2 at t."""
        w, Tr, D = self.omega, self.ramp, self.duration
        t = min(max(t, 0.0), D)
        if t < Tr:
            s = t / Tr
            return w * Tr * (s**3 - 0.5 * s**4), w * (3 * s * s - 2 * s**3), w / Tr * (6 * s - 6 * s * s)
        if t > D - Tr:
            s = (D - t) / Tr
            total = w * (D - Tr)
            return total - w * Tr * (s**3 - 0.5 * s**4), w * (3 * s * s - 2 * s**3), -w / Tr * (6 * s - 6 * s * s)
        return w * (t - 0.5 * Tr), w, 0.0

    def evaluate(self, t: float) -> ReferenceSample:
        phi, dphi, ddphi = self.phase(t)
        A, (cx, cy, cz) = self.size, self.center
        s1, c1, s2, c2 = math.sin(phi), math.cos(phi), math.sin(2 * phi), math.cos(2 * phi)
        return ReferenceSample(
            cx + A * s1, cy + 0.5 * A * s2, cz,
            A * c1 * dphi, A * c2 * dphi, 0.0,
            A * (c1 * ddphi - s1 * dphi * dphi), A * (c2 * ddphi - 2.0 * s2 * dphi * dphi), 0.0,
            self.yaw, 0.0,
        )


class Chain(Reference):
    """References flown one after another, each for its own duration (the last one holds)."""

    def __init__(self, parts: Sequence[Reference]) -> None:
        if not parts:
            raise InputError("a reference sequence needs at least one part")
        self.parts = list(parts)
        self.starts = []
        t = 0.0
        for p in self.parts:
            self.starts.append(t)
            t += p.duration
        self.duration = t

    def evaluate(self, t: float) -> ReferenceSample:
        k = max(bisect.bisect_right(self.starts, t) - 1, 0)
        return self.parts[k].evaluate(t - self.starts[k])

    def phases(self) -> list[tuple[float, str]]:
        return [(start + t, text) for start, part in zip(self.starts, self.parts, strict=True)
                for t, text in part.phases()]


def end_point(ref: Reference) -> tuple[Vec3, float]:
    """Position and yaw a reference ends at."""
    end = ref.evaluate(ref.duration)
    return end.position, end.yaw
