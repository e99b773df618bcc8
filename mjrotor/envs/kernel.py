"""The environments' step, fused: one compiled call flies every world one action, scores it and
starts the next episode of the worlds whose episode ended.

:func:`step_worlds` is one ``numba.njit(parallel=True)`` kernel (:mod:`mjrotor.util.jit`) over the worlds,
held in blocks of ``LANES`` worlds
(:mod:`mjrotor.physics.newton_euler`: structure of arrays, one row of lanes per quantity), a run
of blocks per thread. For each block it runs, per control tick, world by world the action mapping
and (``ctbr``) the cascade's inner loops for thrust and body rates
(:func:`mjrotor.control.inner.rate_command`: the rate loop, the allocator, the motor-lag lead and
the yaw-reaction feedforward), the clip to [0, w_max^2], then every physics step of the tick for
the whole block at once (:func:`mjrotor.physics.newton_euler.advance_block`: the analytic
model's RK4 or semi-implicit Euler in the quaternion representation, vectorised across the
block's worlds), and after the last tick, world by world, the step count, the reward, crash and
truncation (:func:`mjrotor.envs.tasks.outcome_world`), the episode's return and the observation;
then (``autoreset``) a finished world's last observation and episode are kept and its next
episode drawn (:func:`reset_world`: parameters, start and task from counter-based draws, so that
world i of a vector environment seeded s draws what a single environment seeded s + i draws).

The kernels take a few named structures (``NamedTuple`` s of arrays and numbers, which numba
types as tuples: a field is read by name at no cost, they compile as fast as separate arguments
and their machine code is cached): :class:`Config` (the step's constants), :class:`Worlds` (the
blocks), :class:`Episodes` (per-world counters, outputs and what a finished episode leaves),
:class:`~mjrotor.envs.tasks.TaskArrays`, :class:`Draws` (what a reset draws from) and :class:`Scratch`. Every array
is the caller's, allocated once (:class:`~mjrotor.envs.fleet.Fleet`); each world is computed
alone, so its numbers do not depend on how many worlds run beside it or on the threads. The
``cta`` mode's attitude loop stays in numpy (:meth:`Fleet.step <mjrotor.envs.fleet.Fleet.step>`);
the kernel then only scores.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..control.inner import WORK, rate_command
from ..physics import newton_euler as ne
from ..physics.newton_euler import LANES, QUAT_STATE, advance_block, block_work
from ..util.jit import njit, njit_inline, njit_parallel, prange
from .tasks import TRACK, WAYPOINT_COUNT, WAYPOINTS, outcome_world, reference_world

MODE_ROTORS, MODE_CTBR, MODE_SCORE = 0, 1, 2  # MODE_SCORE: commands flown already (cta): score only
ROTOR_NONE, ROTOR_OMEGA, ROTOR_OMEGA2 = 0, 1, 2  # the rotor state the physics carries
L = LANES

# an episode's draws (slots of :func:`uniform`): the start, the task, then the parameters
START_SLOTS = 12  # position offset 3, attitude 3, velocity 3, body rates 3
TASK_SLOTS = 16
# what can be randomised (rows of Draws.ranges: on, low, high)
R_MASS, R_INERTIA, R_B, R_D, R_TAU, R_WIND = range(6)
RANDOMIZED = ("mass", "inertia", "b", "d", "motor_time_constant", "wind")
# a world's report row: mass, principal inertia (3), b, d, time-constant factors (N each), wind (3)
REPORT_MASS, REPORT_INERTIA, REPORT_ROTORS = 0, 1, 4


def slots(n_rotors: int) -> int:
    """Draws per episode."""
    return START_SLOTS + TASK_SLOTS + 4 + 3 * n_rotors + 2


def report_size(n_rotors: int) -> int:
    return REPORT_ROTORS + 3 * n_rotors + 3


class Config(NamedTuple):
    """A step's constants."""

    mode: int  # MODE_*
    ticks: int  # control ticks per action
    substeps: int  # physics steps per control tick
    h: float  # s, the physics step
    rk4: bool  # RK4, else semi-implicit Euler
    rotor_state: int  # ROTOR_*
    task: int  # tasks.HOVER, WAYPOINTS, TRACK
    action_hz: float
    max_steps: int  # actions per episode
    autoreset: bool  # start a finished world's next episode in the same step
    thrust_max: float  # N, the collective thrust of action +1 (ctbr)
    rate_limit: np.ndarray  # (3,) rad/s of a body-rate action of 1 (ctbr)
    omega_max: np.ndarray  # (N,) rad/s
    omega2_max: np.ndarray  # (N,)
    ctl: np.ndarray  # the packed inner loops (control.inner.constants)


class Worlds(NamedTuple):
    """The worlds as blocks (nb, rows LANES) of :mod:`mjrotor.physics.newton_euler`, and how many."""

    y: np.ndarray  # the state, quaternion representation (13 + N rows)
    cmd: np.ndarray  # the rotors' commands Omega_c (N rows)
    drive: np.ndarray  # the wind (and disturbance) (newton_euler.DRIVE rows)
    prm: np.ndarray  # the parameters (newton_euler's P_* and K_* rows)
    active: int  # worlds (the last block's other lanes are padding)


class Episodes(NamedTuple):
    """Per world (B,): the episode's counters and this step's outputs; and what a finished
    episode leaves (rows of the worlds where ``done``)."""

    keys: np.ndarray  # uint64: the world's key (seed + i)
    number: np.ndarray  # int64: the episode's number (0 first)
    steps: np.ndarray  # int64: actions taken in the episode
    returns: np.ndarray  # the episode's return so far
    obs: np.ndarray  # (B, 18 + N) float32
    reward: np.ndarray
    terminated: np.ndarray  # bool: crashed this step
    truncated: np.ndarray  # bool: the episode's duration reached
    position_error: np.ndarray  # m
    report: np.ndarray  # (B, report_size): the parameters of the world's episode
    done: np.ndarray  # bool: the episode ended this step (and, with autoreset, the next one began)
    final_obs: np.ndarray  # (B, 18 + N) float32: the last observation of an ended episode
    final_return: np.ndarray
    final_steps: np.ndarray  # int64
    final_report: np.ndarray  # (B, report_size)


class Draws(NamedTuple):
    """What a new episode is drawn from."""

    nominal: np.ndarray  # (P,) the airframe's parameter row
    unit_gamma: np.ndarray  # (N, 9): per rotor a_i, xi_i x a_i, P_i a_i: Gamma_B's column b (a; xi x a) + d (0; P a)
    hover: np.ndarray  # (N,) rad/s: the start's rotor speeds
    ranges: np.ndarray  # (6, 3): R_* rows (on, low, high)
    spread: float  # the start's scale
    home: np.ndarray  # (3,) m: the start of hover and waypoints


class Scratch(NamedTuple):
    """Per run of blocks (one row per thread): the physics' work and the inner loops'."""

    physics: np.ndarray  # (chunks, newton_euler.block_work)
    measured: np.ndarray  # (chunks, N): Omega as the controller measures it
    demand: np.ndarray  # (chunks, 6): [Fx Fy Fz Tphi Ttheta Tpsi]
    commands: np.ndarray  # (chunks, N): the inner loops' rotor commands
    inner: np.ndarray  # (chunks, control.inner.work_size)


def scratch(chunks: int, state_size: int, n_rotors: int) -> Scratch:
    """The fused step's scratch for ``chunks`` runs of blocks, allocated once by the caller."""
    return Scratch(np.zeros((chunks, int(block_work(state_size)))), np.zeros((chunks, n_rotors)),
                   np.zeros((chunks, 6)), np.zeros((chunks, n_rotors)), np.zeros((chunks, WORK * n_rotors)))


# --- draws: counter-based, one number per (world key, episode, slot) -----------------------------

_GOLDEN, _MIX1, _MIX2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0


@njit_inline
def splitmix(x):
    """splitmix64 (Steele, Lea, Flood 2014): a well-mixed 64-bit hash (wrapping uint64)."""
    z = x + _GOLDEN
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@njit_inline
def episode_hash(key, episode):
    return splitmix(splitmix(key) ^ splitmix(np.uint64(episode)))


@njit_inline
def uniform(hashed, slot):
    """Draw ``slot`` in [0, 1) of an episode (``hashed``: :func:`episode_hash`)."""
    return float(splitmix(hashed + np.uint64(slot)) >> _S11) * _INV53


@njit_inline
def between(u, low, high):
    return low + (high - low) * u


# --- a world's state in its block ------------------------------------------------------------


@njit_inline
def rotor_omega2(y, j, rotor_state, cmd, omega2_max, i):
    """Rotor i's Omega = w^2 of lane j as a controller measures it (the state, or the command)."""
    x = y[(QUAT_STATE + i) * L + j]
    if rotor_state == ROTOR_OMEGA:
        w = max(x, 0.0)
        return w * w
    if rotor_state == ROTOR_OMEGA2:
        return max(x, 0.0)
    return min(max(cmd[i * L + j], 0.0), omega2_max[i])


@njit_inline
def write_observation(b, y, j, cmd, rpx, rpy, rpz, rvx, rvy, rvz, rotor_state, omega_max, omega2_max, obs):
    """World b's observation (lane j of its block y) into ``obs[b]`` (float32): reference - position
    (3), reference velocity - velocity (3), R row-major (9), body rates (3), rotor speeds / w_max (N)."""
    obs[b, 0], obs[b, 1], obs[b, 2] = rpx - y[j], rpy - y[L + j], rpz - y[2 * L + j]
    obs[b, 3], obs[b, 4], obs[b, 5] = rvx - y[7 * L + j], rvy - y[8 * L + j], rvz - y[9 * L + j]
    qw, qx, qy, qz = y[3 * L + j], y[4 * L + j], y[5 * L + j], y[6 * L + j]
    obs[b, 6] = 1.0 - 2.0 * (qy * qy + qz * qz)
    obs[b, 7] = 2.0 * (qx * qy - qw * qz)
    obs[b, 8] = 2.0 * (qx * qz + qw * qy)
    obs[b, 9] = 2.0 * (qx * qy + qw * qz)
    obs[b, 10] = 1.0 - 2.0 * (qx * qx + qz * qz)
    obs[b, 11] = 2.0 * (qy * qz - qw * qx)
    obs[b, 12] = 2.0 * (qx * qz - qw * qy)
    obs[b, 13] = 2.0 * (qy * qz + qw * qx)
    obs[b, 14] = 1.0 - 2.0 * (qx * qx + qy * qy)
    obs[b, 15], obs[b, 16], obs[b, 17] = y[10 * L + j], y[11 * L + j], y[12 * L + j]
    for i in range(omega_max.shape[0]):
        obs[b, 18 + i] = math.sqrt(rotor_omega2(y, j, rotor_state, cmd, omega2_max, i)) / omega_max[i]


@njit
def observe_world(b, t, cfg, worlds, tasks, obs):
    """World b's observation at its episode time t into ``obs[b]`` (:func:`write_observation`)."""
    blk, j = b // L, b % L
    rpx, rpy, rpz, rvx, rvy, rvz = reference_world(cfg.task, b, t, tasks.points, tasks.waypoint, tasks.phase,
                                                   tasks.heading)
    write_observation(b, worlds.y[blk], j, worlds.cmd[blk], rpx, rpy, rpz, rvx, rvy, rvz, cfg.rotor_state,
                      cfg.omega_max, cfg.omega2_max, obs)


# --- a new episode -----------------------------------------------------------------------------


@njit
def reset_world(b, cfg, worlds, episodes, tasks, draws):
    """Start world b's next episode: its parameters, start state and task from the episode's
    draws (:func:`uniform`), its counters at 0 and its observation."""
    blk, j = b // L, b % L
    y, cmd, drive, prm = worlds.y[blk], worlds.cmd[blk], worlds.drive[blk], worlds.prm[blk]
    N = cfg.omega_max.shape[0]
    episodes.number[b] += 1
    hashed = episode_hash(episodes.keys[b], episodes.number[b])
    # the parameters: factors on the airframe's (Gamma_B follows b and d, eq. 16)
    nominal, r = draws.nominal, draws.ranges
    at = START_SLOTS + TASK_SLOTS
    rep = episodes.report[b]
    mass = nominal[ne.P_MASS]
    if r[R_MASS, 0] != 0.0:
        mass = mass * between(uniform(hashed, at), r[R_MASS, 1], r[R_MASS, 2])
    prm[ne.P_MASS * L + j] = mass
    rep[REPORT_MASS] = mass
    for c in range(3):  # I' = D I D, D = diag(sqrt(f)): the principal moments scale by f; I'^-1 = D^-1 I^-1 D^-1
        for e in range(3):
            fc = between(uniform(hashed, at + 1 + c), r[R_INERTIA, 1], r[R_INERTIA, 2]) if r[R_INERTIA, 0] else 1.0
            fe = between(uniform(hashed, at + 1 + e), r[R_INERTIA, 1], r[R_INERTIA, 2]) if r[R_INERTIA, 0] else 1.0
            rc, re_ = math.sqrt(fc), math.sqrt(fe)
            prm[(ne.P_INERTIA + 3 * c + e) * L + j] = nominal[ne.P_INERTIA + 3 * c + e] * rc * re_
            prm[(ne.P_INVERSE_INERTIA + 3 * c + e) * L + j] = nominal[ne.P_INVERSE_INERTIA + 3 * c + e] / rc / re_
        rep[REPORT_INERTIA + c] = prm[(ne.P_INERTIA + 4 * c) * L + j]
    for i in range(N):
        k = ne.HEADER + i * ne.ROTOR
        bi, di, scale = nominal[k + ne.K_B], nominal[k + ne.K_D], 1.0
        if r[R_B, 0] != 0.0:
            bi = bi * between(uniform(hashed, at + 4 + i), r[R_B, 1], r[R_B, 2])
        if r[R_D, 0] != 0.0:
            di = di * between(uniform(hashed, at + 4 + N + i), r[R_D, 1], r[R_D, 2])
        if r[R_TAU, 0] != 0.0:
            scale = between(uniform(hashed, at + 4 + 2 * N + i), r[R_TAU, 1], r[R_TAU, 2])
        u = draws.unit_gamma[i]
        for c in range(3):  # eq. (13): b a_i; eq. (14): b xi_i x a_i + P_i d a_i
            prm[(k + ne.K_GAMMA + c) * L + j] = bi * u[c]
            prm[(k + ne.K_GAMMA + 3 + c) * L + j] = bi * u[3 + c] + di * u[6 + c]
        prm[(k + ne.K_B) * L + j], prm[(k + ne.K_D) * L + j] = bi, di
        for key in (ne.K_TAU_UP, ne.K_TAU_DOWN, ne.K_TAU):
            prm[(k + key) * L + j] = nominal[k + key] * scale
        rep[REPORT_ROTORS + i], rep[REPORT_ROTORS + N + i], rep[REPORT_ROTORS + 2 * N + i] = bi, di, scale
    wx = wy = 0.0
    if r[R_WIND, 0] != 0.0:  # a steady horizontal wind in a uniform direction
        speed = between(uniform(hashed, at + 4 + 3 * N), r[R_WIND, 1], r[R_WIND, 2])
        heading = 2.0 * math.pi * uniform(hashed, at + 5 + 3 * N)
        wx, wy = speed * math.cos(heading), speed * math.sin(heading)
    for m in range(3):  # held over the step: the same at its start, middle and end
        drive[(ne.D_WIND + 3 * m) * L + j], drive[(ne.D_WIND + 3 * m + 1) * L + j] = wx, wy
        drive[(ne.D_WIND + 3 * m + 2) * L + j] = 0.0
    o = REPORT_ROTORS + 3 * N
    rep[o], rep[o + 1], rep[o + 2] = wx, wy, 0.0
    # the task
    sx, sy, sz = draws.home[0], draws.home[1], draws.home[2]
    if cfg.task == WAYPOINTS:
        for c in range(WAYPOINT_COUNT):
            tasks.points[b, c, 0] = between(uniform(hashed, START_SLOTS + c), -2.0, 2.0)
            tasks.points[b, c, 1] = between(uniform(hashed, START_SLOTS + WAYPOINT_COUNT + c), -2.0, 2.0)
            tasks.points[b, c, 2] = between(uniform(hashed, START_SLOTS + 2 * WAYPOINT_COUNT + c), 0.5, 2.0)
        tasks.waypoint[b] = 0
    elif cfg.task == TRACK:
        tasks.phase[b] = 2.0 * math.pi * uniform(hashed, START_SLOTS)
        tasks.heading[b] = 2.0 * math.pi * uniform(hashed, START_SLOTS + 1)
        sx, sy, sz, _, _, _ = reference_world(TRACK, b, 0.0, tasks.points, tasks.waypoint, tasks.phase, tasks.heading)
    # the start: around the task's, tilted, moving and turning
    s = draws.spread
    y[j] = sx + s * between(uniform(hashed, 0), -0.5, 0.5)
    y[L + j] = sy + s * between(uniform(hashed, 1), -0.5, 0.5)
    y[2 * L + j] = sz + s * between(uniform(hashed, 2), -0.5, 0.5)
    roll = s * between(uniform(hashed, 3), -1.0, 1.0) * 0.35
    pitch = s * between(uniform(hashed, 4), -1.0, 1.0) * 0.35
    yaw = s * between(uniform(hashed, 5), -1.0, 1.0) * math.pi
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy_ = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    y[3 * L + j] = cr * cp * cy + sr * sp * sy_
    y[4 * L + j] = sr * cp * cy - cr * sp * sy_
    y[5 * L + j] = cr * sp * cy + sr * cp * sy_
    y[6 * L + j] = cr * cp * sy_ - sr * sp * cy
    for c in range(3):
        y[(7 + c) * L + j] = s * between(uniform(hashed, 6 + c), -0.5, 0.5)
        y[(10 + c) * L + j] = s * between(uniform(hashed, 9 + c), -0.5, 0.5)
    for i in range(N):
        w = draws.hover[i]
        y[(QUAT_STATE + i) * L + j] = w * w if cfg.rotor_state == ROTOR_OMEGA2 else w
        cmd[i * L + j] = w * w
    episodes.steps[b] = 0
    episodes.returns[b] = 0.0
    observe_world(b, 0.0, cfg, worlds, tasks, episodes.obs)


@njit
def reset_worlds(idx, cfg, worlds, episodes, tasks, draws):
    """:func:`reset_world` for the worlds ``idx``."""
    for m in range(idx.shape[0]):
        reset_world(idx[m], cfg, worlds, episodes, tasks, draws)


@njit
def observe_worlds(idx, cfg, worlds, episodes, tasks):
    """The observation of the worlds ``idx`` into their rows of ``episodes.obs``."""
    for m in range(idx.shape[0]):
        b = idx[m]
        observe_world(b, episodes.steps[b] / cfg.action_hz, cfg, worlds, tasks, episodes.obs)


# --- the step -------------------------------------------------------------------------------


@njit
def step_chunk(lo, hi, c, actions, cfg, worlds, episodes, tasks, draws, work):
    """The action period, score and (autoreset) new episodes of the blocks lo .. hi - 1 on run c's
    scratch (see :func:`step_worlds`)."""
    N = cfg.omega_max.shape[0]
    phys, oa, u, cl, iw = work.physics[c], work.measured[c], work.demand[c], work.commands[c], work.inner[c]
    ctl = cfg.ctl
    for blk in range(lo, hi):
        first = blk * L
        lanes = min(L, worlds.active - first)  # the worlds of this block (the rest: padding)
        y, cmd, drive, prm = worlds.y[blk], worlds.cmd[blk], worlds.drive[blk], worlds.prm[blk]
        if cfg.mode != MODE_SCORE:
            for _ in range(cfg.ticks):
                for j in range(lanes):  # the controller, world by world
                    a = actions[first + j]
                    if cfg.mode == MODE_ROTORS:
                        for i in range(N):
                            w = 0.5 * (a[i] + 1.0) * cfg.omega_max[i]
                            cl[i] = w * w
                    else:
                        for i in range(N):
                            oa[i] = rotor_omega2(y, j, cfg.rotor_state, cmd, cfg.omega2_max, i)
                        thrust = 0.5 * (a[0] + 1.0) * cfg.thrust_max
                        rate_command(ctl, y[10 * L + j], y[11 * L + j], y[12 * L + j], thrust,
                                     a[1] * cfg.rate_limit[0], a[2] * cfg.rate_limit[1], a[3] * cfg.rate_limit[2],
                                     oa, u, cl, iw)
                    for i in range(N):
                        cmd[i * L + j] = min(max(cl[i], 0.0), cfg.omega2_max[i])
                advance_block(y, cmd, drive, prm, cfg.h, cfg.substeps, cfg.rk4, phys, lanes)  # every world at once
        for j in range(lanes):  # the score, world by world
            b = first + j
            if cfg.mode != MODE_SCORE:
                episodes.steps[b] += 1
            t = episodes.steps[b] / cfg.action_hz
            rpx, rpy, rpz, rvx, rvy, rvz = reference_world(cfg.task, b, t, tasks.points, tasks.waypoint, tasks.phase,
                                                           tasks.heading)
            r, crashed, e_p = outcome_world(cfg.task, b, y, j, rpx, rpy, rpz, rvx, rvy, rvz, tasks.waypoint)
            episodes.reward[b], episodes.terminated[b], episodes.position_error[b] = r, crashed, e_p
            ended = episodes.steps[b] >= cfg.max_steps and not crashed
            episodes.truncated[b] = ended
            episodes.returns[b] += r
            if cfg.task == WAYPOINTS:  # the waypoint reached: the next is the observation's reference
                rpx, rpy, rpz, rvx, rvy, rvz = reference_world(cfg.task, b, t, tasks.points, tasks.waypoint,
                                                               tasks.phase, tasks.heading)
            write_observation(b, y, j, cmd, rpx, rpy, rpz, rvx, rvy, rvz, cfg.rotor_state, cfg.omega_max,
                              cfg.omega2_max, episodes.obs)
            done = crashed or ended
            episodes.done[b] = done
            if done and cfg.autoreset:
                for e in range(episodes.obs.shape[1]):
                    episodes.final_obs[b, e] = episodes.obs[b, e]
                for e in range(episodes.report.shape[1]):
                    episodes.final_report[b, e] = episodes.report[b, e]
                episodes.final_return[b], episodes.final_steps[b] = episodes.returns[b], episodes.steps[b]
                reset_world(b, cfg, worlds, episodes, tasks, draws)


@njit_parallel
def step_worlds(actions, cfg, worlds, episodes, tasks, draws, work):
    """Every world one action: ``actions`` (B, A) clipped to [-1, 1] (``cfg.mode`` MODE_ROTORS: N
    normalised rotor speeds; MODE_CTBR: thrust and body rates through the packed inner loops
    ``cfg.ctl``; MODE_SCORE: no flight, score only), ``cfg.ticks`` control ticks of
    ``cfg.substeps`` physics steps of ``cfg.h`` each; the worlds, episodes and task arrays are
    updated in place. The blocks run in ``work.physics.shape[0]`` runs on numba's threads, each on
    its rows of the caller's scratch (:func:`scratch`): nothing is allocated."""
    nb, chunks = worlds.y.shape[0], work.physics.shape[0]
    size = (nb + chunks - 1) // chunks
    for c in prange(chunks):
        cc = np.int64(c)  # prange's index is unsigned: typed as step_worlds_serial's, one compilation
        lo = cc * size
        step_chunk(lo, min(nb, lo + size), cc, actions, cfg, worlds, episodes, tasks, draws, work)


@njit
def step_worlds_serial(actions, cfg, worlds, episodes, tasks, draws, work):
    """:func:`step_worlds` on one thread, on the first run's scratch (no thread start: the single
    environment's)."""
    zero = np.int64(0)  # typed as step_worlds' bounds (not literals): one compilation of step_chunk
    step_chunk(zero, np.int64(worlds.y.shape[0]), zero, actions, cfg, worlds, episodes, tasks, draws, work)

