"""Noise processes of the sensor models, each a few lines, all drawn from one numpy Generator.

Discrete forms at a sample period T (rate f = 1/T):

* white noise of density N (unit/sqrt(Hz)): sigma = N sqrt(f) per sample;
* bias random walk of density K (unit/s/sqrt(Hz)): b_{k+1} = b_k + K sqrt(T) w_k;
* first-order Gauss-Markov of steady-state sigma s and correlation time tau (exact):
  x_{k+1} = a x_k + s sqrt(1 - a^2) w_k, a = exp(-T / tau), x_0 ~ N(0, s^2);
* scale factor and misalignment: y = (I + S + M) x, S = diag(s_i), M off-diagonal, drawn at
  turn-on; a constant bias b_0 ~ N(0, turn-on^2) drawn at turn-on;
* saturation at +-range, then quantisation to the resolution (round to the nearest step).

:func:`allan_deviation` is the overlapping Allan deviation, for checking the processes.
"""

from __future__ import annotations

import numpy as np

from ..model.schema.sensors import InertialAxis

NORMAL_BLOCK = 4096  # rows of normals drawn at once by an inertial sensor


class Normals:
    """Rows of ``width`` standard normals from ``rng``, drawn ahead in blocks of ``NORMAL_BLOCK``
    rows: the same numbers whether the samples come one at a time or many at once (a sensor sampled
    in the chunks of a flight, however long they are)."""

    def __init__(self, rng: np.random.Generator, width: int) -> None:
        self.rng, self.width = rng, int(width)
        self._rows = np.empty((0, self.width))
        self._next = 0

    @property
    def left(self) -> int:
        """Rows drawn and not taken yet (the next draw from the generator comes after them)."""
        return len(self._rows) - self._next

    def take(self, n: int) -> np.ndarray:
        """The next n rows (n, width)."""
        if self._next + n > len(self._rows):
            blocks = [self._rows[self._next :]]
            have = len(blocks[0])
            while have < n:
                blocks.append(self.rng.standard_normal((NORMAL_BLOCK, self.width)))
                have += NORMAL_BLOCK
            self._rows, self._next = np.concatenate(blocks), 0
        out = self._rows[self._next : self._next + n]
        self._next += n
        return out


def random_walk(normals: np.ndarray, density: float, rate: float, start: np.ndarray) -> np.ndarray:
    """Samples of a random walk of ``density`` (unit/s/sqrt(Hz)) from ``start`` (the value before
    the first sample), (n, dim), one step per row of standard ``normals`` (n, dim), added in order."""
    steps = normals * (density / np.sqrt(rate))
    return np.cumsum(np.concatenate([np.asarray(start, dtype=float)[None], steps]), axis=0)[1:]


def gauss_markov(normals: np.ndarray, sigma: np.ndarray, tau: float, rate: float, start: np.ndarray) -> np.ndarray:
    """Samples of a first-order Gauss-Markov process (exact discretisation) after ``start``, one
    drive per row of standard ``normals`` (n, dim)."""
    a = float(np.exp(-1.0 / (rate * tau)))
    drive = normals * (np.asarray(sigma) * np.sqrt(1.0 - a * a))
    out = np.empty(drive.shape)
    x = np.asarray(start, dtype=float)
    for k in range(drive.shape[0]):
        x = a * x + drive[k]
        out[k] = x
    return out


def saturate_quantise(x: np.ndarray, full_scale: float, resolution: float) -> np.ndarray:
    """Clip to +-full_scale, then round to the nearest multiple of ``resolution`` (0: no rounding)."""
    y = np.minimum(np.maximum(x, -full_scale), full_scale)
    if resolution > 0:
        y = np.rint(y / resolution) * resolution
    return y


class InertialErrors:
    """The error model of a three-axis accelerometer or gyro (mjrotor.model.schema.sensors.InertialAxis),
    sampled at ``rate`` Hz; the turn-on draws happen here, the walk continues across calls."""

    def __init__(self, spec: InertialAxis, rate: float, rng: np.random.Generator, enabled: bool = True) -> None:
        self.spec, self.rate, self.rng, self.enabled = spec, float(rate), rng, enabled
        if enabled:
            self.bias0 = rng.standard_normal(3) * spec.bias_turn_on
            scale = rng.standard_normal(3) * spec.scale_factor
            mis = rng.standard_normal((3, 3)) * spec.misalignment
            np.fill_diagonal(mis, 0.0)
            self.matrix = np.eye(3) + np.diag(scale) + mis
        else:
            self.bias0 = np.zeros(3)
            self.matrix = np.eye(3)
        self.walk = np.zeros(3)  # the random-walk part of the bias now
        self._walk_step = spec.bias_random_walk / np.sqrt(self.rate)
        self._white = spec.noise_density * np.sqrt(self.rate)
        self.normals = Normals(rng, 6)  # per sample: 3 for the walk, 3 for the white noise

    @property
    def bias(self) -> np.ndarray:
        """The total bias now (turn-on plus walk)."""
        return self.bias0 + self.walk

    def one(self, truth: np.ndarray) -> np.ndarray:
        """The measurement of one true value (3,): :meth:`apply` of one row, with less overhead."""
        if not self.enabled:
            return truth.copy()
        z = self.normals.take(1)[0]
        self.walk = self.walk + z[:3] * self._walk_step
        y = self.matrix @ truth + self.bias0 + self.walk + z[3:] * self._white
        return saturate_quantise(y, self.spec.range, self.spec.resolution)

    def apply(self, truth: np.ndarray) -> np.ndarray:
        """Measurements of the true values (n, 3), in order: the numbers :meth:`one` gives them one by one."""
        truth = np.atleast_2d(np.asarray(truth, dtype=float))
        if not self.enabled:
            return truth.copy()
        s = self.spec
        z = self.normals.take(truth.shape[0])
        walk = np.cumsum(np.concatenate([self.walk[None], z[:, :3] * self._walk_step]), axis=0)[1:]
        self.walk = walk[-1].copy()
        scaled = np.array([self.matrix @ t for t in truth]).reshape(-1, 3)  # the product of one(), row by row
        y = scaled + self.bias0 + walk + z[:, 3:] * self._white
        return saturate_quantise(y, s.range, s.resolution)


def allan_deviation(x: np.ndarray, rate: float, taus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Overlapping Allan deviation of a rate signal ``x`` (n,) sampled at ``rate`` Hz at averaging
    times near ``taus`` (s; rounded to whole samples): (taus used, sigma(tau))."""
    x = np.asarray(x, dtype=float)
    theta = np.concatenate([[0.0], np.cumsum(x)]) / rate  # the integral
    n = x.size
    out_t, out_s = [], []
    for tau in taus:
        m = int(round(tau * rate))
        if m < 1 or 2 * m >= n:
            continue
        d = theta[2 * m :] - 2.0 * theta[m:-m] + theta[: -2 * m]
        t = m / rate
        out_t.append(t)
        out_s.append(np.sqrt(np.mean(d * d) / (2.0 * t * t)))
    return np.array(out_t), np.array(out_s)
