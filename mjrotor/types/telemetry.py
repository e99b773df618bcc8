"""A flight log (telemetry): the time series a flight leaves behind, real or simulated, in mjrotor's frames.

One type for every source (the neutral CSV, a PX4 ULog, ``mjrotor run --log``): whatever a
reader found, converted to mjrotor's conventions, each series None where the log does not hold it.

Frames and units (DESIGN.md): world frame z up; body frame FLU (x forward, y left, z up);
quaternion w, x, y, z rotating body vectors into the world frame; SI units, rotor speeds in rad/s.
``accel`` is the IMU's specific force in the body frame (level at rest it reads (0, 0, +g)),
``omega_body`` the body rates (a gyro's, or the estimator's). The actuation is whichever the log
has: per-rotor speeds (``rotor_speed``), per-rotor normalised commands in [0, 1]
(``rotor_command``), or only the total thrust along body +z (``thrust``, N).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

# the series of a log, in the order of the neutral CSV's columns
SERIES = ("position", "quaternion", "velocity", "omega_body", "accel", "thrust", "rotor_speed", "rotor_command",
          "voltage")  # fmt: skip
# what drives a model, best first: rotor speeds act directly, commands through a motor model
ACTUATIONS = ("rotor_speed", "rotor_command", "thrust")


@dataclass(frozen=True)
class LogEvent:
    """Something the log says happened at ``time`` (arming, a mode change, a message)."""

    time: float  # s, on the log's time axis
    text: str
    level: str = "info"  # info | warn | error


@dataclass
class FlightLog:
    time: np.ndarray  # (T,) s, strictly increasing
    position: np.ndarray | None = None  # (T, 3) m, world frame z up
    quaternion: np.ndarray | None = None  # (T, 4) w x y z, body FLU -> world
    velocity: np.ndarray | None = None  # (T, 3) m/s, world frame
    omega_body: np.ndarray | None = None  # (T, 3) rad/s, body FLU
    accel: np.ndarray | None = None  # (T, 3) m/s^2, IMU specific force, body FLU
    thrust: np.ndarray | None = None  # (T,) N, total rotor thrust along body +z
    rotor_speed: np.ndarray | None = None  # (T, N) rad/s
    rotor_command: np.ndarray | None = None  # (T, N) normalised motor commands, 0..1
    voltage: np.ndarray | None = None  # (T,) V, battery
    events: list[LogEvent] = field(default_factory=list)
    source: str = "<log>"  # the file it was read from
    meta: dict = field(default_factory=dict)  # the reader's notes: format, rates, a ULog's geometry, ...

    @property
    def n_samples(self) -> int:
        return int(self.time.shape[0])

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0]) if self.n_samples else 0.0

    @property
    def n_rotors(self) -> int | None:
        """N of the per-rotor series (None when the log has none)."""
        for name in ("rotor_speed", "rotor_command"):
            arr = getattr(self, name)
            if arr is not None:
                return int(arr.shape[1])
        return None

    @property
    def actuation(self) -> str | None:
        """The best actuation the log holds (:data:`ACTUATIONS`), None when it holds none: rotor
        speeds, unless the commands were logged more than twice as often; else commands; else thrust."""
        if self.rotor_speed is not None and self.rotor_command is not None:
            if self.rate_of("rotor_command") > 2.0 * self.rate_of("rotor_speed"):
                return "rotor_command"
        return next((a for a in ACTUATIONS if getattr(self, a) is not None), None)

    def rate_of(self, series: str) -> float:
        """The rate (Hz) ``series`` was logged at: a reader's note where the log carried it onto a faster
        time axis (a ULog's ESC speeds, held), else the log's own rate."""
        rates = self.meta.get("rates_hz", {})
        if series in rates:
            return float(rates[series])
        return float(1.0 / np.median(np.diff(self.time))) if self.n_samples > 1 else 0.0

    @property
    def per_rotor(self) -> bool:
        return self.rotor_speed is not None or self.rotor_command is not None

    def present(self) -> list[str]:
        """The names of the series the log holds."""
        return [name for name in SERIES if getattr(self, name) is not None]

    def rows(self, index: slice | np.ndarray) -> FlightLog:
        """The log at the rows ``index`` selects (the events within their time span)."""
        values = {name: (None if getattr(self, name) is None else getattr(self, name)[index]) for name in SERIES}
        time = self.time[index]
        lo, hi = (float(time[0]), float(time[-1])) if time.size else (0.0, -1.0)
        events = [e for e in self.events if lo <= e.time <= hi]
        return replace(self, time=time, events=events, meta=dict(self.meta), **values)  # type: ignore[arg-type]

    def between(self, start: float | None = None, end: float | None = None) -> FlightLog:
        """The rows with ``start <= t <= end`` (None: open)."""
        keep = np.ones(self.n_samples, dtype=bool)
        if start is not None:
            keep &= self.time >= start
        if end is not None:
            keep &= self.time <= end
        return self.rows(np.flatnonzero(keep))

    def equals(self, other: FlightLog) -> bool:
        """Same series, bit for bit (events, source and meta aside)."""
        for f in fields(self):
            if f.name in ("events", "source", "meta"):
                continue
            a, b = getattr(self, f.name), getattr(other, f.name)
            if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                return False
        return True
