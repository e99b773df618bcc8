"""Linear least squares with standard errors that survive correlated residuals, and term selection.

The residuals of a flight log are not independent from sample to sample (vibration, a filtered
signal, model error that varies slowly), so the textbook standard error sigma^2 (X^T X)^-1 would
be far too small. The standard errors here are a delete-a-block jackknife: the training rows are
cut into ``BLOCKS`` contiguous blocks in time, the fit is repeated without each, and
SE^2 = (G - 1) / G sum_g (theta_(g) - mean)^2. Each block's normal equations (X_g^T X_g, X_g^T y_g)
are formed once, so the G refits cost nothing beside the first; the columns are scaled to unit
RMS and the small system solved by an SVD (numpy's ``lstsq``), so coefficients of very different
sizes are solved alike and a column the data cannot tell from the others gets no wild value.

:func:`select` drops, one at a time, the optional term the data support least (an estimate
below zero, where the physics wants it >= 0, or within ``T_MIN`` standard errors of zero) and
refits, until every optional term left is positive and significant.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

BLOCKS = 20
T_MIN = 3.0  # an optional term whose estimate is within this many standard errors of 0 is dropped


@dataclass
class Fit:
    names: list[str]
    value: np.ndarray  # (p,)
    se: np.ndarray  # (p,) jackknife standard errors
    correlation: np.ndarray  # (p, p) of the estimates (jackknife)
    rms: float  # RMS residual over the rows fitted
    dropped: dict[str, tuple[float, float, str]] = field(default_factory=dict)  # name -> (estimate, se, why)

    def get(self, name: str, default: float = 0.0) -> float:
        return float(self.value[self.names.index(name)]) if name in self.names else default

    def se_of(self, name: str) -> float:
        return float(self.se[self.names.index(name)]) if name in self.names else float("nan")


RCOND = 1e-12  # singular values of the scaled normal matrix below this (relative) are dropped


def _solve(A: np.ndarray, c: np.ndarray) -> np.ndarray:
    """theta of the normal equations A theta = c, columns scaled to a unit diagonal."""
    d = np.sqrt(np.diag(A))
    d[d == 0] = 1.0
    theta, *_ = np.linalg.lstsq(A / np.outer(d, d), c / d, rcond=RCOND)
    return theta / d


def fit(X: np.ndarray, y: np.ndarray, names: list[str], blocks: np.ndarray | None = None,
        jackknife: bool = True) -> Fit:
    """Least squares of y ~ X theta; ``blocks`` (n,) labels the rows' time blocks for the
    jackknife (default: BLOCKS equal runs of rows); ``jackknife=False``: no standard errors."""
    n, p = X.shape
    if blocks is None:
        blocks = np.minimum((np.arange(n) * BLOCKS) // max(n, 1), BLOCKS - 1)
    labels = np.unique(blocks) if jackknife else np.zeros(1)
    if jackknife:
        parts = [(X[blocks == g], y[blocks == g]) for g in labels]
        grams = np.array([Xg.T @ Xg for Xg, _ in parts])
        rhs = np.array([Xg.T @ yg for Xg, yg in parts])
        A, c = grams.sum(axis=0), rhs.sum(axis=0)
    else:
        A, c = X.T @ X, X.T @ y
    theta = _solve(A, c)
    resid = y - X @ theta
    G = len(labels)
    if jackknife and G >= 3:
        reps = np.array([_solve(A - grams[i], c - rhs[i]) for i in range(G)])
        dev = reps - reps.mean(axis=0)
        cov = (G - 1) / G * dev.T @ dev
    else:
        cov = np.full((p, p), np.nan)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    return Fit(list(names), theta, se, corr, float(np.sqrt(np.mean(resid * resid))) if n else float("nan"))


def select(X: np.ndarray, y: np.ndarray, names: list[str], required: set[str],
           blocks: np.ndarray | None = None) -> Fit:
    """Fit, then drop the optional terms the data do not support, one at a time (see the module)."""
    keep = list(range(len(names)))
    dropped: dict[str, tuple[float, float, str]] = {}
    while True:
        result = fit(X[:, keep], y, [names[i] for i in keep], blocks)
        worst, worst_score, why = None, np.inf, ""
        for j, i in enumerate(keep):
            if names[i] in required:
                continue
            v, s = result.value[j], result.se[j]
            score = v / s if s > 0 else (np.inf if v > 0 else -np.inf)
            if v < 0 or score < T_MIN:
                if score < worst_score:
                    worst, worst_score = j, score
                    why = "negative" if v < 0 else "not distinguishable from 0"
        if worst is None:
            result.dropped = dropped
            return result
        i = keep.pop(worst)
        dropped[names[i]] = (float(result.value[worst]), float(result.se[worst]), why)
