"""Domain randomisation: a small spec, validated, and draws reproducible from a seed.

A spec maps a parameter to a range ``(low, high)``:

* ``mass``, ``inertia``: factors on the airframe's mass and on its inertia tensor (one factor per
  principal axis, drawn independently);
* ``b``, ``d``: factors on each rotor's thrust and drag coefficients (per rotor; Gamma_B follows);
* ``motor_time_constant``: a factor on each rotor's time constants (spin-up and spin-down alike);
* ``wind``: the speed of a steady horizontal wind, m/s, in a direction drawn uniformly.

Draws use a counter-based generator (splitmix64 of the world's key, the episode number and the
draw's slot): world i of a vector environment seeded s has key s + i, so B single environments
seeded s, s + 1, ... draw the same numbers as the vector environment's worlds, with no generator
object per world and no loop over worlds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..util.errors import InputError
from ..util.suggest import suggest

FACTORS = ("mass", "inertia", "b", "d", "motor_time_constant")
KEYS = (*FACTORS, "wind")
FACTOR_RANGE = (0.1, 10.0)  # the factors a range may reach
MAX_WIND = 50.0  # m/s, a storm
MASK64 = np.uint64(0xFFFFFFFFFFFFFFFF)


@dataclass(frozen=True)
class Randomization:
    """Validated ranges (low, high) per parameter; a parameter not given is not randomised."""

    ranges: dict[str, tuple[float, float]]

    @classmethod
    def parse(cls, spec: Mapping | None, where: str = "randomize") -> Randomization:
        if spec is None:
            return cls({})
        if isinstance(spec, Randomization):
            return spec
        if not isinstance(spec, Mapping):
            raise InputError(f"{where}: expected a mapping of parameter -> (low, high), got {type(spec).__name__}")
        ranges = {}
        for key, value in spec.items():
            if key not in KEYS:
                raise InputError(f"{where}: unknown parameter {key!r}{suggest(str(key), KEYS)}; expected one of "
                                 f"{', '.join(KEYS)}")
            try:
                if isinstance(value, (str, bytes, Mapping)) or any(isinstance(x, (bool, complex)) for x in value):
                    raise TypeError(value)
                low, high = (float(x) for x in value)
            except (TypeError, ValueError):
                raise InputError(f"{where}.{key}: expected a pair (low, high) of numbers, got {value!r}") from None
            if not (math.isfinite(low) and math.isfinite(high)):
                raise InputError(f"{where}.{key}: expected finite numbers, got ({low}, {high})")
            if low > high:
                raise InputError(f"{where}.{key}: low {low:g} is greater than high {high:g}")
            if key in FACTORS and low <= 0.0:
                raise InputError(f"{where}.{key}: factors must be > 0, got low {low:g}")
            if key in FACTORS and not (FACTOR_RANGE[0] <= low and high <= FACTOR_RANGE[1]):
                lo, hi = FACTOR_RANGE
                raise InputError(f"{where}.{key}: factors in [{lo:g}, {hi:g}] (a tenfold change either way keeps every "
                                 f"world's dynamics finite), got ({low:g}, {high:g})")
            if key == "wind" and low < 0.0:
                raise InputError(f"{where}.wind: a wind speed is >= 0 m/s, got low {low:g}")
            if key == "wind" and high > MAX_WIND:
                raise InputError(f"{where}.wind: at most {MAX_WIND:g} m/s, got high {high:g}")
            ranges[key] = (low, high)
        return cls(ranges)

    def as_dict(self) -> dict[str, list[float]]:
        return {k: list(v) for k, v in self.ranges.items()}


_GOLDEN, _MIX1, _MIX2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)


def _splitmix(x: np.ndarray) -> np.ndarray:
    """splitmix64 (Steele, Lea, Flood 2014) on uint64 arrays: a well-mixed 64-bit hash (wrapping;
    the caller holds ``np.errstate(over="ignore")``)."""
    z = x + _GOLDEN
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


def uniforms(keys: np.ndarray, episodes: np.ndarray, n: int) -> np.ndarray:
    """(M, n) numbers uniform in [0, 1): draw j of the episode ``episodes[m]`` of world key ``keys[m]``."""
    with np.errstate(over="ignore"):
        k = _splitmix(np.asarray(keys, dtype=np.uint64))
        h = _splitmix(k ^ _splitmix(np.asarray(episodes, dtype=np.uint64)))
        z = _splitmix(h[:, None] + np.arange(n, dtype=np.uint64)[None, :])
    return (z >> _S11).astype(np.float64) * (1.0 / 9007199254740992.0)


def between(u: np.ndarray, low, high) -> np.ndarray:
    return low + (high - low) * u
