"""References the controller tracks: setpoints, steps, minimum-jerk waypoint paths, a figure-eight.

Every reference is written once, over arrays of times: :meth:`Reference.samples` gives its
position, velocity, acceleration, yaw and yaw rate (E-frame, SI units, yaw in rad) at each time,
rows in the order of :class:`ReferenceSample`. The closed loop flown compiled samples a stretch of
control ticks in one call (:mod:`mjrotor.control.loop`); :meth:`Reference.evaluate` is one time's
row as a :class:`ReferenceSample` (a named tuple of floats), :meth:`Reference.sample` the
positions and yaws for metrics and plots.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..util.errors import InputError

Vec3 = tuple[float, float, float]


FIELDS = 11  # a sample's values: px py pz vx vy vz ax ay az yaw yaw_rate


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
    """Base class: a reference trajectory of position and yaw over time. A subclass gives
    :meth:`samples` (or :meth:`evaluate`, which the base class's :meth:`samples` then calls per time)."""

    duration: float = 0.0  # s; after it the reference holds its final point

    def samples(self, times: np.ndarray) -> np.ndarray:
        """The reference at each of ``times`` (T,): (T, 11) rows in :class:`ReferenceSample`'s order."""
        rows = [tuple(self.evaluate(float(t))) for t in np.atleast_1d(times)]
        return np.array(rows, dtype=float).reshape(-1, FIELDS)

    def evaluate(self, t: float) -> ReferenceSample:
        """The reference at one time."""
        if type(self).samples is Reference.samples:
            raise NotImplementedError(f"{type(self).__name__} defines neither samples() nor evaluate()")
        return ReferenceSample(*self.samples(np.array([float(t)]))[0].tolist())

    def phases(self) -> list[tuple[float, str]]:
        """The reference's parts as (start time in s, what it asks for), for a recording's events."""
        return [(0.0, type(self).__name__)]

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (T, 3) and yaw (T,) at ``times``."""
        rows = self.samples(np.atleast_1d(np.asarray(times, dtype=float)))
        return rows[:, 0:3].copy(), rows[:, 9].copy()


def sample_rows(*columns) -> np.ndarray:
    """(T, 11) rows of the 11 columns (arrays of one length, or numbers)."""
    arrays = np.broadcast_arrays(*(np.asarray(c, dtype=float) for c in columns))
    return np.stack(arrays, axis=-1).reshape(-1, FIELDS)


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

    def samples(self, times: np.ndarray) -> np.ndarray:
        return np.repeat(np.array([self._sample], dtype=float), np.size(times), axis=0)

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
        self.setpoints = [at_rest(_vec3(s[1], "step position"), s[2]) for s in steps]
        self._table = np.array(self.setpoints, dtype=float)
        self.duration = self.times[-1]

    def samples(self, times: np.ndarray) -> np.ndarray:
        k = np.maximum(np.searchsorted(self.times, np.atleast_1d(times), side="right") - 1, 0)
        return self._table[k]

    def phases(self) -> list[tuple[float, str]]:
        return [(t, f"setpoint {point_text(s.position)}{_yaw_text(s.yaw)}") for t, s in zip(self.times, self.setpoints,
                                                                                           strict=True)]


def power(x: np.ndarray, n: float) -> np.ndarray:
    """x ** n elementwise by C's ``pow``, as Python computes ``**`` on floats (numpy's power and a
    product round some squares and cubes otherwise: a reference is one set of numbers, however it
    is sampled)."""
    values = np.asarray(x, dtype=float)
    return np.array([math.pow(v, n) for v in values.ravel().tolist()], dtype=float).reshape(values.shape)


def min_jerk(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 on s in [0, 1] and its 1st, 2nd derivatives."""
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    s2 = s * s
    return s2 * s * (10.0 - 15.0 * s + 6.0 * s2), 30.0 * s2 * power(1.0 - s, 2), 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)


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
        seg = self.segments
        self._t0, self._T = np.array([x[0] for x in seg]), np.array([x[1] for x in seg])
        self._p0, self._p1 = np.array([x[2] for x in seg]), np.array([x[3] for x in seg])
        self._y0, self._y1 = np.array([x[4] for x in seg]), np.array([x[5] for x in seg])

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

    def samples(self, times: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, dtype=float))
        k = np.maximum(np.searchsorted(self.starts, t, side="right") - 1, 0)
        T, p0, p1, y0 = self._T[k], self._p0[k], self._p1[k], self._y0[k]
        s, ds, dds = min_jerk((t - self._t0[k]) / T)
        v, a = ds / T, dds / (T * T)
        d, dyaw = p1 - p0, self._y1[k] - y0
        dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
        return sample_rows(p0[:, 0] + dx * s, p0[:, 1] + dy * s, p0[:, 2] + dz * s, dx * v, dy * v, dz * v,
                     dx * a, dy * a, dz * a, y0 + dyaw * s, dyaw * v)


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

    def phase(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """phi, dphi/dt, d2phi/dt2 at t: the smooth ramp in, the steady laps, the ramp out."""
        w, Tr, D = self.omega, self.ramp, self.duration
        t = np.minimum(np.maximum(np.asarray(t, dtype=float), 0.0), D)
        s = np.where(t < Tr, t / Tr, (D - t) / Tr)
        s3 = power(s, 3)
        ramp = w * Tr * (s3 - 0.5 * power(s, 4))
        rate, accel = w * (3 * s * s - 2 * s3), w / Tr * (6 * s - 6 * s * s)
        inside = (t >= Tr) & (t <= D - Tr)
        phi = np.where(inside, w * (t - 0.5 * Tr), np.where(t < Tr, ramp, w * (D - Tr) - ramp))
        return (phi, np.where(inside, w, rate), np.where(inside, 0.0, np.where(t < Tr, accel, -accel)))

    def samples(self, times: np.ndarray) -> np.ndarray:
        phi, dphi, ddphi = self.phase(np.atleast_1d(times))
        A, (cx, cy, cz) = self.size, self.center
        s1, c1, s2, c2 = np.sin(phi), np.cos(phi), np.sin(2 * phi), np.cos(2 * phi)
        return sample_rows(cx + A * s1, cy + 0.5 * A * s2, cz, A * c1 * dphi, A * c2 * dphi, 0.0,
                     A * (c1 * ddphi - s1 * dphi * dphi), A * (c2 * ddphi - 2.0 * s2 * dphi * dphi), 0.0, self.yaw, 0.0)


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

    def samples(self, times: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, dtype=float))
        k = np.maximum(np.searchsorted(self.starts, t, side="right") - 1, 0)
        out = np.empty((len(t), FIELDS))
        for i in np.unique(k):
            here = k == i
            out[here] = self.parts[i].samples(t[here] - self.starts[i])
        return out

    def phases(self) -> list[tuple[float, str]]:
        return [(start + t, text) for start, part in zip(self.starts, self.parts, strict=True)
                for t, text in part.phases()]


def end_point(ref: Reference) -> tuple[Vec3, float]:
    """Position and yaw a reference ends at."""
    end = ref.evaluate(ref.duration)
    return (float(end.px), float(end.py), float(end.pz)), float(end.yaw)
