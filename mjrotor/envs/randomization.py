"""Domain randomisation: a small spec, validated, and draws reproducible from a seed.

A spec maps a parameter to a range ``(low, high)``:

* ``mass``, ``inertia``: factors on the airframe's mass and on its inertia tensor (one factor per
  principal axis, drawn independently);
* ``b``, ``d``: factors on each rotor's thrust and drag coefficients (per rotor; Gamma_B follows);
* ``motor_time_constant``: a factor on each rotor's time constants (spin-up and spin-down alike);
* ``wind``: the speed of a steady horizontal wind, m/s, in a direction drawn uniformly.

Draws use a counter-based generator (splitmix64 of the world's key, the episode number and the
draw's slot; compiled into the step: :func:`mjrotor.envs.kernel.reset_world`): world i of a vector
environment seeded s has key s + i, so B single environments seeded s, s + 1, ... draw the same
numbers as the vector environment's worlds, with no generator object per world.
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

    def table(self, keys: tuple[str, ...]) -> np.ndarray:
        """(len(keys), 3): per parameter (1 if randomised else 0, low, high), the compiled draws' form."""
        out = np.zeros((len(keys), 3))
        for i, key in enumerate(keys):
            if key in self.ranges:
                out[i] = (1.0, *self.ranges[key])
        return out
