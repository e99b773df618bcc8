"""Compilation with numba: every compiled function of mjrotor, cached on disk, its first compile announced.

Every compiled function is declared with a decorator of this module: :func:`njit`,
:func:`njit_inline`, :func:`njit_parallel` (``numba.njit``), :func:`cfunc` (``numba.cfunc``: a C
function pointer, for MuJoCo's physics callbacks) and :func:`batch_callback` (a C function that
MuJoCo's batch runs on each simulation, made at its first use), all with ``cache=True`` and numpy's error model
(a division by zero gives inf or nan, as in C; callers check results for finiteness). Functions
written for this use scalar arithmetic, ``math``, loops and indexing: numba's nopython subset.

The disk cache: numba keeps each function's machine code keyed on its module's source (a content
hash), its bytecode, the values of its closure, the argument types and the CPU, in the module's
``__pycache__`` folder, or, where that folder is not writable (a wheel in a read-only
site-packages), under the user's cache folder (``$XDG_CACHE_HOME/numba``, else ``~/.cache/numba``);
``NUMBA_CACHE_DIR`` overrides both. A later process loads the machine code instead of compiling.
numba's own key covers only the function's file, while a compiled function carries the compiled
functions it calls and the global constants it reads, from other modules, inside its machine code:
an edited ``control/inner.py`` would leave the environments' kernel (``envs/kernel.py``) flying
the old inner loops from the cache. So the key of every function of mjrotor is also the content
hash of its module and of every mjrotor module that module imports, directly or not
(:func:`source_digest`): a change anywhere beneath a compiled function compiles it again.

First use: numba runs its compiler only for what it cannot load from the cache. The first time
that happens in a process, one line goes to stderr, ``mjrotor: compiling the force model and
controller (first run only, ~N s)``, or the learning environment's line when an environment asked
for it (:data:`FIRST_USE`: the entry points and their cold compile times, measured on a 2-core
machine with ``scripts/compile_times.py``). A process that finds everything in the cache prints
nothing.

Memory numpy does not own (MuJoCo's structs and arrays, a callback's blocks) is reached from
compiled code by address: :func:`address_of_double` (``int``, ``int64``) views it as an array,
:func:`call_c` calls a C function by its address (``mj_step``).
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import threading
from collections.abc import Callable
from functools import cache
from pathlib import Path
from types import FrameType
from typing import Any, TypeVar

import numba
from numba import types as _types
from numba.core import caching as _caching
from numba.core import cgutils as _cgutils
from numba.core import event
from numba.extending import intrinsic as _intrinsic
from numba.extending import overload as _overload

F = TypeVar("F", bound=Callable[..., Any])

if "NUMBA_THREADING_LAYER" not in os.environ:
    # numba's OpenMP layer spins its idle threads and waits at a barrier that a busy machine's
    # scheduler makes long: measured on 2 loaded cores, 64 worlds ran at 31k world-steps/s on two
    # OpenMP threads against 1.0M with the workqueue layer (and 1.05M on one thread); torch's
    # updates beside it slowed ~10x. The workqueue layer (always there) does not spin.
    numba.config.THREADING_LAYER = "workqueue"

PACKAGE = Path(__file__).resolve().parents[1]  # mjrotor/
_IMPORT = re.compile(r"^[ \t]*from[ \t]+(\.+)([\w.]*)[ \t]+import[ \t]+\(?([\w, \t]+)"
                     r"|^[ \t]*(?:from|import)[ \t]+mjrotor((?:\.\w+)*)", re.M)


def _module_file(dotted: Path) -> Path | None:
    """The file of the module at ``dotted`` (a path without suffix): a .py file or a package's __init__."""
    for candidate in (dotted.with_suffix(".py"), dotted / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


@cache
def _source(path: Path) -> bytes:
    return path.read_bytes()


@cache
def _imports(path: Path) -> frozenset[Path]:
    """The files of the mjrotor modules that module ``path`` imports (relative or ``mjrotor.``)."""
    found: set[Path] = set()
    for m in _IMPORT.finditer(_source(path).decode("utf-8")):
        if m.group(4) is not None:  # import mjrotor.a.b / from mjrotor.a import ...
            base = PACKAGE.joinpath(*[p for p in m.group(4).split(".") if p])
            names: list[str] = []
        else:
            base = path.parent
            for _ in range(len(m.group(1)) - 1):
                base = base.parent
            base = base.joinpath(*[p for p in m.group(2).split(".") if p])
            names = [n.strip() for n in m.group(3).split(",") if n.strip()]
        for target in [base, *(base / n for n in names)]:  # "from . import inner" imports a module too
            file = _module_file(target)
            if file is not None and PACKAGE in file.parents:
                found.add(file)
    return frozenset(found)


@cache
def source_digest(path: Path) -> str:
    """The sha256 of module ``path`` and of every mjrotor module it imports, directly or not, in
    path order."""
    seen: set[Path] = set()
    todo = [path]
    while todo:
        file = todo.pop()
        if file in seen:
            continue
        seen.add(file)
        todo.extend(_imports(file))
    digest = hashlib.sha256()
    for file in sorted(seen):
        digest.update(file.relative_to(PACKAGE).as_posix().encode() + b"\0")
        digest.update(_source(file))
    return digest.hexdigest()


_numba_stamp = _caching._SourceFileBackedLocatorMixin.get_source_stamp


def _source_stamp(locator: Any) -> Any:
    """numba's freshness stamp of a cached function's file, with :func:`source_digest` for mjrotor's."""
    stamp = _numba_stamp(locator)
    path = Path(locator._py_file).resolve()
    return (stamp, source_digest(path)) if PACKAGE in path.parents else stamp


_caching._SourceFileBackedLocatorMixin.get_source_stamp = _source_stamp

# (module prefix of the entry point that asks for the compile, what is compiled, its cold compile s)
FIRST_USE = (
    ("mjrotor.envs", "the learning environment", 26),
)
DEFAULT_FIRST_USE = ("the force model and controller", 6)


def first_use_line(what: str, seconds: float) -> str:
    return f"mjrotor: compiling {what} (first run only, ~{seconds:g} s)"


class _FirstCompile(event.Listener):
    """Prints the first-use line at the first compiler pass over one of mjrotor's functions in
    the process (a function loaded from numba's cache runs none)."""

    def __init__(self) -> None:
        self.announced = False
        self._lock = threading.Lock()

    def on_start(self, ev: event.Event) -> None:
        module = (ev.data or {}).get("module") or ""
        if not (module == "mjrotor" or module.startswith("mjrotor.")):
            return  # another library's (or a user's own) numba code
        with self._lock:
            if self.announced:
                return
            self.announced = True
        print(first_use_line(*_entry_point()), file=sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        pass


def _entry_point() -> tuple[str, float]:
    """What the code asking for the compile is: the outermost frame of a module in FIRST_USE."""
    found = DEFAULT_FIRST_USE
    frame: FrameType | None = sys._getframe(1)
    while frame is not None:
        module = frame.f_globals.get("__name__", "")
        for prefix, what, seconds in FIRST_USE:
            if module == prefix or module.startswith(prefix + "."):
                found = (what, seconds)
        frame = frame.f_back
    return found


_first_compile = _FirstCompile()
event.register("numba:run_pass", _first_compile)


def njit(fn: F) -> F:
    """``fn`` compiled by numba (cached)."""
    return numba.njit(cache=True, error_model="numpy")(fn)


def njit_inline(fn: F) -> F:
    """``fn`` compiled and inlined into its compiled callers (numba's ``inline="always"``): no call
    boundary, for small functions called many times per physics step, where a call's cost is
    like the arithmetic's. numba inlines by copying the function's IR into each call site and
    compiling it again there, so compile time grows with every copy: a large body called once
    per world and tick (the integrator, the inner loops) stays a plain :func:`njit` call, compiled
    once for all its callers (a fused step with everything inlined took ~300 s to compile cold;
    ``scripts/compile_envs.py``)."""
    return numba.njit(cache=True, error_model="numpy", inline="always")(fn)


def njit_parallel(fn: F) -> F:
    """``fn`` compiled with ``parallel=True`` (its ``prange`` loops on threads)."""
    return numba.njit(cache=True, parallel=True, error_model="numpy")(fn)


def cfunc(signature: Any) -> Callable[[Callable[..., Any]], Any]:
    """``fn`` compiled into a C function of ``signature`` (numba's ``cfunc``; ``.ctypes`` is its
    pointer). Compiled, or loaded from the cache, when decorated."""
    return lambda fn: numba.cfunc(signature, cache=True, error_model="numpy")(fn)


prange = numba.prange


def threads() -> int:
    """The threads a parallel kernel uses."""
    return int(numba.get_num_threads())


class _Callback:
    """A numba ``@cfunc`` made (compiled, or read from numba's cache) when its address is first asked for."""

    def __init__(self, fn: Callable[..., None]) -> None:
        self.fn = fn
        self._compiled: Any = None
        self._address = 0

    @property
    def address(self) -> int:
        if not self._address:
            types = numba.types
            sig = types.void(types.voidptr, types.voidptr, types.intc, types.voidptr)
            self._compiled = numba.cfunc(sig, cache=True, error_model="numpy")(self.fn)
            self._address = int(self._compiled.address)
        return self._address


def batch_callback(fn: Callable[..., None]) -> Any:
    """``fn(m, d, sim, block)`` as the C function ``void f(const mjModel*, mjData*, int, void*)`` that
    MuJoCo's batch runs on each simulation (``mjb_apply``): a numba ``@cfunc``, cached, made at its
    first use; ``.address`` is its address. The pointers arrive as ``void*``: :func:`address`
    turns them into integers. (Not :func:`cfunc`: made when decorated, the open-loop and the
    closed-loop callbacks would both be loaded, or compiled, by every process that imports them.)"""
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


# the compiled forms of the functions above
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
    return lambda pointer: _ptrtoint(pointer)


@_overload(address_of_int64)
def _address_of_int64(address, shape):
    return lambda address, shape: numba.carray(_i64ptr(address), shape)


@_overload(call_c)
def _call_c_overload(function, a, b):
    return lambda function, a, b: _call_c(function, a, b)


@_overload(address_of_double)
def _address_of_double(address, shape):
    return lambda address, shape: numba.carray(_f64ptr(address), shape)


@_overload(address_of_int)
def _address_of_int(address, shape):
    return lambda address, shape: numba.carray(_i32ptr(address), shape)
