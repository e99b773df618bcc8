"""Byte offsets of fields of MuJoCo's ``mjModel`` and ``mjData`` structs, found at run time.

Compiled callbacks (:mod:`mjrotor.physics.forces`) receive ``const mjModel*`` and ``mjData*``
and read the structs' fields at byte offsets. The offsets are found here, once per process (and
so per installed MuJoCo), by looking at the structs of two scratch models and their data through
the Python bindings, with nothing taken from a C header:

* an array field (``d.qvel``, ``m.numeric_data``) is the pointer slot that holds the array's
  address (``d.qvel.ctypes.data``). MuJoCo allocates its arrays in the order their pointers are
  declared, so an empty array declared just before another holds the same address; of the slots
  that hold an array's address, the array's own is the last;
* ``m.names`` (bytes in Python) is the slot holding an address inside the model's buffer at which
  the names are stored;
* a size (``m.nnumeric``) is the one slot whose integer is the size in both scratch models (their
  sizes differ); a floating-point scalar (``d.time``, ``m.opt.timestep``) the one slot holding the
  sentinel set on each scratch instance.

Every offset must agree between the two scratch instances. The structs are read a page at a time
and only while a field is still unfound (the field lies further on, inside the struct), so no read
leaves the struct's memory. A field that cannot be located is refused with one line.
"""

from __future__ import annotations

import ctypes
import functools
import mmap
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from ..util.errors import SimulationError

MAX_STRUCT_BYTES = 1 << 22  # no struct is searched beyond 4 MiB (mjData is ~160 KB in MuJoCo 4.2)
TIME_SENTINELS = (12345.678901234567, 23456.789012345678)
TIMESTEP_SENTINELS = (0.00123456789012345, 0.00234567890123456)


def _scratch_xml(n_numeric: int, n_userdata: int, n_rotors: int) -> str:
    numerics = "".join(f'<numeric name="scratch_numeric_{i}" data="{i} 1.5 2.5"/>' for i in range(n_numeric))
    sites = "".join(f'<site name="s{i}" pos="{0.1 * i} 0 0"/>' for i in range(n_rotors))
    actuators = "".join(
        f'<general site="s{i}" dyntype="user" gaintype="user" gear="0 0 1 0 0 0"/>' for i in range(n_rotors)
    )
    return (
        f'<mujoco><size nuserdata="{n_userdata}"/><custom>{numerics}</custom>'
        f'<worldbody><body name="scratch_body"><freejoint/><geom size="0.1" mass="1"/>{sites}</body></worldbody>'
        f"<actuator>{actuators}</actuator>"
        '<sensor><framepos objtype="body" objname="scratch_body"/></sensor></mujoco>'
    )


@functools.cache
def _scratch() -> tuple[tuple[mujoco.MjModel, mujoco.MjData], ...]:
    """Two scratch models and their data, of different sizes, each with every array the
    callbacks read non-empty, and the sentinels set."""
    out = []
    for k, (n_numeric, n_userdata, n_rotors) in enumerate(((13, 1031, 2), (19, 2053, 3))):
        m = mujoco.MjModel.from_xml_string(_scratch_xml(n_numeric, n_userdata, n_rotors))
        m.opt.timestep = TIMESTEP_SENTINELS[k]
        d = mujoco.MjData(m)
        d.time = TIME_SENTINELS[k]
        out.append((m, d))
    return tuple(out)


Matcher = Callable[[np.ndarray], np.ndarray]  # the struct's bytes read so far -> candidate offsets


@dataclass(frozen=True)
class _Target:
    name: str
    match: Matcher
    pointer: bool  # a pointer slot (an alias run ends at the field's own slot)


def _words(buf: np.ndarray, dtype) -> np.ndarray:
    size = np.dtype(dtype).itemsize
    return buf[: buf.size // size * size].view(dtype)


def _pointer_to(address: int) -> Matcher:
    return lambda buf: np.flatnonzero(_words(buf, np.uint64) == np.uint64(address)) * 8


def _float(value: float) -> Matcher:
    return lambda buf: np.flatnonzero(_words(buf, np.float64) == value) * 8


def _integer(value: int) -> Matcher:
    return lambda buf: np.flatnonzero(_words(buf, np.int32) == value) * 4


def _bytes_in(lo: int, hi: int, content: bytes) -> Matcher:
    """Slots holding an address in [lo, hi) at which ``content`` is stored."""

    def match(buf: np.ndarray) -> np.ndarray:
        words = _words(buf, np.uint64)
        slots = np.flatnonzero((words >= np.uint64(lo)) & (words <= np.uint64(hi - len(content))))
        return np.array([8 * s for s in slots if ctypes.string_at(int(words[s]), len(content)) == content], dtype=int)

    return match


def _scan(address: int, targets: list[_Target], what: str) -> dict[str, np.ndarray]:
    """Candidate offsets of every target in the struct at ``address``, reading one page more at a
    time while a target is unfound (or its run of pointer slots reaches the end of what was read)."""
    page = mmap.PAGESIZE
    end = (address // page + 1) * page
    while True:
        buf = np.frombuffer(ctypes.string_at(address, end - address), dtype=np.uint8)
        found = {t.name: t.match(buf) for t in targets}
        unsettled = [
            t.name for t in targets
            if found[t.name].size == 0 or (t.pointer and found[t.name].max() + 16 > buf.size)
        ]
        if not unsettled:
            return found
        if end - address >= MAX_STRUCT_BYTES:
            raise _refusal(f"{what}.{unsettled[0]}", f"not within the first {MAX_STRUCT_BYTES} bytes")
        end += page


def _refusal(field: str, why: str) -> SimulationError:
    return SimulationError(
        f"the force model cannot locate {field} in this MuJoCo's structs ({why}; mujoco {mujoco.__version__}): "
        "install a MuJoCo release mjrotor supports (pyproject.toml)"
    )


def _attribute(obj, name: str):
    kind = "mjModel" if isinstance(obj, mujoco.MjModel) else "mjData"
    for part in name.split("."):
        if not hasattr(obj, part):
            raise _refusal(f"{kind}.{name}", "the Python bindings have no such field")
        obj = getattr(obj, part)
    return obj


def _buffer_bounds(m: mujoco.MjModel) -> tuple[int, int]:
    """[lo, hi) spanned by the model's arrays that the bindings show as numpy arrays."""
    lo, hi = None, None
    for name in dir(m):
        if name.startswith("_"):
            continue
        value = getattr(m, name, None)
        if isinstance(value, np.ndarray) and value.size and value.base is not None:
            a = value.ctypes.data
            lo = a if lo is None else min(lo, a)
            hi = a + value.nbytes if hi is None else max(hi, a + value.nbytes)
    assert lo is not None and hi is not None
    return lo, hi


def _targets(obj, names: tuple[str, ...], kind: str, index: int, bounds: tuple[int, int] | None) -> list[_Target]:
    out = []
    for name in names:
        value = _attribute(obj, name)
        if isinstance(value, np.ndarray):
            if value.size == 0:
                raise _refusal(f"{kind}.{name}", "the scratch model leaves the array empty")
            out.append(_Target(name, _pointer_to(value.ctypes.data), True))
        elif isinstance(value, bytes):
            assert bounds is not None
            out.append(_Target(name, _bytes_in(bounds[0], bounds[1], value), True))
        elif name == "time":
            out.append(_Target(name, _float(TIME_SENTINELS[index]), False))
        elif name == "opt.timestep":
            out.append(_Target(name, _float(TIMESTEP_SENTINELS[index]), False))
        elif isinstance(value, int):
            out.append(_Target(name, _integer(value), False))
        else:
            raise _refusal(f"{kind}.{name}", f"a field of type {type(value).__name__} is not located here")
    return out


def _locate(kind: str, names: tuple[str, ...]) -> tuple[int, ...]:
    per_instance = []
    scratch = _scratch()
    for index, (m, d) in enumerate(scratch):
        obj = m if kind == "mjModel" else d
        bounds = _buffer_bounds(m) if kind == "mjModel" else None
        targets = _targets(obj, names, kind, index, bounds)
        per_instance.append(_scan(obj._address, targets, kind))
    if kind == "mjModel":
        for name in names:
            value = _attribute(scratch[0][0], name)
            if isinstance(value, int) and not isinstance(value, bool) and value == _attribute(scratch[1][0], name):
                raise _refusal(f"{kind}.{name}", "the scratch models do not differ in it")
    offsets = []
    for name in names:
        common = set(per_instance[0][name].tolist()).intersection(*(set(p[name].tolist()) for p in per_instance[1:]))
        value = _attribute(scratch[0][0] if kind == "mjModel" else scratch[0][1], name)
        pointer = isinstance(value, (np.ndarray, bytes))
        if not common:
            raise _refusal(f"{kind}.{name}", "the scratch instances disagree")
        if not pointer and len(common) > 1:
            raise _refusal(f"{kind}.{name}", f"{len(common)} candidate offsets")
        offsets.append(max(common))
    return tuple(offsets)


@functools.cache
def data_offsets(*names: str) -> tuple[int, ...]:
    """Byte offsets in ``mjData`` of the fields ``names`` (arrays: their pointer; ``time``)."""
    return _locate("mjData", names)


@functools.cache
def model_offsets(*names: str) -> tuple[int, ...]:
    """Byte offsets in ``mjModel`` of the fields ``names`` (arrays and ``names``: their pointer;
    sizes such as ``nnumeric``; ``opt.timestep``)."""
    return _locate("mjModel", names)
