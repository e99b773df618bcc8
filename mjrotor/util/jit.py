"""Optional compilation with numba: one text of a numeric function, jitted when numba is installed.

``@njit`` compiles a module-level function with ``numba.njit(cache=True)`` (machine code cached
beside the module, so a later process does not compile it again) when numba can be imported and
``MJROTOR_NUMBA`` is not ``0``; otherwise the function stays plain Python, with the same
semantics on Python floats and lists (except that compiled code divides as numpy does: a division
by zero gives inf or nan, where Python raises; callers check the results for finiteness).
``@njit_parallel`` adds ``parallel=True`` (``prange`` runs over threads). Functions written for
this use scalar arithmetic, ``math``, loops and indexing only: numba's nopython subset, which is
also plain Python.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

_numba: Any = None
if os.environ.get("MJROTOR_NUMBA", "1") != "0":
    try:
        import numba as _numba
    except ImportError:  # numba is optional (the [rl] and [test] extras): plain Python then
        _numba = None

ENABLED = _numba is not None
if _numba is not None and "NUMBA_THREADING_LAYER" not in os.environ:
    # numba's OpenMP layer spins its idle threads and waits at a barrier that a busy machine's
    # scheduler makes long: measured on 2 loaded cores, 64 worlds ran at 31k world-steps/s on two
    # OpenMP threads against 1.0M with the workqueue layer (and 1.05M on one thread); torch's
    # updates beside it slowed ~10x. The workqueue layer (always there) does not spin.
    _numba.config.THREADING_LAYER = "workqueue"


def njit(fn: F) -> F:
    """``fn`` compiled (numba, cached) when numba is present, else ``fn`` itself."""
    if _numba is None:
        return fn
    return _numba.njit(cache=True, error_model="numpy")(fn)


def njit_inline(fn: F) -> F:
    """``fn`` compiled and inlined into its compiled callers (numba's ``inline="always"``): no call
    boundary, for small functions called many times per physics step, where a call's cost is
    like the arithmetic's. numba inlines by copying the function's IR into each call site and
    compiling it again there, so compile time grows with every copy: a large body called once
    per world and tick (the integrator, the inner loops) stays a plain :func:`njit` call, compiled
    once for all its callers (a fused step with everything inlined took ~300 s to compile cold;
    ``scripts/compile_envs.py``). Plain Python as :func:`njit` without numba."""
    if _numba is None:
        return fn
    return _numba.njit(cache=True, error_model="numpy", inline="always")(fn)


def njit_parallel(fn: F) -> F:
    """``fn`` compiled with ``parallel=True`` (its ``prange`` loops on threads), else ``fn``."""
    if _numba is None:
        return fn
    return _numba.njit(cache=True, parallel=True, error_model="numpy")(fn)


def prange(*args: int) -> range:
    """numba's ``prange`` inside compiled code; ``range`` in plain Python."""
    return range(*args)


if _numba is not None:
    prange = _numba.prange  # noqa: F811  (compiled code must see numba's own prange)


def threads() -> int:
    """The threads a parallel kernel uses (1 without numba)."""
    return int(_numba.get_num_threads()) if _numba is not None else 1
