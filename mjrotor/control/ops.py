"""Two namespaces of elementwise operations, so one text of controller math serves both paths.

``SCALAR`` works on Python floats (one vehicle: a few tens of nanoseconds per operation, no
numpy call overhead); ``VECTOR`` works on numpy arrays of shape (B,) (a batch of vehicles in
one call). The operations used are exactly rounded in both (``+ - * /`` and ``sqrt``), so a
batch gives the same numbers as B single calls; ``atan2`` may differ in the last bit.
(The same idea as the ``xp`` argument of :mod:`mjrotor.physics.analytic`.)
"""

from __future__ import annotations

import math

import numpy as np


def _select(cond, a, b):
    return a if cond else b


def _law_scalar(x, k, lin, a2, half, cap):
    """Signed square-root law: sign(x) min(k |x| if |x| <= lin else sqrt(a2 (|x| - half)), cap)."""
    a = x if x >= 0.0 else -x
    v = k * a if a <= lin else math.sqrt(a2 * (a - half))
    if v > cap:
        v = cap
    return v if x >= 0.0 else -v


def _law_vector(x, k, lin, a2, half, cap):
    a = np.abs(x)
    v = np.where(a <= lin, k * a, np.sqrt(np.maximum(a2 * (a - half), 0.0)))
    v = np.minimum(v, cap)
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
