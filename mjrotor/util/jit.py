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
    """The threads a parallel kernel called from this thread uses now (1 without numba)."""
    return int(_numba.get_num_threads()) if _numba is not None else 1


class _PythonCallback:
    """A Python function as a C callback (ctypes), for when numba is absent: ``.address`` as numba's."""

    def __init__(self, fn: Callable[..., None]) -> None:
        import ctypes

        kind = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p)
        self._c = kind(lambda m, d, sim, block: fn(m or 0, d or 0, sim, block or 0))
        self.address = ctypes.cast(self._c, ctypes.c_void_p).value


class _Callback:
    """A numba ``@cfunc`` made (compiled, or read from numba's cache) when its address is first asked for."""

    def __init__(self, fn: Callable[..., None]) -> None:
        self.fn = fn
        self._compiled: Any = None
        self._address = 0

    @property
    def address(self) -> int:
        if not self._address:
            types = _numba.types
            sig = types.void(types.voidptr, types.voidptr, types.intc, types.voidptr)
            self._compiled = _numba.cfunc(sig, cache=True, error_model="numpy")(self.fn)
            self._address = int(self._compiled.address)
        return self._address


def batch_callback(fn: Callable[..., None]) -> Any:
    """``fn(m, d, sim, block)`` as the C function ``void f(const mjModel*, mjData*, int, void*)`` that
    MuJoCo's batch runs on each simulation (``mjb_apply``): a numba ``@cfunc``, cached, made at its
    first use; ``.address`` is its address. The pointers arrive as ``void*``: :func:`address`
    turns them into integers."""
    if _numba is None:
        return _PythonCallback(fn)
    return _Callback(fn)


# --- memory that numpy does not own: MuJoCo's structs, reached from compiled code by address ------
def _view(kind: Any, address: int, shape: Any):
    import math

    import numpy as np

    dims = (shape,) if isinstance(shape, int) else tuple(shape)
    return np.ctypeslib.as_array((kind * max(math.prod(dims), 1)).from_address(address))[: math.prod(dims)].reshape(
        dims)


def address_of_double(address: int, shape: Any):
    """The float64 values at byte ``address`` as a (writable) array of ``shape`` (an int or a
    tuple): a view, not a copy."""
    import ctypes

    return _view(ctypes.c_double, address, shape)


def address_of_int(address: int, shape: Any):
    """The int32 values at byte ``address`` as an array view of ``shape``."""
    import ctypes

    return _view(ctypes.c_int32, address, shape)


def address_of_int64(address: int, shape: Any):
    """The int64 values at byte ``address`` as an array view of ``shape``."""
    import ctypes

    return _view(ctypes.c_int64, address, shape)


def address(pointer) -> int:
    """A C pointer (a ``void*`` argument of a compiled callback) as its address, an integer."""
    return int(pointer)


def call_c(function: int, a: int, b: int) -> None:
    """Call the C function ``void f(void*, void*)`` at address ``function`` with the addresses
    ``a`` and ``b`` (e.g. ``mj_step(m, d)``). Compiled, this is a plain call through the pointer
    (an address that is an argument, not a constant, so that the caller's machine code is cached)."""
    import ctypes

    ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(function)(a, b)


if _numba is not None:
    from numba import types as _types
    from numba.core import cgutils as _cgutils
    from numba.extending import intrinsic as _intrinsic
    from numba.extending import overload as _overload

    @_intrinsic
    def _call_c(typingctx, function, a, b):
        def codegen(context, builder, signature, args):
            from llvmlite import ir

            fnty = ir.FunctionType(ir.VoidType(), [_cgutils.voidptr_t, _cgutils.voidptr_t])
            fn = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(fn, [builder.inttoptr(args[1], _cgutils.voidptr_t),
                              builder.inttoptr(args[2], _cgutils.voidptr_t)])
            return context.get_dummy_value()

        return _types.void(_types.int64, _types.int64, _types.int64), codegen

    def _typed_pointer(element):
        @_intrinsic
        def cast(typingctx, address):
            def codegen(context, builder, signature, args):
                return builder.inttoptr(args[0], context.get_value_type(_types.CPointer(element)))

            return _types.CPointer(element)(_types.int64), codegen

        return cast

    _f64ptr = _typed_pointer(_types.float64)
    _i32ptr = _typed_pointer(_types.int32)
    _i64ptr = _typed_pointer(_types.int64)

    @_intrinsic
    def _ptrtoint(typingctx, pointer):
        def codegen(context, builder, signature, args):
            return builder.ptrtoint(args[0], context.get_value_type(_types.int64))

        return _types.int64(pointer), codegen

    @_overload(address)
    def _address(pointer):
        return lambda pointer: _ptrtoint(pointer)  # type: ignore[call-arg]

    @_overload(address_of_int64)
    def _address_of_int64(address, shape):
        return lambda address, shape: _numba.carray(_i64ptr(address), shape)

    @_overload(call_c)
    def _call_c_overload(function, a, b):
        return lambda function, a, b: _call_c(function, a, b)  # type: ignore[call-arg]

    @_overload(address_of_double)
    def _address_of_double(address, shape):
        return lambda address, shape: _numba.carray(_f64ptr(address), shape)

    @_overload(address_of_int)
    def _address_of_int(address, shape):
        return lambda address, shape: _numba.carray(_i32ptr(address), shape)
