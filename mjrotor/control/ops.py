"""Two namespaces of elementwise operations, so one text of controller math serves both paths.

``SCALAR`` works on Python floats (one vehicle: a few tens of nanoseconds per operation, no
numpy call overhead); ``VECTOR`` works on numpy arrays of shape (B,) (a batch of vehicles in
one call). The operations used are exactly rounded in both (``+ - * /`` and ``sqrt``), so a
batch gives the same numbers as B single calls; ``atan2`` may differ in the last bit.
(The same idea as the ``xp`` argument of :mod:`mjrotor.physics.analytic`.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class SqrtLaw:
    """The constants of a signed square-root law (:meth:`at`): linear with slope ``gain`` near 0,
    then sqrt(2 a (|x| - linear / 2)), which decelerates within the acceleration a; capped at ``cap``."""

    gain: float  # k, 1/s
    linear: float  # |x| up to which the law is linear: a / k^2
    twice_accel: float  # 2 a
    half_linear: float  # linear / 2 (where the square-root branch meets the line)
    cap: float  # the largest |v|

    @classmethod
    def of(cls, gain: float, accel: float, cap: float) -> SqrtLaw:
        """v(x) = k x for |x| <= a/k^2, else sign(x) sqrt(2 a (|x| - a/(2 k^2))); |v| <= cap."""
        linear = accel / (gain * gain) if gain > 0 else math.inf
        return cls(gain, linear, 2.0 * accel, 0.5 * linear, cap)


def _select(cond, a, b):
    return a if cond else b


def _law_scalar(x, law: SqrtLaw):
    """sign(x) min(k |x| if |x| <= linear else sqrt(2 a (|x| - linear / 2)), cap)."""
    a = x if x >= 0.0 else -x
    v = law.gain * a if a <= law.linear else math.sqrt(law.twice_accel * (a - law.half_linear))
    if v > law.cap:
        v = law.cap
    return v if x >= 0.0 else -v


def _law_vector(x, law: SqrtLaw):
    a = np.abs(x)
    v = np.where(a <= law.linear, law.gain * a, np.sqrt(np.maximum(law.twice_accel * (a - law.half_linear), 0.0)))
    v = np.minimum(v, law.cap)
    return np.where(x >= 0.0, v, -v)


class _Scalar:
    sqrt = staticmethod(math.sqrt)
    atan2 = staticmethod(math.atan2)
    minimum = staticmethod(min)
    maximum = staticmethod(max)
    where = staticmethod(_select)
    law = staticmethod(_law_scalar)
    batched = False


class _Vector:
    sqrt = staticmethod(np.sqrt)
    atan2 = staticmethod(np.arctan2)
    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)
    where = staticmethod(np.where)
    law = staticmethod(_law_vector)
    batched = True


SCALAR = _Scalar()
VECTOR = _Vector()
