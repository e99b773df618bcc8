"""Uniform time grids over a log's continuous stretches, and a zero-phase low-pass on them.

Real logs have jittered timestamps and gaps. :func:`segments` cuts a log where a step is longer
than ``GAP_FACTOR`` times the median step; :func:`uniform_grid` lays a grid of the median step
over each stretch. :func:`lowpass` is a windowed-sinc FIR filter run forwards over a stretch
(symmetric taps: no phase shift), its first and last half-lengths dropped; a linear model
y = X theta stays exact under it (filter y and every column of X alike), so filtering takes out
vibration without biasing a fit.
"""

from __future__ import annotations

import numpy as np

GAP_FACTOR = 5.0


def segments(t: np.ndarray, gap_factor: float = GAP_FACTOR) -> list[slice]:
    """The runs of samples with no step longer than ``gap_factor`` times the median step."""
    dt = np.diff(t)
    if dt.size == 0:
        return [slice(0, len(t))]
    median = float(np.median(dt))
    cuts = np.flatnonzero(dt > gap_factor * median) + 1
    bounds = [0, *cuts.tolist(), len(t)]
    return [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b - a >= 2]


def median_step(t: np.ndarray) -> float:
    return float(np.median(np.diff(t)))


def uniform_grid(t: np.ndarray, step: float) -> np.ndarray:
    n = int(np.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    return t[0] + step * np.arange(n)


def taps(cutoff: float, step: float) -> np.ndarray | None:
    """Hamming-windowed sinc low-pass taps for ``cutoff`` Hz at a ``step`` s grid, unit DC gain;
    None when the cutoff is at or above the grid's Nyquist frequency (nothing to filter)."""
    fs = 1.0 / step
    if cutoff >= 0.5 * fs:
        return None
    half = int(np.ceil(2.0 * fs / cutoff))
    k = np.arange(-half, half + 1)
    h = np.sinc(2.0 * cutoff / fs * k) * np.hamming(2 * half + 1)
    return h / h.sum()


def lowpass(x: np.ndarray, h: np.ndarray | None) -> np.ndarray:
    """``x`` (n, ...) filtered along axis 0 with the symmetric taps ``h``, valid part only
    (n - len(h) + 1 samples, centred: the first and last len(h) // 2 samples dropped)."""
    if h is None:
        return x
    n = x.shape[0]
    m = len(h)
    if n < m:
        return x[:0]
    flat = x.reshape(n, -1)
    size = 1 << int(np.ceil(np.log2(n + m - 1)))
    H = np.fft.rfft(h, size)
    X = np.fft.rfft(flat, size, axis=0)
    y = np.fft.irfft(X * H[:, None], size, axis=0)[m - 1 : n]
    return y.reshape((n - m + 1,) + x.shape[1:])


def trimmed(n: int, h: np.ndarray | None) -> slice:
    """The samples of an n-sample stretch that :func:`lowpass` keeps."""
    if h is None:
        return slice(0, n)
    half = len(h) // 2
    return slice(half, max(half, n - half))
