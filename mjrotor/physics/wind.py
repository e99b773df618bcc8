"""Wind: a world-frame field of time (and height) that the vehicle's airspeed is taken against.

A wind is a sum of parts, each a function of time returning the E-frame air velocity (m/s) at the
reference height: a constant ``mean``; ``steps`` (added from their time on); ``ramps`` (rising
linearly from 0 over their duration, then held); ``gusts`` (the 1 - cos shape, 0 -> peak -> 0 over
their duration); and Dryden turbulence (MIL-F-8785C / MIL-HDBK-1797, low altitude). An optional
power-law ``shear`` scales the whole field with the vehicle's height z above the ground:
w(t, z) = w(t) (max(z, z_ref / 100) / z_ref)^alpha.

Both engines evaluate the field at the integrator's stage times (RK4: the start, middle and end
of each step), so a wind that changes within a step is integrated as the function of time it is.
Everything is seeded and reproducible; two winds built from one spec give identical samples.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.schema.wind import WindSpec
from ..util.errors import InputError
from ..util.validation import FieldProblem, validate
from ..util.yamlio import SpecError, line_of, read_yaml_file

KNOT = 0.514444  # m/s
FOOT = 0.3048  # m
# MIL-F-8785C: wind speed at 20 ft for the turbulence levels (light, moderate, severe)
DRYDEN_W20 = {"light": 15 * KNOT, "moderate": 30 * KNOT, "severe": 45 * KNOT}
DRYDEN_SAMPLE_RATE = 100.0  # Hz: turbulence is sampled exactly at this rate, linear in between


def _vec3(value, what: str) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected three numbers [x, y, z] in m/s, got {value!r}") from None
    if not np.all(np.isfinite(v)):
        raise InputError(f"{what}: expected finite numbers, got {value!r}")
    return v


@dataclass(frozen=True)
class Step:
    time: float  # s
    velocity: np.ndarray  # m/s, added from ``time`` on


@dataclass(frozen=True)
class Ramp:
    start: float  # s
    duration: float  # s
    velocity: np.ndarray  # m/s reached at start + duration, then held


@dataclass(frozen=True)
class Gust:
    start: float  # s
    duration: float  # s
    velocity: np.ndarray  # m/s at the gust's peak (its middle)


class Dryden:
    """Dryden turbulence, low altitude (MIL-F-8785C): scale lengths and intensities from the height.

    With h in feet: L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2; sigma_w = 0.1 W20,
    sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4, where W20 is the wind speed at 20 ft of
    the level (light 15 kt, moderate 30 kt, severe 45 kt). One-sided spectra in rad/s, V the
    speed at which the frozen field passes the vehicle (default W20):

        Phi_u(w) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u w / V)^2)
        Phi_v(w) = sigma_v^2 (L_v / (pi V)) (1 + 3 (L_v w / V)^2) / (1 + (L_v w / V)^2)^2   (w alike)

    Realised by the forming filters sqrt(2 L_u / (pi V)) / (1 + T_u s) and
    sqrt(L_v / (pi V)) (1 + sqrt(3) T_v s) / (1 + T_v s)^2, T = L / V, discretised exactly (the
    sampled process has exactly the continuous process's statistics) at DRYDEN_SAMPLE_RATE and
    linearly interpolated between samples. u lies along ``heading`` (rad, E-frame, from x), v
    across it, w up."""

    def __init__(
        self,
        level: str | None = "moderate",
        *,
        altitude: float = 10.0,
        airspeed: float | None = None,
        heading: float = 0.0,
        seed: int = 0,
        sigma: tuple[float, float, float] | None = None,
        sample_rate: float = DRYDEN_SAMPLE_RATE,
    ) -> None:
        if sigma is None:
            if level not in DRYDEN_W20:
                raise InputError(f"unknown Dryden turbulence level {level!r}; expected one of {', '.join(DRYDEN_W20)}")
        if not (math.isfinite(altitude) and altitude > 0):
            raise InputError(f"Dryden altitude must be a positive height in m, got {altitude!r}")
        h_ft = min(max(altitude / FOOT, 10.0), 1000.0)  # the low-altitude model holds for 10 ft < h < 1000 ft
        w20 = DRYDEN_W20.get(level or "", 0.0)
        speed = w20 if airspeed is None else float(airspeed)
        if not (math.isfinite(speed) and speed > 0):
            raise InputError(f"Dryden airspeed must be positive (m/s), got {airspeed!r}")
        base = 0.177 + 0.000823 * h_ft
        self.lengths = np.array([h_ft / base**1.2, h_ft / base**1.2, h_ft]) * FOOT  # m
        if sigma is None:
            sw = 0.1 * w20
            su = sw / base**0.4
            self.sigma = np.array([su, su, sw])
        else:
            self.sigma = np.asarray(sigma, dtype=float).reshape(3)
            if np.any(self.sigma < 0) or not np.all(np.isfinite(self.sigma)):
                raise InputError(f"Dryden intensities must be finite and >= 0, got {sigma!r}")
        self.level, self.altitude, self.airspeed, self.heading, self.seed = level, altitude, speed, heading, seed
        self.sample_rate = float(sample_rate)
        self._dt = 1.0 / self.sample_rate
        self._rng = np.random.default_rng(seed)
        self._samples = np.zeros((1, 3))  # along, across, up, at k / sample_rate
        self._filters = [self._discrete(axis) for axis in range(3)]
        self._states = [self._stationary_draw(axis) for axis in range(3)]
        self._samples[0] = [self._output(axis, self._states[axis]) for axis in range(3)]

    def psd(self, axis: int, omega: np.ndarray) -> np.ndarray:
        """The specified one-sided spectrum of component ``axis`` (0 u, 1 v, 2 w), (m/s)^2 / (rad/s)."""
        L, V, s = self.lengths[axis], self.airspeed, self.sigma[axis]
        x = (L * np.asarray(omega, dtype=float) / V) ** 2
        if axis == 0:
            return s**2 * (2 * L / (math.pi * V)) / (1 + x)
        return s**2 * (L / (math.pi * V)) * (1 + 3 * x) / (1 + x) ** 2

    # the forming filters as linear SDEs dx = A x dt + B dW (unit white noise), y = C x
    def _continuous(self, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        L, V, s = self.lengths[axis], self.airspeed, self.sigma[axis]
        T = L / V
        # a one-sided PSD Phi(w) = |H(iw)|^2 / pi for unit-intensity white noise (two-sided 1)
        if axis == 0:
            k = s * math.sqrt(2 * L / V)  # |H|^2 / pi = Phi_u
            return np.array([[-1 / T]]), np.array([[k / T]]), np.array([[1.0]])
        k = s * math.sqrt(L / V)
        A = np.array([[0.0, 1.0], [-1 / T**2, -2 / T]])
        B = np.array([[0.0], [1.0]])
        C = np.array([[k / T**2, k * math.sqrt(3) * T / T**2]])
        return A, B, C

    def _discrete(self, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        A, B, C = self._continuous(axis)
        n = A.shape[0]
        # Van Loan: exp([[-A, B B^T], [0, A^T]] dt) gives Phi = exp(A dt) and Q = Phi int e^{As} BB^T e^{A^T s} ds
        M = np.zeros((2 * n, 2 * n))
        M[:n, :n], M[:n, n:], M[n:, n:] = -A, B @ B.T, A.T
        E = _expm(M * self._dt)
        Phi = E[n:, n:].T
        Q = Phi @ E[:n, n:]
        Q = 0.5 * (Q + Q.T)
        P = _lyapunov_stationary(A, B)
        return Phi, np.linalg.cholesky(Q + 1e-300 * np.eye(n)), C, np.linalg.cholesky(P + 1e-300 * np.eye(n))

    def _stationary_draw(self, axis: int) -> np.ndarray:
        _, _, _, Lp = self._filters[axis]
        return Lp @ self._rng.standard_normal(Lp.shape[0])

    def _output(self, axis: int, x: np.ndarray) -> float:
        return float((self._filters[axis][2] @ x)[0])

    def _extend(self, upto: int) -> None:
        """Generate samples up to index ``upto`` in fixed blocks, so that the series is the same
        whatever the pattern of queries (the random stream is drawn in one order)."""
        block = int(self.sample_rate * 10)  # 10 s
        parts = [self._samples]
        have = len(self._samples)
        while have <= upto:
            new = np.empty((block, 3))
            for axis in range(3):
                Phi, Lq, C, _ = self._filters[axis]
                noise = self._rng.standard_normal((block, Lq.shape[0])) @ Lq.T
                new[:, axis], self._states[axis] = _recursion(Phi, C[0], self._states[axis], noise)
            parts.append(new)
            have += block
        if len(parts) > 1:
            self._samples = np.concatenate(parts, axis=0)

    def components(self, times: np.ndarray) -> np.ndarray:
        """(T, 3) along-wind, across-wind and vertical turbulence at ``times`` (s, >= 0)."""
        t = np.maximum(np.asarray(times, dtype=float), 0.0) * self.sample_rate
        k = np.floor(t).astype(np.int64)
        self._extend(int(k.max()) + 1 if k.size else 1)
        frac = (t - k)[:, None]
        return self._samples[k] * (1 - frac) + self._samples[k + 1] * frac

    def sample(self, times: np.ndarray) -> np.ndarray:
        c = self.components(times)
        ch, sh = math.cos(self.heading), math.sin(self.heading)
        return np.stack([ch * c[:, 0] - sh * c[:, 1], sh * c[:, 0] + ch * c[:, 1], c[:, 2]], axis=1)


def _recursion(Phi: np.ndarray, C: np.ndarray, x0: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """y_k = C x_k with x_k = Phi x_(k-1) + noise_k, in Python floats (fast for 1 or 2 states)."""
    out = np.empty(len(noise))
    if len(x0) == 1:
        a, c, x = float(Phi[0, 0]), float(C[0]), float(x0[0])
        for k, (e,) in enumerate(noise.tolist()):
            x = a * x + e
            out[k] = c * x
        return out, np.array([x])
    (a, b), (cc, d) = Phi.tolist()
    c0, c1 = float(C[0]), float(C[1])
    x, y = float(x0[0]), float(x0[1])
    for k, (e0, e1) in enumerate(noise.tolist()):
        x, y = a * x + b * y + e0, cc * x + d * y + e1
        out[k] = c0 * x + c1 * y
    return out, np.array([x, y])


def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring with a Taylor series (small matrices)."""
    norm = np.abs(M).sum(axis=1).max()
    j = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    A = M / 2**j
    E = np.eye(len(M))
    term = np.eye(len(M))
    for k in range(1, 30):
        term = term @ A / k
        E = E + term
    for _ in range(j):
        E = E @ E
    return E


def _lyapunov_stationary(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """P with A P + P A^T + B B^T = 0 (the stationary state covariance)."""
    n = A.shape[0]
    K = np.kron(np.eye(n), A) + np.kron(A, np.eye(n))
    return np.linalg.solve(K, -(B @ B.T).reshape(-1)).reshape(n, n)


@dataclass
class Wind:
    """The air's velocity (E-frame, m/s): the sum of the parts, scaled by the shear law."""

    mean: np.ndarray = field(default_factory=lambda: np.zeros(3))
    steps: Sequence[Step] = ()
    ramps: Sequence[Ramp] = ()
    gusts: Sequence[Gust] = ()
    turbulence: Dryden | None = None
    shear_exponent: float = 0.0  # alpha of the power law (about 0.14 over open ground); 0: uniform
    reference_height: float = 10.0  # m, where the parts above hold

    def __post_init__(self) -> None:
        self.mean = _vec3(self.mean, "wind mean")
        parts: list[Ramp | Gust] = [*self.ramps, *self.gusts]
        for part in parts:
            if not (math.isfinite(part.duration) and part.duration > 0):
                raise InputError(f"wind ramps and gusts need a positive duration, got {part.duration!r}")
        if not (math.isfinite(self.reference_height) and self.reference_height > 0):
            raise InputError(f"wind shear reference_height must be positive (m), got {self.reference_height!r}")
        if not math.isfinite(self.shear_exponent) or abs(self.shear_exponent) > 1:
            raise InputError(f"wind shear exponent must lie in [-1, 1], got {self.shear_exponent!r}")

    @classmethod
    def constant(cls, velocity) -> Wind:
        return cls(mean=_vec3(velocity, "wind"))

    @property
    def is_calm(self) -> bool:
        return not (np.any(self.mean) or self.steps or self.ramps or self.gusts or self.turbulence is not None)

    def sample(self, times: np.ndarray) -> np.ndarray:
        """(T, 3) wind at the reference height at ``times``."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        out = np.broadcast_to(self.mean, (t.size, 3)).copy()
        for s in self.steps:
            out += (t >= s.time)[:, None] * s.velocity
        for r in self.ramps:
            out += np.clip((t - r.start) / r.duration, 0.0, 1.0)[:, None] * r.velocity
        for g in self.gusts:
            phase = (t - g.start) / g.duration
            inside = (phase >= 0) & (phase <= 1)
            out += np.where(inside, 0.5 * (1 - np.cos(2 * np.pi * phase)), 0.0)[:, None] * g.velocity
        if self.turbulence is not None:
            out += self.turbulence.sample(t)
        return out

    def stage_samples(self, t0: float, dt: float, n_steps: int, starts: np.ndarray | None = None) -> np.ndarray:
        """(n_steps, 3, 3): the wind at the start, middle and end of each step from t0 (steps of dt
        starting at ``starts``, when given)."""
        if starts is None:
            starts = t0 + np.arange(n_steps) * dt
        times = np.stack([starts, starts + 0.5 * dt, starts + dt], axis=1).reshape(-1)
        return self.sample(times).reshape(len(starts), 3, 3)


CALM = Wind()


def as_wind(value) -> Wind | None:
    """None, a Wind, or a constant (wx, wy, wz) given as a sequence."""
    if value is None:
        return None
    if isinstance(value, Wind):
        return None if value.is_calm else value
    return Wind.constant(value)


def combine(winds: Sequence[Wind]) -> Wind | None:
    """One wind of several (means added, steps, ramps and gusts kept; at most one turbulence)."""
    parts = [w for w in winds if w is not None and not w.is_calm]
    if not parts:
        return None
    turbulence = [w.turbulence for w in parts if w.turbulence is not None]
    if len(turbulence) > 1:
        raise InputError("give at most one Dryden turbulence (--wind dryden:LEVEL once)")
    return Wind(
        mean=np.sum([w.mean for w in parts], axis=0),
        steps=[s for w in parts for s in w.steps],
        ramps=[r for w in parts for r in w.ramps],
        gusts=[g for w in parts for g in w.gusts],
        turbulence=turbulence[0] if turbulence else None,
        shear_exponent=parts[0].shear_exponent,
        reference_height=parts[0].reference_height,
    )


def describe(wind: Wind | None) -> str:
    """One line: what the air does."""
    if wind is None or wind.is_calm:
        return "still air"
    out = []
    if np.any(wind.mean):
        out.append(f"mean [{', '.join(f'{x:g}' for x in wind.mean)}] m/s")
    for name, items in (("step", wind.steps), ("ramp", wind.ramps), ("gust", wind.gusts)):
        if items:
            out.append(f"{len(items)} {name}{'s' if len(items) > 1 else ''}")
    if wind.turbulence is not None:
        t = wind.turbulence
        out.append(f"Dryden {t.level or 'custom'} turbulence (sigma {', '.join(f'{s:.2f}' for s in t.sigma)} m/s, "
                   f"seed {t.seed})")
    if wind.shear_exponent:
        out.append(f"shear exponent {wind.shear_exponent:g} about {wind.reference_height:g} m")
    return ", ".join(out)


def wind_from_spec(spec: WindSpec, *, seed: int = 0) -> Wind:
    """The Wind of a validated ``wind`` section (mjrotor.model.schema.wind)."""
    t = spec.turbulence
    mean = np.asarray(spec.mean, dtype=float)
    turbulence = None
    if t is not None:
        heading = math.atan2(mean[1], mean[0]) if np.any(mean[:2]) else 0.0
        turbulence = Dryden(t.level, altitude=t.altitude, airspeed=t.airspeed, heading=heading, seed=seed)
    return Wind(
        mean=mean,
        steps=[Step(s.time, np.asarray(s.velocity, dtype=float)) for s in spec.steps],
        ramps=[Ramp(r.start, r.duration, np.asarray(r.velocity, dtype=float)) for r in spec.ramps],
        gusts=[Gust(g.start, g.duration, np.asarray(g.velocity, dtype=float)) for g in spec.gusts],
        turbulence=turbulence,
        shear_exponent=0.0 if spec.shear is None else spec.shear.exponent,
        reference_height=10.0 if spec.shear is None else spec.shear.reference_height,
    )


def load_wind_file(path: str | Path, *, seed: int = 0) -> Wind:
    """A wind from a YAML file holding a ``wind`` section (errors: file:line: field: what was expected)."""
    lines: dict = {}
    try:
        data, lines = read_yaml_file(Path(path))
        spec = validate(WindSpec, data, lines)
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except (FieldProblem, SpecError) as exc:
        line = exc.line if exc.line is not None else line_of(lines, exc.path)
        where = f"{path}:{line}" if line is not None else str(path)
        field = f" {exc.path}:" if exc.path else ""
        raise InputError(f"{where}:{field} {exc.message}") from None
    return wind_from_spec(spec, seed=seed)


def parse_wind_argument(text: str, *, seed: int = 0, altitude: float = 10.0) -> Wind:
    """``--wind 3,0,0`` (a constant, m/s), ``--wind dryden:moderate[,mean_x,mean_y,mean_z]``,
    ``--wind FILE.yaml`` (a wind section: mean, steps, ramps, gusts, turbulence, shear), or a wind
    section as JSON text (how a sweep point carries one)."""
    raw = text.strip()
    if raw.lower().endswith((".yaml", ".yml")):
        return load_wind_file(raw, seed=seed)
    if raw.startswith("{"):
        try:
            spec = validate(WindSpec, json.loads(raw))
        except (ValueError, FieldProblem) as exc:
            raise InputError(f"wind {raw[:60]!r}: {getattr(exc, 'message', exc)}") from None
        return wind_from_spec(spec, seed=seed)
    if raw.lower().startswith("dryden"):
        _, _, rest = raw.partition(":")
        parts = [p.strip() for p in rest.split(",") if p.strip()] if rest else ["moderate"]
        level = parts[0].lower()
        if level not in DRYDEN_W20:
            known = ", ".join(DRYDEN_W20)
            raise InputError(f"--wind {text!r}: unknown Dryden turbulence level {parts[0]!r}; expected one of {known}")
        mean = np.zeros(3)
        if len(parts) > 1:
            if len(parts) != 4:
                raise InputError(f"--wind {text!r}: expected dryden:LEVEL or dryden:LEVEL,wx,wy,wz")
            mean = _parse_numbers(parts[1:], text)
        heading = math.atan2(mean[1], mean[0]) if np.any(mean[:2]) else 0.0
        return Wind(mean=mean, turbulence=Dryden(level, altitude=altitude, heading=heading, seed=seed))
    parts = [p.strip() for p in raw.split(",")]
    if len(parts) != 3:
        raise InputError(f"--wind {text!r}: expected wx,wy,wz in m/s (E-frame) or dryden:light|moderate|severe")
    return Wind.constant(_parse_numbers(parts, text))


def _parse_numbers(parts: list[str], text: str) -> np.ndarray:
    try:
        values = np.array([float(p) for p in parts])
    except ValueError:
        raise InputError(f"--wind {text!r}: expected numbers (m/s)") from None
    if not np.all(np.isfinite(values)):
        raise InputError(f"--wind {text!r}: expected finite numbers (m/s)")
    return values
