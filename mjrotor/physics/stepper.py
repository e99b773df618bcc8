"""MuJoCo stepped from compiled code: one call into C per chunk of steps, for one vehicle or thousands.

The engine's simulations live in a MuJoCo batch (libmujoco's ``mjb_*`` API, reached through
ctypes): one state row per simulation (``mjSTATE_INTEGRATION``), one MjData per thread, a
simulation's result bit-identical at any thread count. A chunk of steps is one ``mjb_apply``
call: on each simulation MuJoCo runs a compiled callback (a numba ``@cfunc``) that writes each
step's inputs (the rotor commands, the disturbance, the wind at the step's RK4 stage times) into
the MjData, calls ``mj_step`` through its function pointer, and copies every vehicle's state
out after it. MuJoCo runs whatever physics callbacks are installed (the force model,
:mod:`mjrotor.physics.forces`) inside ``mj_step``, exactly as when Python calls it.

:func:`open_loop` is the callback for commands given per step; the closed loop
(:mod:`mjrotor.control.loop`) has its own, which computes the commands at each control tick and
steps through the same :func:`step_sim`. A simulation holds one vehicle (free flight) or several
(a world); a vehicle's state row is [time, its qpos, its qvel, its rotor states] (for a model of
one vehicle: MuJoCo's own state with time, qpos, qvel and act).

What the callbacks read is one block of int64 (:data:`A_*`: addresses and sizes), built per call
by :class:`Call`; the MjData's arrays are reached through the byte offsets of their pointers in
the mjData struct (:func:`field_offsets`, found once per process), as array views made once per
call (:func:`data_views`, :func:`buffer_views`).
"""

from __future__ import annotations

import ctypes
import math
import sys
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ..util.errors import SimulationError
from ..util.jit import address, address_of_double, address_of_int, address_of_int64, batch_callback, call_c, njit
from .forcemodel import USERDATA_T0, WIND_VALUES
from .forces import install
from .mjstruct import data_offsets

INTEGRATION = int(mujoco.mjtState.mjSTATE_INTEGRATION)
# a vehicle's state row, and a simulation's of one vehicle: time, qpos, qvel, act
STATE_SPEC = (
    mujoco.mjtState.mjSTATE_TIME
    | mujoco.mjtState.mjSTATE_QPOS
    | mujoco.mjtState.mjSTATE_QVEL
    | mujoco.mjtState.mjSTATE_ACT
)

# the mjData fields a step touches: byte offsets in the struct (field_offsets); the pointer fields first
F_QPOS, F_QVEL, F_ACT, F_CTRL, F_QFRC, F_USER, F_CONSTRAINT, F_SENSOR = range(8)
F_TIME, F_NCON = 8, 9  # a float64 and an int32 in the struct itself
F_SIZE = 10
# per vehicle (rows of Stepping.vehicles): where its parts sit in its simulation's MjData
V_SIM, V_QPOS, V_NQ, V_QVEL, V_NV, V_ACT, V_NA, V_CTRL, V_NU, V_WIND, V_DOF = range(11)
V_SIZE = 11  # V_DOF: its free joint's first dof (the disturbance, the recorded constraint force)
# the int64 block of a call
A_STEP, A_FORWARD, A_FIELDS, A_VEHICLES, A_SIMS = 0, 1, 2, 3, 4  # mj_step, mj_forward, tables
A_J0, A_K, A_KBUF, A_ROW, A_N = 5, 6, 7, 8, 9  # steps j0 .. j0 + k of buffers kbuf long; row and command sizes
A_CTRL, A_WIND, A_DIST, A_STATES, A_NCON, A_FORCE = 10, 11, 12, 13, 14, 15  # buffers (0: none)
A_PROGRAM = 17  # a closed loop's own block
A_STARTS = 19  # the time each step of the buffers starts at (kbuf,): the wind's userdata stamp
A_SUSPECT, A_BOUNDS = 20, 21  # per vehicle the first step whose state the engine must check (B,), the bounds
A_B, A_NSIM = 22, 23  # vehicles, simulations
A_HAS = 24  # which of the optional buffers the call has (bits: H_*); an absent one points at _NOTHING
A_SIZE = 25
H_WIND, H_DIST, H_NCON, H_SUSPECT = 1, 2, 4, 8  # H_NCON: ncon and force; H_SUSPECT: suspect and bounds
# the bounds a state is looked at against (the engine's checks.Bounds, a ground without contacts), and the time
# of the state before the buffers' first step
B_POSITION, B_SPEED, B_RATE, B_GROUND, B_BELOW, B_BEFORE = range(6)
B_SIZE = 6


# --- libmujoco ------------------------------------------------------------------------------------
class _Config(ctypes.Structure):
    _fields_ = [("nthread", ctypes.c_int), ("persistent", ctypes.c_ubyte)]


@cache
def library() -> ctypes.CDLL:
    """libmujoco as the mujoco wheel ships it (the library its Python bindings run on), with the
    signatures of the functions used here."""
    folder = Path(mujoco.__file__).resolve().parent
    pattern = {"darwin": "libmujoco*.dylib", "win32": "mujoco*.dll"}.get(sys.platform, "libmujoco.so*")
    found = sorted(p for p in folder.glob(pattern) if mujoco.__version__ in p.name) or sorted(folder.glob(pattern))
    if not found:
        raise OSError(f"libmujoco not found beside the mujoco package ({folder})")
    lib = ctypes.CDLL(str(found[0]))
    p, i = ctypes.c_void_p, ctypes.c_int
    for name, res, args in (
        ("mj_step", None, [p, p]), ("mj_forward", None, [p, p]),
        ("mjb_makeBatch", p, [p, i, ctypes.POINTER(_Config), ctypes.c_char_p, i]), ("mjb_deleteBatch", None, [p]),
        ("mjb_state", p, [p]), ("mjb_nstate", i, [p]), ("mjb_warning", p, [p]), ("mjb_status", p, [p]),
        ("mjb_error", ctypes.c_char_p, [p, i]), ("mjb_apply", i, [p, p, i, p, p, i]), ("mjb_setModels", None, [p, p]),
        ("mjb_nthread", i, [p]),
    ):
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, args
    return lib


def function_address(name: str) -> int:
    """The address of one of libmujoco's functions (``mj_step``, ``mj_forward``)."""
    return int(ctypes.cast(getattr(library(), name), ctypes.c_void_p).value or 0)


_CONTACTS = """<mujoco><worldbody><geom type="plane" size="5 5 .1"/>
<body pos="0 0 .05"><freejoint/><geom type="box" size=".1 .1 .05"/></body>
<body pos="1 0 .5"><freejoint/><geom size=".1"/></body></worldbody></mujoco>"""
# poses (the box's and the ball's heights) whose contact counts differ from one to the next (the first has some:
# few of the struct's words hold its count)
_CONTACT_POSES = ((0.05, 0.09), (0.3, 0.5), (-0.01, 0.5), (0.05, 2.0), (2.0, 0.5))


@cache
def field_offsets() -> np.ndarray:
    """Byte offsets in mjData of the fields the compiled stepping touches (:data:`F_*`): the arrays'
    pointers and the time as :mod:`mjrotor.physics.mjstruct` locates them, and the contact count:
    the one int32 of the struct that equals ``ncon`` in every pose of one MjData whose contact
    count changes from pose to pose (the count of contacts ever used, which also holds one, then
    differs). The struct is read only up to the last of its array pointers (mjData declares its sizes
    before them) and within its memory mapping."""
    out = np.zeros(F_SIZE, dtype=np.int64)
    names = ("qpos", "qvel", "act", "ctrl", "qfrc_applied", "userdata", "qfrc_constraint", "sensordata", "time")
    out[[F_QPOS, F_QVEL, F_ACT, F_CTRL, F_QFRC, F_USER, F_CONSTRAINT, F_SENSOR, F_TIME]] = data_offsets(*names)
    m = mujoco.MjModel.from_xml_string(_CONTACTS)
    d = mujoco.MjData(m)
    # mjData declares its sizes (ncon among them) before its array pointers: read up to the last pointer located
    span = min(_readable(d._address, int(out.max()) + 8), 1 << 22) // 4 * 4
    candidates: np.ndarray | None = None
    for z0, z1 in _CONTACT_POSES:
        d.qpos[2], d.qpos[9] = z0, z1
        mujoco.mj_forward(m, d)
        ints = np.frombuffer(ctypes.string_at(d._address, span), dtype=np.int32)
        hit = np.flatnonzero(ints == d.ncon) * 4
        candidates = hit if candidates is None else np.intersect1d(candidates, hit)
    if candidates is None or len(candidates) != 1:
        raise SimulationError(f"mujoco {mujoco.__version__}: mjData's contact count could not be located")
    out[F_NCON] = int(candidates[0])
    return out


def _readable(address: int, want: int) -> int:
    """How many bytes from ``address`` can be read, up to ``want``: to the end of its memory mapping
    (/proc/self/maps; ``want`` where that cannot be read)."""
    try:
        with open("/proc/self/maps") as fh:
            for line in fh:
                lo, hi = (int(x, 16) for x in line.split(None, 1)[0].split("-"))
                if lo <= address < hi:
                    return min(want, hi - address)
    except (OSError, ValueError):
        pass
    return want


# --- the engine's simulations --------------------------------------------------------------------
class Batch:
    """``nsim`` simulations of ``model`` (simulation i on ``models[i]`` when given) in a MuJoCo
    batch on ``nthread`` threads (including the caller's)."""

    def __init__(self, model: mujoco.MjModel, nsim: int, nthread: int,
                 models: Sequence[mujoco.MjModel] | None = None) -> None:
        lib = library()
        error = ctypes.create_string_buffer(1000)
        self._lib, self.model, self.nsim = lib, model, int(nsim)
        self._ptr = lib.mjb_makeBatch(model._address, self.nsim, ctypes.byref(_Config(int(nthread), 0)), error, 1000)
        if not self._ptr:
            raise SimulationError(f"MuJoCo could not make a batch of {nsim}: {error.value.decode(errors='replace')}")
        self._models = list(models) if models is not None else None  # kept alive while the batch runs on them
        if self._models is not None:
            self._model_ptrs = np.array([m._address for m in self._models], dtype=np.int64)
            lib.mjb_setModels(self._ptr, self._model_ptrs.ctypes.data)
        self.nstate = int(lib.mjb_nstate(self._ptr))
        self.nthread = int(lib.mjb_nthread(self._ptr))
        self.state = np.ctypeslib.as_array((ctypes.c_double * (self.nsim * self.nstate)).from_address(
            lib.mjb_state(self._ptr))).reshape(self.nsim, self.nstate)
        n_warning = len(mujoco.MjData(model).warning)
        self._warning = np.ctypeslib.as_array((ctypes.c_int32 * (self.nsim * n_warning * 2)).from_address(
            lib.mjb_warning(self._ptr))).reshape(self.nsim, n_warning, 2)
        self._views: dict[tuple, Any] = {}  # warnings(): a view of the counters asked for

    def warnings(self, kinds: Sequence[int]) -> np.ndarray:
        """(nsim,) how many of MuJoCo's warnings of ``kinds`` each simulation has raised."""
        key = tuple(kinds)
        view = self._views.get(key)
        if view is None:
            ks = sorted(int(k) for k in kinds)
            neighbours = ks == list(range(ks[0], ks[-1] + 1))
            view = self._views[key] = self._warning[:, ks[0] : ks[-1] + 1, 1] if neighbours else ks
        if isinstance(view, list):
            return self._warning[:, view, 1].sum(axis=1)
        return view.sum(axis=1)

    def reset_warnings(self) -> None:
        self._warning[:] = 0

    def apply(self, callback: int, block: np.ndarray) -> None:
        """Run the compiled callback at address ``callback`` on every simulation with ``block``
        (a :class:`Call`'s int64 block); the simulations' states are saved after it."""
        install()  # the force model, at a world's first step (a free flight's engine installs it when made)
        failed = self._lib.mjb_apply(self._ptr, None, 0, callback, block.ctypes.data, 1)
        if failed:
            status = np.ctypeslib.as_array((ctypes.c_int * self.nsim).from_address(self._lib.mjb_status(self._ptr)))
            sim = int(np.flatnonzero(status)[0])
            why = " ".join((self._lib.mjb_error(self._ptr, sim) or b"").decode(errors="replace").split())
            hint = " (a scene with many contacts may need <size memory=...>)" if "memory" in why.lower() else ""
            raise SimulationError(f"MuJoCo failed in simulation {sim}: {why.split(' max =')[0][:200]}{hint}")

    def __del__(self) -> None:
        ptr = getattr(self, "_ptr", None)
        if ptr:
            self._lib.mjb_deleteBatch(ptr)
            self._ptr = None


class Stepping:
    """An engine's simulations (a :class:`Batch`) and where its vehicles sit in them.

    ``placements[s]`` lists the vehicles of simulation ``s``: (qpos address of its free joint, its
    first dof, its rotor states' first address and count, its first actuator and count, the
    userdata address of its wind). ``whole``: each simulation holds one vehicle whose state row
    is the simulation's state (time, qpos, qvel, act)."""

    def __init__(self, batch: Batch, placements: Sequence[Sequence[tuple[int, int, int, int, int, int, int]]],
                 whole: bool, models: Sequence[mujoco.MjModel] | None = None) -> None:
        m = batch.model
        self.batch = batch
        self.models = list(models) if models is not None else [m] * batch.nsim
        sims: list[tuple[int, int]] = []
        vehicles: list[np.ndarray] = []
        for s, placed in enumerate(placements):
            first = len(vehicles)
            for qpos, dof, act, n_act, ctrl, n_ctrl, wind in placed:
                v = np.zeros(V_SIZE, dtype=np.int64)
                v[V_SIM], v[V_CTRL], v[V_NU], v[V_WIND], v[V_DOF] = s, ctrl, n_ctrl, wind, dof
                if whole:
                    v[V_QPOS], v[V_NQ], v[V_QVEL], v[V_NV], v[V_ACT], v[V_NA] = 0, m.nq, 0, m.nv, 0, m.na
                else:
                    v[V_QPOS], v[V_NQ], v[V_QVEL], v[V_NV], v[V_ACT], v[V_NA] = qpos, 7, dof, 6, act, n_act
                vehicles.append(v)
            sims.append((first, len(vehicles)))
        self.sims = np.array(sims, dtype=np.int64)
        self.vehicles = np.stack(vehicles)
        self.whole = whole
        self.row_size = int(1 + self.vehicles[0, V_NQ] + self.vehicles[0, V_NV] + self.vehicles[0, V_NA])
        self.n_vehicles = len(vehicles)
        self.n_rotors = int(self.vehicles[0, V_NU])
        self.fields = field_offsets()
        self.step_address, self.forward_address = function_address("mj_step"), function_address("mj_forward")

    def call(self, k: int, starts: np.ndarray, ctrl: np.ndarray, states: np.ndarray, *, j0: int = 0,
             wind: np.ndarray | None = None, dist: np.ndarray | None = None, ncon: np.ndarray | None = None,
             force: np.ndarray | None = None, suspect: np.ndarray | None = None,
             bounds: np.ndarray | None = None) -> Call:
        """The block of one call over steps j0 .. j0 + k of chunk buffers (B, kbuf, ...); ``starts``
        (kbuf,) the time each step starts at; ``suspect`` (B,) int64 -1, where the first step of
        each vehicle whose state is outside ``bounds`` (:data:`B_SIZE`: :data:`B_POSITION` ...), or not finite,
        or not later than the one before, is marked (a superset of what the engine's checks find)."""
        return Call(self, k, starts, ctrl, states, j0, wind, dist, ncon, force, suspect, bounds)

    def advance(self, call: Call) -> None:
        """Step every simulation through the call's steps with the commands given per step."""
        self.batch.apply(open_loop_address(), call.block)


class Call:
    """The int64 block a compiled callback reads (:data:`A_*`); it keeps the arrays it points into
    alive. Buffers: ctrl (B, kbuf, N), states (B, kbuf, row), wind (B, kbuf, 9), dist (kbuf, 6),
    ncon (B, kbuf) int32, force (B, kbuf, 6), starts (kbuf,), all C-contiguous."""

    def __init__(self, stepping: Stepping, k: int, starts: np.ndarray, ctrl: np.ndarray, states: np.ndarray,
                 j0: int, wind: np.ndarray | None, dist: np.ndarray | None, ncon: np.ndarray | None,
                 force: np.ndarray | None, suspect: np.ndarray | None = None,
                 bounds: np.ndarray | None = None) -> None:
        self.starts = np.ascontiguousarray(starts, dtype=float) if starts.dtype != float or not (
            starts.flags.c_contiguous) else starts
        self.ctrl, self.states, self.wind, self.dist, self.ncon, self.force = ctrl, states, wind, dist, ncon, force
        self.keep: list[Any] = [stepping.fields, stepping.vehicles, stepping.sims, ctrl, states, wind, dist, ncon,
                                force, self.starts]
        for a in self.keep:
            if a is not None and not a.flags.c_contiguous:
                raise ValueError("the stepping buffers must be C-contiguous")
        b = np.zeros(A_SIZE, dtype=np.int64)
        b[A_STEP], b[A_FORWARD] = stepping.step_address, stepping.forward_address
        b[A_FIELDS], b[A_VEHICLES], b[A_SIMS] = (stepping.fields.ctypes.data, stepping.vehicles.ctypes.data,
                                                 stepping.sims.ctypes.data)
        b[A_J0], b[A_K], b[A_KBUF], b[A_ROW], b[A_N] = j0, k, states.shape[1], stepping.row_size, stepping.n_rotors
        b[A_B], b[A_NSIM] = stepping.n_vehicles, len(stepping.sims)
        b[A_CTRL], b[A_STATES] = ctrl.ctypes.data, states.ctypes.data
        for slot, array in ((A_WIND, wind), (A_DIST, dist), (A_NCON, ncon), (A_FORCE, force), (A_SUSPECT, suspect),
                            (A_BOUNDS, bounds)):
            b[slot] = _NOTHING.ctypes.data if array is None else array.ctypes.data
        b[A_HAS] = ((H_WIND if wind is not None else 0) | (H_DIST if dist is not None else 0)
                    | (H_NCON if ncon is not None and force is not None else 0)
                    | (H_SUSPECT if suspect is not None and bounds is not None else 0))
        b[A_STARTS] = self.starts.ctypes.data
        if suspect is not None and bounds is not None:
            self.keep += [suspect, bounds]
        self.block = b

    def set_program(self, program: np.ndarray) -> None:
        """A closed loop's own int64 block (:mod:`mjrotor.control.loop`)."""
        self.keep.append(program)
        self.block[A_PROGRAM] = program.ctypes.data


_NOTHING = np.zeros(B_SIZE)  # what an absent buffer of a call points at (viewed empty; B_SIZE for the bounds)


# --- the compiled part ---------------------------------------------------------------------------
@njit
def _pointer(d, fields, slot):
    """The address the mjData struct at ``d`` holds at ``fields[slot]`` (one of its arrays)."""
    return address_of_int64(d + fields[slot], 1)[0]


@njit
def data_views(d, a, first, last):
    """The arrays of the MjData at ``d`` a step of its vehicles ``first`` .. ``last`` (rows of the
    call block ``a``'s vehicles) touches, as long as those vehicles reach: time (1), qpos, qvel,
    act, ctrl, qfrc_applied, userdata, ncon (1, int32), qfrc_constraint."""
    f = address_of_int64(a[A_FIELDS], F_SIZE)
    vehicles = address_of_int64(a[A_VEHICLES], (a[A_B], V_SIZE))
    nq, nv, na, nu, nuser = 1, 6, 1, 1, 1
    for v in range(first, last):
        veh = vehicles[v]
        nq, na = max(nq, veh[V_QPOS] + veh[V_NQ]), max(na, veh[V_ACT] + veh[V_NA])
        nv = max(nv, veh[V_QVEL] + veh[V_NV], veh[V_DOF] + 6)
        nu, nuser = max(nu, veh[V_CTRL] + a[A_N]), max(nuser, veh[V_WIND] + WIND_VALUES)
    return (address_of_double(d + f[F_TIME], 1), address_of_double(_pointer(d, f, F_QPOS), nq),
            address_of_double(_pointer(d, f, F_QVEL), nv), address_of_double(_pointer(d, f, F_ACT), na),
            address_of_double(_pointer(d, f, F_CTRL), nu), address_of_double(_pointer(d, f, F_QFRC), nv),
            address_of_double(_pointer(d, f, F_USER), nuser), address_of_int(d + f[F_NCON], 1),
            address_of_double(_pointer(d, f, F_CONSTRAINT), nv))


@njit
def buffer_views(a):
    """The chunk's buffers of the call block ``a`` as arrays (absent inputs: empty arrays): vehicles
    (B, V_SIZE), ctrl (B, kbuf, N), states (B, kbuf, row), wind (B, kbuf, 9), dist (kbuf, 6),
    starts (kbuf,), ncon (B, kbuf), force (B, kbuf, 6), suspect (B,), bounds (B_SIZE,)."""
    B, kbuf, n, row, has = a[A_B], a[A_KBUF], a[A_N], a[A_ROW], a[A_HAS]
    bw, bc, bs = (B if has & H_WIND else 0), (B if has & H_NCON else 0), (B if has & H_SUSPECT else 0)
    wind = address_of_double(a[A_WIND], (bw, kbuf, WIND_VALUES))
    dist = address_of_double(a[A_DIST], (kbuf if has & H_DIST else 0, 6))
    ncon, force = address_of_int(a[A_NCON], (bc, kbuf)), address_of_double(a[A_FORCE], (bc, kbuf, 6))
    suspect = address_of_int64(a[A_SUSPECT], bs)
    bounds = address_of_double(a[A_BOUNDS], B_SIZE)
    return (address_of_int64(a[A_VEHICLES], (B, V_SIZE)), address_of_double(a[A_CTRL], (B, kbuf, n)),
            address_of_double(a[A_STATES], (B, kbuf, row)), wind, dist, address_of_double(a[A_STARTS], kbuf), ncon,
            force, suspect, bounds)


@njit
def read_row(dv, veh, out):
    """Vehicle ``veh`` (a row of Stepping.vehicles) of an MjData's arrays ``dv`` (:func:`data_views`):
    its state row [time, qpos, qvel, rotor states] into ``out``."""
    out[0] = dv[0][0]
    nq, nv, na = veh[V_NQ], veh[V_NV], veh[V_NA]
    q0, v0, a0 = veh[V_QPOS], veh[V_QVEL], veh[V_ACT]
    for i in range(nq):
        out[1 + i] = dv[1][q0 + i]
    for i in range(nv):
        out[1 + nq + i] = dv[2][v0 + i]
    for i in range(na):
        out[1 + nq + nv + i] = dv[3][a0 + i]


@njit
def _suspect(row, before, bounds):
    """Whether a state row [time, p, q, v, w, ...] may fail the engine's checks: not finite, a
    coordinate beyond the box, a speed or a rate near or beyond its bound, a time not after
    ``before``'s (MuJoCo reset the state), below a ground without contacts."""
    for i in range(1, 14):
        if not math.isfinite(row[i]):
            return True
    if row[0] <= before:
        return True
    for i in range(1, 4):
        if abs(row[i]) > bounds[B_POSITION]:
            return True
    margin = 1.0 - 1e-9  # norms: the engine computes them its own way; close to a bound it looks itself
    v2 = row[8] * row[8] + row[9] * row[9] + row[10] * row[10]
    w2 = row[11] * row[11] + row[12] * row[12] + row[13] * row[13]
    if v2 > (bounds[B_SPEED] * margin) ** 2 or w2 > (bounds[B_RATE] * margin) ** 2:
        return True
    return bounds[B_BELOW] != 0.0 and row[3] < bounds[B_GROUND]


@njit
def step_sim(step, m, d, first, last, j, dv, bv):
    """One ``mj_step`` (at address ``step``) of a simulation (its model at ``m``, its MjData at ``d``
    with arrays ``dv``, its vehicles ``first`` .. ``last``) as step ``j`` of the chunk's buffers
    ``bv`` (:func:`buffer_views`): each vehicle's command, the disturbance (on its free joint) and
    the wind (its 9 stage values) written before, its state row and, where asked, the contact
    count and its free joint's constraint force written after; a state the engine's checks must
    look at marked."""
    vehicles, ctrl, states, wind, dist, starts, ncon, force, suspect, bounds = bv
    n = ctrl.shape[2]
    for v in range(first, last):
        veh = vehicles[v]
        c0 = veh[V_CTRL]
        for i in range(n):
            dv[4][c0 + i] = ctrl[v, j, i]
        if dist.shape[0] > 0:
            for i in range(6):
                dv[5][veh[V_DOF] + i] = dist[j, i]
        if wind.shape[0] > 0:
            dv[6][USERDATA_T0] = starts[j]
            for i in range(WIND_VALUES):
                dv[6][veh[V_WIND] + i] = wind[v, j, i]
    call_c(step, m, d)  # mj_step
    for v in range(first, last):
        veh = vehicles[v]
        row = states[v, j]
        read_row(dv, veh, row)
        if suspect.shape[0] > 0 and suspect[v] < 0:
            before = states[v, j - 1, 0] if j > 0 else bounds[B_BEFORE]
            if _suspect(row, before, bounds):
                suspect[v] = j
        if ncon.shape[0] > 0:
            ncon[v, j] = dv[7][0]
            for i in range(6):
                force[v, j, i] = dv[8][veh[V_DOF] + i]


@njit
def _forward_rows(forward, m, d, fields, rows, nq, nv, na, ctrl, userdata, out):
    f = fields
    time, qpos = address_of_double(d + f[F_TIME], 1), address_of_double(_pointer(d, f, F_QPOS), nq)
    qvel, act = address_of_double(_pointer(d, f, F_QVEL), nv), address_of_double(_pointer(d, f, F_ACT), max(na, 1))
    c = address_of_double(_pointer(d, f, F_CTRL), ctrl.shape[1])
    u = address_of_double(_pointer(d, f, F_USER), max(userdata.shape[1], 1))
    sensors = address_of_double(_pointer(d, f, F_SENSOR), max(out.shape[1], 1))
    for i in range(rows.shape[0]):
        time[0] = rows[i, 0]
        for k in range(nq):
            qpos[k] = rows[i, 1 + k]
        for k in range(nv):
            qvel[k] = rows[i, 1 + nq + k]
        for k in range(na):
            act[k] = rows[i, 1 + nq + nv + k]
        for k in range(ctrl.shape[1]):
            c[k] = ctrl[i, k]
        if userdata.shape[0] > 0:
            for k in range(userdata.shape[1]):
                u[k] = userdata[i, k]
        call_c(forward, m, d)  # mj_forward
        for k in range(out.shape[1]):
            out[i, k] = sensors[k]


def forward_rows(model: mujoco.MjModel, data: mujoco.MjData, rows: np.ndarray, ctrl: np.ndarray,
                 userdata: np.ndarray | None) -> np.ndarray:
    """MuJoCo's sensors at each of the state rows (n, [time, qpos, qvel, act]) of ``model``, under
    the commands ``ctrl`` (n, nu) and the userdata rows (n, nuserdata; None: left as they are):
    ``mj_forward`` on ``data`` per row, compiled (n, nsensordata)."""
    out = np.empty((len(rows), model.nsensordata))
    none = np.zeros((0, max(model.nuserdata, 1)))
    _forward_rows(function_address("mj_forward"), model._address, data._address, field_offsets(),
                  np.ascontiguousarray(rows, dtype=float), model.nq, model.nv, model.na,
                  np.ascontiguousarray(ctrl, dtype=float),
                  none if userdata is None else np.ascontiguousarray(userdata, dtype=float), out)
    return out


@njit
def _open_loop(m, d, sim, block):
    a = address_of_int64(block, A_SIZE)
    sims = address_of_int64(a[A_SIMS], (a[A_NSIM], 2))
    first, last = sims[sim, 0], sims[sim, 1]
    dv, bv = data_views(d, a, first, last), buffer_views(a)
    for j in range(a[A_J0], a[A_J0] + a[A_K]):
        step_sim(a[A_STEP], m, d, first, last, j, dv, bv)


@batch_callback
def open_loop(m, d, sim, block):
    """What MuJoCo's batch runs on each simulation for commands given per step."""
    _open_loop(address(m), address(d), sim, address(block))


def open_loop_address() -> int:
    return open_loop.address


__all__ = ["Batch", "Call", "Stepping", "buffer_views", "data_views", "field_offsets", "library", "open_loop",
           "read_row", "step_sim"]
