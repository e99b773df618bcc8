"""The closed loop inside the engine's stepping: the cascade and its wrappers flown compiled, chunk by chunk.

A :class:`~mjrotor.control.position_cascade.CascadeController` (with the policies that wrap it in
the scenarios: :class:`~mjrotor.control.battery.BatteryInLoop`,
:class:`~mjrotor.control.failure.RotorFailure`, :class:`~mjrotor.control.takeoff.GroundPhases`,
a world's framed and grouped policies) offers ``compiled_loop(engine)``: the engine then flies a
chunk of steps as one call into compiled code (:func:`closed_loop`, the callback MuJoCo's batch
runs on each simulation) instead of one Python round trip per control tick. At each tick that
callback reads every vehicle's state from MuJoCo, computes its rotor commands with the one text
of the cascade (:func:`mjrotor.control.outer.cascade_command`), applies what the wrappers do to
them (a failed rotor's motor switched off, the battery's cap on w_max, a crashed vehicle
disarmed) and the engine's clamp, and steps the tick's physics steps (:func:`mjrotor.physics.stepper.step_sim`).

What stays in Python, between the compiled stretches (*segments*), is what changes at known times
and is cheap there: the reference, sampled for a segment's ticks at once (a function of time,
:meth:`~mjrotor.control.reference.Reference.samples`); the battery's update (every 0.1 s, from the
rotor speeds at that tick); a rotor failure's switch-off and, ``detect_delay`` later, the
controller's rebuilt allocation; the ground phases' changes by time (spin-up, flight, landing).
A segment ends at the first tick at or after the next such event, and the event is handled
there, with the state at that tick, exactly as the policy's own ``__call__`` would. What depends
on the state at every tick runs compiled: the ground phases' lift-off and land detection, the
battery's "w_max too low" check. In a world whose vehicles are disarmed when they crash, a
chunk is handed back to the engine at every tick with a contact, so that the collision watch
judges it before the next tick, as it does for a Python policy.

:class:`Pilot` is one controller's part of a loop (its vehicles, its reference, what its
wrappers set for a segment); :class:`CompiledLoop` is the engine's side (the segments of a chunk,
the blocks the callback reads: :data:`P_*`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from ..physics import forcemodel as fm
from ..physics.stepper import (
    A_B,
    A_J0,
    A_K,
    A_N,
    A_NSIM,
    A_PROGRAM,
    A_ROW,
    A_SIMS,
    A_SIZE,
    A_STEP,
    buffer_views,
    data_views,
    read_row,
    step_sim,
)
from ..util.constants import MOTOR_OFF
from ..util.jit import address, address_of_double, address_of_int64, batch_callback, njit
from . import inner
from .outer import cascade_command

TICK_TOLERANCE = 1e-9  # s: an event at t is handled at the first tick at or after t - this (the wrappers' own)
CONTROL, GIVEN = 0, 1  # a pilot's mode in a segment: the cascade, or commands given per tick
# the program block (int64): addresses of the arrays below and sizes
P_TICK, P_NTICK, P_TIMES, P_PILOT, P_CTL, P_REF, P_GIVEN, P_MODE = 0, 1, 2, 3, 4, 5, 6, 7
P_CAP, P_OFF, P_FRAME, P_WATCH, P_OUT, P_LAST, P_DISARM, P_OMAX = 8, 9, 10, 11, 12, 13, 14, 15
P_ENGINE_MODE, P_STATUS, P_STOP_ON_CONTACT, P_WORK, P_MEASURED, P_STRIDE, P_FIRST = 16, 17, 18, 19, 20, 21, 22
P_PILOTS = 23
P_SIZE = 24
# P_TIMES, P_REF and P_GIVEN hold every tick of the chunk (P_STRIDE per pilot); a call flies P_NTICK of them from
# P_FIRST; P_MEASURED: its first tick reads the rotor speeds in P_LAST (what the engine reported before the call)
# per vehicle: the frame (scenario origin in the world), the watch (ground phases), the outputs
FR_X, FR_Y, FR_Z, FR_YAW, FR_ON = range(5)
FR_SIZE = 5
W_LAND, W_HOME_Z, W_HEIGHT, W_PRESSED, W_SPEED, W_TIME, W_STILL, W_AIR, W_AIR_Z = range(9)
W_SIZE = 9  # W_STILL: the land detection's "still since" time (NaN: not still), carried across segments
O_AIRBORNE, O_LANDED, O_THRUST, O_CAP_ON = range(4)  # ticks (-1: none); O_CAP_ON in: the battery's check armed
O_SIZE = 4
S_TICKS, S_WHY, S_TICK = range(3)  # per simulation: ticks flown, why it stopped, at which tick
S_SIZE = 3
STOP_NONE, STOP_NONFINITE, STOP_CONTACT, STOP_TIME = 0, 1, 2, 3


class Wrapper(Protocol):
    """What a policy that wraps the cascade adds to a :class:`Pilot`: its events (``next_event``:
    the time of the next one after ``t``; ``at``: handle those due at tick time ``t``, the pilot's
    vehicles' squared rotor speeds then ``rotor_omega2``, (N,) for a pilot of one vehicle), what it
    sets for a segment (``prepare``) and what it reads back from one (``finish``)."""

    def next_event(self, t: float) -> float: ...

    def at(self, t: float, rotor_omega2: np.ndarray) -> None: ...

    def prepare(self, pilot: Pilot, t: float) -> None: ...

    def finish(self, pilot: Pilot, ticks: np.ndarray, out: np.ndarray, watch: np.ndarray) -> None: ...
    # ``ticks``: the times of the chunk's ticks, which ``out``'s tick indices (-1: none) refer to


class Pilot:
    """One controller's part of a compiled closed loop: the engine's vehicles ``vehicles`` it flies,
    the reference it tracks (a function of the ticks' times: (T, 11) rows), and, set per segment
    by its wrappers (outermost first in ``wrappers``): the mode (the cascade, or commands given per
    tick by ``given``), the battery's cap on the commands (``cap``, (n, N)), the rotors switched off
    (``off``), the ground phases' watch; ``frame`` the pose of its scenario's origin in the world
    (a world's vehicle). ``one``: its policy sees one vehicle's state (not a batch's)."""

    def __init__(self, controller: Any, vehicles: Sequence[int], reference: Callable[[np.ndarray], np.ndarray],
                 one: bool) -> None:
        self.controller = controller
        self.vehicles = list(vehicles)
        self.index = np.array(self.vehicles, dtype=np.int64)
        self.reference = reference
        self.one = one
        self.wrappers: list[Wrapper] = []
        self.mode = CONTROL
        self.given: Callable[[np.ndarray], np.ndarray] | None = None
        self.cap: np.ndarray | None = None
        self.cap_on = False  # the battery's "w_max too low" check is armed (its flight has not ended)
        self.off: np.ndarray | None = None
        self.frame: Any = None
        self.watch = np.full(W_SIZE, np.nan)
        self.watch[[W_LAND, W_AIR]] = 0.0

    def wrap(self, wrapper: Wrapper) -> Pilot:
        self.wrappers.insert(0, wrapper)
        return self

    def loop(self, engine: Any, pilots: Sequence[Pilot]) -> CompiledLoop | None:
        """The engine's compiled loop of ``pilots`` (this one among them)."""
        return CompiledLoop.of(engine, list(pilots))


def cascade_pilot(controller: Any, engine: Any, vehicles: Sequence[int] | None, one: bool | None,
                  reference: Callable[[np.ndarray], np.ndarray] | None = None) -> Pilot | None:
    """A pilot of ``controller`` (a CascadeController), or None where the engine cannot fly it compiled
    (an engine without mjrotor's compiled stepping)."""
    if getattr(engine, "stepping", None) is None:
        return None
    vs = list(range(engine.B)) if vehicles is None else list(vehicles)
    flies_one = (not engine.batched) if one is None else one
    return Pilot(controller, vs, reference or controller.reference.samples, flies_one)


class CompiledLoop:
    """The engine's side of a compiled closed loop (:class:`mjrotor.physics.engine.CompiledLoop`)."""

    def __init__(self, engine: Any, pilots: list[Pilot]) -> None:
        self.engine = engine
        self.pilots = pilots
        self.tick = _common_tick(engine, pilots)
        B, N = engine.B, engine.n_rotors
        self.pilot_of = np.full(B, -1, dtype=np.int64)
        for i, p in enumerate(pilots):
            self.pilot_of[p.vehicles] = i
        if (self.pilot_of < 0).any():
            raise ValueError("every vehicle needs a pilot")
        self.frames = np.zeros((B, FR_SIZE))
        for p in pilots:
            if p.frame is not None:
                for v in p.vehicles:
                    x, y, z = p.frame.position
                    self.frames[v] = (x, y, z, p.frame.yaw, 1.0)
        self.last = np.ascontiguousarray(engine.rotor_omega2(engine._state[:, None], engine._omega2_now[:, None])[:, 0])
        self.disarm_crashed = False  # a world's crashed vehicles are disarmed (mjrotor.scenarios.in_world)
        self.failure: Exception | None = None
        self.omega2_max = np.ascontiguousarray(engine.omega2_max, dtype=float)
        self.n_rotors = N

    @classmethod
    def of(cls, engine: Any, pilots: list[Pilot]) -> CompiledLoop | None:
        if any(p is None for p in pilots):
            return None
        return cls(engine, pilots)

    # -- the engine's call -------------------------------------------------------------------------
    def fly(self, engine: Any, step: int, k: int, starts: np.ndarray, wind: np.ndarray | None,
            dist: np.ndarray | None, buffers: Any) -> int:
        """Steps ``step`` .. ``step + k`` into ``buffers``; returns the steps flown (k, or the steps up
        to a tick that handed back: a non-finite command (then :attr:`failure`), a contact)."""
        t0 = float(engine._state[0, engine.layout.time])  # the state time at each step, as MuJoCo accumulates it
        times = np.fromiter(itertools.accumulate(itertools.repeat(engine.dt, k), initial=t0), float, k + 1)
        tick_at = np.arange(0, k, self.tick)  # the steps at which the ticks start
        ticks = np.ascontiguousarray(times[tick_at])
        n_ticks, done = len(tick_at), 0
        chunk = _Chunk(self, engine, ticks, starts, wind, dist, buffers)
        # the rotor speeds the engine reports now (after set_state: the initial ones, not those of its rotor
        # states, which round them); the first tick of the call reads these, later ones the rotor states
        self.last[:] = engine._omega2_now
        while done < n_ticks:
            t_now = float(ticks[done])
            nxt = math.inf
            for p in self.pilots:  # what is due at this tick, as each policy's own call would do it
                if p.wrappers:
                    if done == 0:
                        omega2 = engine._omega2_now[p.index]
                    else:
                        rows = buffers.states[p.index, tick_at[done] - 1]
                        omega2 = engine.rotor_omega2(rows[:, None], self.last[p.index][:, None])[:, 0]
                    omega2 = omega2[0] if p.one else omega2
                    for w in p.wrappers:
                        w.at(t_now, omega2)
                        nxt = min(nxt, w.next_event(t_now))
            end = n_ticks
            if nxt < math.inf:  # the segment ends at the first later tick at or after the next event
                end = max(done + 1, int(np.searchsorted(ticks, nxt - TICK_TOLERANCE, side="left")))
                end = min(end, n_ticks)
            flown = chunk.fly(done, end, int(tick_at[end]) if end < n_ticks else k)
            done += flown
            if done < end:  # handed back early
                return int(tick_at[done]) if done < n_ticks else k
        return k


class _Chunk:
    """The arrays the callback reads for one chunk of steps, filled anew for each segment of it."""

    def __init__(self, loop: CompiledLoop, engine: Any, ticks: np.ndarray, starts: np.ndarray,
                 wind: np.ndarray | None, dist: np.ndarray | None, buffers: Any) -> None:
        self.loop, self.engine, self.ticks, self.buffers = loop, engine, ticks, buffers
        B, N, T, P = engine.B, loop.n_rotors, len(ticks), len(loop.pilots)
        self.ref, self.given = np.zeros((P, T, 11)), np.zeros((P, T, N))
        self.mode = np.zeros(P, dtype=np.int64)
        self.cap, self.off = np.full((B, N), np.inf), np.zeros((B, N), dtype=np.int64)
        self.watch, self.out = np.zeros((B, W_SIZE)), np.full((B, O_SIZE), -1, dtype=np.int64)
        self.disarm = np.zeros(B, dtype=np.int64)
        self.status = np.zeros((engine.stepping.batch.nsim, S_SIZE), dtype=np.int64)
        self.ctls: list[Any] = [None] * P
        self.sampled = [False] * P
        self.ctl_addr = np.zeros(P, dtype=np.int64)
        self.program = program = np.zeros(P_SIZE, dtype=np.int64)
        program[P_TICK], program[P_STRIDE], program[P_PILOTS] = loop.tick, T, P
        for slot, array in ((P_TIMES, ticks), (P_PILOT, loop.pilot_of), (P_CTL, self.ctl_addr), (P_REF, self.ref),
                            (P_GIVEN, self.given), (P_MODE, self.mode), (P_CAP, self.cap), (P_OFF, self.off),
                            (P_FRAME, loop.frames), (P_WATCH, self.watch), (P_OUT, self.out), (P_LAST, loop.last),
                            (P_DISARM, self.disarm), (P_OMAX, loop.omega2_max), (P_STATUS, self.status)):
            program[slot] = array.ctypes.data
        program[P_ENGINE_MODE] = engine.mode
        program[P_STOP_ON_CONTACT] = int(loop.disarm_crashed and B > 1 and buffers.ncon is not None)
        program[P_WORK] = inner.work_size(N)
        self.call = engine.stepping.call(0, starts, buffers.ctrl, buffers.states, wind=wind, dist=dist,
                                         ncon=buffers.ncon, force=buffers.force, suspect=buffers.suspect,
                                         bounds=buffers.bounds)
        self.call.set_program(program)

    def fly(self, first: int, end: int, j1: int) -> int:
        """Fly ticks ``first`` .. ``end`` (steps up to ``j1``) compiled; returns the ticks flown."""
        loop, engine, program = self.loop, self.engine, self.program
        T = end - first
        ticks = self.ticks[first:end]
        for i, p in enumerate(loop.pilots):
            if self.ctls[i] is not p.controller.ctl:  # a failure rebuilds the controller's row
                self.ctls[i] = np.ascontiguousarray(p.controller.ctl)
                self.ctl_addr[i] = self.ctls[i].ctypes.data
            p.given, p.cap, p.off, p.cap_on = None, None, None, False
            for w in reversed(p.wrappers):  # innermost first
                w.prepare(p, float(ticks[0]))
            self.mode[i] = GIVEN if p.given is not None else CONTROL
            if p.given is not None:
                self.given[i, first:end] = p.given(ticks)
            elif not self.sampled[i]:  # a function of time: sampled once for the chunk's ticks
                self.ref[i] = p.reference(self.ticks)
                self.sampled[i] = True
            vs = p.index
            self.cap[vs] = np.inf if p.cap is None else p.cap
            self.off[vs] = 0 if p.off is None else p.off
            self.watch[vs] = p.watch
            self.out[vs] = -1
            self.out[vs, O_CAP_ON] = 1 if p.cap_on else 0
        if loop.disarm_crashed and engine.watch is not None:
            self.disarm[list(engine.watch.crashed)] = 1
        program[P_NTICK], program[P_FIRST] = T, first
        program[P_MEASURED] = 1 if first == 0 else 0
        block = self.call.block
        block[A_J0] = int(first * loop.tick)
        block[A_K] = j1 - block[A_J0]
        engine.stepping.batch.apply(closed_loop.address, block)
        status = self.status
        flown = int(status[0, S_TICKS]) if len(status) == 1 else int(status[:, S_TICKS].min())
        for p in loop.pilots:  # their outputs are ticks of the chunk
            for w in p.wrappers:
                w.finish(p, self.ticks, self.out[p.index], self.watch[p.index])
        bad = status[:, S_WHY] == STOP_NONFINITE
        if bad.any():
            s = int(np.argmax(bad))
            at = int(status[s, S_TICK])
            v = int(engine.stepping.sims[s, 0])
            loop.failure = engine.nonfinite_command(float(ticks[at]), self.buffers.ctrl[v, (first + at) * loop.tick])
        return flown


def _common_tick(engine: Any, pilots: Sequence[Pilot]) -> int:
    from ..physics.checks import steps_per_tick

    ticks = {steps_per_tick(p.controller.period, engine.dt) for p in pilots}
    if len(ticks) != 1:
        raise ValueError("the pilots of one loop must share a control period")
    return ticks.pop()


# --- the compiled part ---------------------------------------------------------------------------
@njit
def _local_state(row, frame, s):
    """The state the controller sees (its scenario's frame, :func:`mjrotor.types.frames.to_local`)
    from a state row [time, p (3), q (4), v (3), w (3), ...] into s (13)."""
    for i in range(13):
        s[i] = row[1 + i]
    if frame[FR_ON] == 0.0:
        return
    dx, dy, dz = row[1] - frame[FR_X], row[2] - frame[FR_Y], row[3] - frame[FR_Z]
    yaw = frame[FR_YAW]
    if yaw == 0.0:
        s[0], s[1], s[2] = dx, dy, dz
        return
    c, sn = math.cos(yaw), math.sin(yaw)
    s[0], s[1], s[2] = dx * c + dy * sn, -dx * sn + dy * c, dz  # (p - origin) R(yaw)
    vx, vy = row[8], row[9]
    s[7], s[8] = vx * c + vy * sn, -vx * sn + vy * c
    hw, hz = math.cos(-0.5 * yaw), math.sin(-0.5 * yaw)  # q(-yaw) * q
    qw, qx, qy, qz = row[4], row[5], row[6], row[7]
    s[3] = hw * qw - hz * qz
    s[4] = hw * qx - hz * qy
    s[5] = hw * qy + hz * qx
    s[6] = hw * qz + hz * qw


@njit
def _rotor_omega2(engine_mode, row, size, n, last, oa):
    """The measured Omega of a state row (the engine's rotor_omega2): from the rotor states, or
    ``last`` (the last command of a motor without lag, what the engine reported before a call)."""
    act = size - n
    for i in range(n):
        if engine_mode == fm.MODE_OMEGA:
            a = max(row[act + i], 0.0)
            oa[i] = a * a
        elif engine_mode == fm.MODE_OMEGA2_FILTER:
            oa[i] = max(row[act + i], 0.0)
        else:
            oa[i] = last[i]


@njit
def _landed(watch, t, z, vz, z_ref):
    """The ground phases' land detection (control.takeoff.GroundPhases._landed) at tick time t."""
    down = z < watch[W_HOME_Z] + watch[W_HEIGHT] or z_ref < z - watch[W_PRESSED]
    if down and abs(vz) < watch[W_SPEED]:
        if math.isnan(watch[W_STILL]):
            watch[W_STILL] = t
        return t - watch[W_STILL] >= watch[W_TIME] - TICK_TOLERANCE
    watch[W_STILL] = math.nan
    return False


@njit
def _program_views(a, p):
    """The arrays of the program block ``p`` (call block ``a``): pilot (B,), ctl (P,) addresses, ref
    (P, T, 11), given (P, T, N), mode (P,), cap, off (B, N), frame (B, FR_SIZE), watch (B, W_SIZE),
    out (B, O_SIZE), last (B, N), disarm (B,), omax (B, N), status (nsim, S_SIZE), times (T,)."""
    B, P, T, n = a[A_B], p[P_PILOTS], p[P_STRIDE], a[A_N]
    return (address_of_int64(p[P_PILOT], B), address_of_int64(p[P_CTL], P), address_of_double(p[P_REF], (P, T, 11)),
            address_of_double(p[P_GIVEN], (P, T, n)), address_of_int64(p[P_MODE], P),
            address_of_double(p[P_CAP], (B, n)), address_of_int64(p[P_OFF], (B, n)),
            address_of_double(p[P_FRAME], (B, FR_SIZE)), address_of_double(p[P_WATCH], (B, W_SIZE)),
            address_of_int64(p[P_OUT], (B, O_SIZE)), address_of_double(p[P_LAST], (B, n)),
            address_of_int64(p[P_DISARM], B), address_of_double(p[P_OMAX], (B, n)),
            address_of_int64(p[P_STATUS], (a[A_NSIM], S_SIZE)), address_of_double(p[P_TIMES], T))


@njit
def _command(p, pv, v, i, t, row, oa, s, u, cmd, work):  # i: the tick's index in the chunk
    """Vehicle v's rotor commands ``cmd`` (N) at tick i (time t) from its state row: its pilot's mode,
    the ground phases' watch, the cascade, then the wrappers (rotors off, the battery's cap), a
    crashed vehicle disarmed, and the engine's clamp. Returns False for a non-finite command."""
    pilots, ctls, refs, given, modes, caps, offs, frames, watches, outs, lasts, disarm, omaxs = pv[:13]
    n = cmd.shape[0]
    pilot = pilots[v]
    out, watch = outs[v], watches[v]
    if modes[pilot] == GIVEN or out[O_LANDED] >= 0:
        for r in range(n):
            cmd[r] = given[pilot, i, r] if out[O_LANDED] < 0 else 0.0
    else:
        _local_state(row, frames[v], s)
        ref = refs[pilot, i]
        if watch[W_AIR] != 0.0 and out[O_AIRBORNE] < 0 and s[2] > watch[W_AIR_Z]:
            out[O_AIRBORNE] = i
        landed = watch[W_LAND] != 0.0 and _landed(watch, t, s[2], s[9], ref[2])
        if landed:
            out[O_LANDED] = i
            for r in range(n):
                cmd[r] = 0.0
        else:
            at = ctls[pilot]
            ctl = address_of_double(at, int(address_of_double(at + 8 * inner.C_LENGTH, 1)[0]))
            cascade_command(ctl, s, oa, ref, u, cmd, work)
    off, cap = offs[v], caps[v]
    for r in range(n):
        if off[r] != 0:
            cmd[r] = MOTOR_OFF
    if out[O_CAP_ON] != 0 and out[O_THRUST] < 0:
        for r in range(n):
            if cmd[r] > cap[r] * (1.0 + 1e-12):
                out[O_THRUST] = i
                break
    for r in range(n):
        if not cmd[r] < 0.0 and cmd[r] > cap[r]:
            cmd[r] = cap[r]
    if disarm[v] != 0:
        for r in range(n):
            cmd[r] = 0.0
    omax, last = omaxs[v], lasts[v]
    for r in range(n):
        c = cmd[r]
        if not math.isfinite(c):
            return False
        clipped = min(max(c, 0.0), omax[r])
        cmd[r] = MOTOR_OFF if p[P_ENGINE_MODE] == fm.MODE_OMEGA and c < 0.0 else clipped
        last[r] = clipped
    return True


@njit
def _closed_loop(m, d, sim, block):
    a = address_of_int64(block, A_SIZE)
    p = address_of_int64(a[A_PROGRAM], P_SIZE)
    pv = _program_views(a, p)
    sims = address_of_int64(a[A_SIMS], (a[A_NSIM], 2))
    first, last = sims[sim, 0], sims[sim, 1]
    dv, bv = data_views(d, a, first, last), buffer_views(a)
    ctrl, ncon = bv[1], bv[6]
    lasts, status, times = pv[10], pv[13][sim], pv[14]
    n, tick, step = a[A_N], p[P_TICK], a[A_STEP]
    j0, j1 = a[A_J0], a[A_J0] + a[A_K]
    size = a[A_ROW]
    row = np.empty(size)
    s, u = np.empty(13), np.empty(6)
    oa, cmd = np.empty(n), np.empty(n)
    work = np.empty(p[P_WORK])
    i0 = p[P_FIRST]
    i = i0  # the tick, in the chunk
    j = j0
    while j < j1:
        k = min(tick, j1 - j)
        for v in range(first, last):
            read_row(dv, bv[0][v], row)
            if row[0] != times[i]:  # MuJoCo reset the state (a bad acceleration): the engine's checks say so
                status[S_TICKS], status[S_WHY], status[S_TICK] = i - i0, STOP_TIME, i - i0
                return
            mode = p[P_ENGINE_MODE] if i > i0 or p[P_MEASURED] == 0 else fm.MODE_DIRECT
            _rotor_omega2(mode, row, size, n, lasts[v], oa)
            if not _command(p, pv, v, i, times[i], row, oa, s, u, cmd, work):
                status[S_TICKS], status[S_WHY], status[S_TICK] = i - i0, STOP_NONFINITE, i - i0
                for r in range(n):
                    ctrl[v, j, r] = cmd[r]
                return
            for jj in range(j, j + k):
                for r in range(n):
                    ctrl[v, jj, r] = cmd[r]
        touched = False
        for jj in range(j, j + k):
            step_sim(step, m, d, first, last, jj, dv, bv)
            if p[P_STOP_ON_CONTACT] != 0 and ncon[first, jj] > 0:
                touched = True
        i += 1
        j += k
        if touched:
            status[S_TICKS], status[S_WHY], status[S_TICK] = i - i0, STOP_CONTACT, i - i0
            return
    status[S_TICKS], status[S_WHY] = i - i0, STOP_NONE


@batch_callback
def closed_loop(m, d, sim, block):
    """What MuJoCo's batch runs on each simulation for a closed loop flown compiled."""
    _closed_loop(address(m), address(d), sim, address(block))
