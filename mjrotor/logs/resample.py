"""Series sampled at their own times, carried onto another time axis.

States interpolate linearly (quaternions: normalised linear interpolation with the sign made
continuous first); commands and rotor speeds a logger records as they change are held from the
last sample at or before each time (what the vehicle was flying on then).
"""

from __future__ import annotations

import numpy as np


def continuous_quaternions(q: np.ndarray) -> np.ndarray:
    """``q`` (T, 4) with each sign chosen to lie on the same hemisphere as the one before (q and -q
    are one rotation; interpolating across a sign flip would pass through a wrong one)."""
    q = np.array(q, dtype=float, copy=True)
    if len(q) < 2:
        return q
    flips = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
    return q * sign[:, None]


def interpolate(t_src: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` (T_src,) or (T_src, k) at ``t`` (held beyond the ends)."""
    if values.ndim == 1:
        return np.interp(t, t_src, values)
    return np.column_stack([np.interp(t, t_src, values[:, j]) for j in range(values.shape[1])])


def interpolate_quaternions(t_src: np.ndarray, q: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = interpolate(t_src, continuous_quaternions(q), t)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def hold(t_src: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The last sample at or before each ``t`` (the first sample before the first time)."""
    idx = np.clip(np.searchsorted(t_src, t, side="right") - 1, 0, len(t_src) - 1)
    return values[idx]


def increasing(t: np.ndarray, *series: np.ndarray) -> tuple[np.ndarray, ...]:
    """The samples whose time is finite and later than every sample before (duplicates and
    stamps that go back dropped), with the rows of ``series`` that go with them."""
    t = np.asarray(t, dtype=float)
    finite = np.isfinite(t)
    best = np.maximum.accumulate(np.where(finite, t, -np.inf))
    prev = np.concatenate([[-np.inf], best[:-1]])
    keep = finite & (t > prev)
    return (t[keep], *(np.asarray(s)[keep] for s in series))
