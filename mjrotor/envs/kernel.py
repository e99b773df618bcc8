"""The environments' step, fused: one compiled call flies every world one action and scores it.

:func:`step_worlds` is one ``numba.njit(parallel=True)`` kernel (:mod:`mjrotor.util.jit`; plain
Python without numba) over the worlds, chunked over numba's threads. For each world it runs, per
control tick, the action mapping and (``ctbr``) the cascade's inner loops for thrust and body
rates (:func:`mjrotor.control.inner.rate_command`: the rate loop, the allocator, the motor-lag lead
and the yaw-reaction feedforward), the clip to [0, w_max^2], then every physics step of the tick
(:func:`mjrotor.physics.newton_euler.advance_world_into`: the analytic model's RK4 in the
quaternion representation, the same functions and arithmetic as the rest of the package), and after
the last tick the step count, the reward, crash and truncation (:func:`mjrotor.envs.tasks.outcome_world`),
the episode's return and the observation. Every output array is the caller's, allocated once
(:class:`~mjrotor.envs.fleet.Fleet`); each world is computed alone, so its numbers do not depend on
how many worlds run beside it or on the threads. The ``cta`` mode's attitude loop stays in
numpy (:meth:`Fleet.advance <mjrotor.envs.fleet.Fleet.advance>`); this kernel then only scores.
"""

from __future__ import annotations

import math

import numpy as np

from ..control.inner import WORK, rate_command
from ..physics.newton_euler import QUAT_STATE, WORLD_WORK, advance_world_into
from ..util.jit import njit, njit_inline, njit_parallel, prange
from .tasks import outcome_world, reference_world

MODE_ROTORS, MODE_CTBR, MODE_SCORE = 0, 1, 2  # MODE_SCORE: commands flown already (cta): score only
ROTOR_NONE, ROTOR_OMEGA, ROTOR_OMEGA2 = 0, 1, 2  # the rotor state the physics carries


@njit_inline
def rotor_omega2(y, rotor_state, cmd, omega2_max, i):
    """Rotor i's Omega = w^2 as a controller measures it (the state, or the command without one)."""
    x = y[QUAT_STATE + i]
    if rotor_state == ROTOR_OMEGA:
        w = max(x, 0.0)
        return w * w
    if rotor_state == ROTOR_OMEGA2:
        return max(x, 0.0)
    return min(max(cmd[i], 0.0), omega2_max[i])


@njit
def observe_world(b, t, y, rotor_state, cmd, omega_max, omega2_max, task, points, index, phase, heading, obs):
    """World b's observation into ``obs[b]`` (float32): reference - position (3), reference
    velocity - velocity (3), R row-major (9), body rates (3), rotor speeds / w_max (N)."""
    rpx, rpy, rpz, rvx, rvy, rvz = reference_world(task, b, t, points, index, phase, heading)
    obs[b, 0], obs[b, 1], obs[b, 2] = rpx - y[0], rpy - y[1], rpz - y[2]
    obs[b, 3], obs[b, 4], obs[b, 5] = rvx - y[7], rvy - y[8], rvz - y[9]
    qw, qx, qy, qz = y[3], y[4], y[5], y[6]
    obs[b, 6] = 1.0 - 2.0 * (qy * qy + qz * qz)
    obs[b, 7] = 2.0 * (qx * qy - qw * qz)
    obs[b, 8] = 2.0 * (qx * qz + qw * qy)
    obs[b, 9] = 2.0 * (qx * qy + qw * qz)
    obs[b, 10] = 1.0 - 2.0 * (qx * qx + qz * qz)
    obs[b, 11] = 2.0 * (qy * qz - qw * qx)
    obs[b, 12] = 2.0 * (qx * qz - qw * qy)
    obs[b, 13] = 2.0 * (qy * qz + qw * qx)
    obs[b, 14] = 1.0 - 2.0 * (qx * qx + qy * qy)
    obs[b, 15], obs[b, 16], obs[b, 17] = y[10], y[11], y[12]
    for i in range(len(omega_max)):
        obs[b, 18 + i] = math.sqrt(rotor_omega2(y, rotor_state, cmd, omega2_max, i)) / omega_max[i]


SCRATCH_ROWS = WORLD_WORK  # the physics' rows of len(y) per chunk: k1 .. k4, the stage state, the next state


def scratch(chunks: int, state_size: int, n_rotors: int) -> tuple[np.ndarray, np.ndarray]:
    """The fused step's scratch for ``chunks`` chunks of worlds, allocated once by the caller:
    (physics (chunks, (SCRATCH_ROWS + 1) S): the integrator's rows and the world's state; flat
    (chunks, :func:`flat_size`): commands, measured Omega, demand, wind and the inner loops' work)."""
    return np.zeros((chunks, (SCRATCH_ROWS + 1) * state_size)), np.zeros((chunks, flat_size(n_rotors)))


def flat_size(n_rotors: int) -> int:
    return 2 * n_rotors + 6 + 3 + WORK * n_rotors


@njit_inline
def chunk_scratch(physics, flat, c, S, N):
    """Chunk c's scratch: the world's state yl, commands cl, measured Omega oa, demand u, wind wl,
    the inner loops' work, and the integrator's k (k1 .. k4), ys, yn."""
    rows, fl = physics[c], flat[c]
    return (rows[6 * S : 7 * S], fl[0:N], fl[N : 2 * N], fl[2 * N : 2 * N + 6], fl[2 * N + 6 : 2 * N + 9],
            fl[2 * N + 9 :], rows[0 : 4 * S], rows[4 * S : 5 * S], rows[5 * S : 6 * S])


@njit
def step_chunk(lo, hi, c, actions, mode, ticks, substeps, h, rk4, y, cmd, wind, prm, ctl, thrust_max, rate_limit,
               omega_max, omega2_max, rotor_state, task, points, index, phase, heading, steps, action_hz, max_steps,
               returns, obs, reward, terminated, truncated, position_error, physics, flat):
    """The action period and score of the worlds lo .. hi - 1 (see :func:`step_worlds`) on chunk
    c's scratch (:func:`chunk_scratch`): one compiled call per chunk, no view or allocation per world.
    The inner loops, the integrator and the observation are compiled calls (one per world and
    control tick), each compiled once for every caller rather than inlined here."""
    S, N = y.shape[1], cmd.shape[1]
    yl, cl, oa, u, wl, work, k, ys, yn = chunk_scratch(physics, flat, c, S, N)
    for b in range(lo, hi):
        for j in range(S):
            yl[j] = y[b, j]
        for i in range(N):
            cl[i] = cmd[b, i]
        wl[0], wl[1], wl[2] = wind[b, 0], wind[b, 1], wind[b, 2]
        if mode != MODE_SCORE:
            row = prm[b]
            for _ in range(ticks):
                if mode == MODE_ROTORS:
                    for i in range(N):
                        w = 0.5 * (actions[b, i] + 1.0) * omega_max[i]
                        cl[i] = w * w
                else:
                    for i in range(N):
                        oa[i] = rotor_omega2(yl, rotor_state, cl, omega2_max, i)
                    thrust = 0.5 * (actions[b, 0] + 1.0) * thrust_max
                    rate_command(ctl, yl[10], yl[11], yl[12], thrust, actions[b, 1] * rate_limit[0],
                                 actions[b, 2] * rate_limit[1], actions[b, 3] * rate_limit[2], oa, u, cl, work)
                for i in range(N):
                    cl[i] = min(max(cl[i], 0.0), omega2_max[i])
                advance_world_into(yl, cl, wl, row, h, substeps, rk4, k, ys, yn)
            for j in range(S):
                y[b, j] = yl[j]
            for i in range(N):
                cmd[b, i] = cl[i]
            steps[b] += 1
        t = steps[b] / action_hz
        r, crashed, e_p = outcome_world(task, b, t, yl, points, index, phase, heading)
        reward[b], terminated[b], position_error[b] = r, crashed, e_p
        truncated[b] = steps[b] >= max_steps and not crashed
        returns[b] += r
        observe_world(b, t, yl, rotor_state, cl, omega_max, omega2_max, task, points, index, phase, heading, obs)


@njit_parallel
def step_worlds(actions, mode, ticks, substeps, h, rk4, y, cmd, wind, prm, ctl, thrust_max, rate_limit, omega_max,
                omega2_max, rotor_state, task, points, index, phase, heading, steps, action_hz, max_steps, returns,
                obs, reward, terminated, truncated, position_error, physics, flat):
    """Every world one action: ``actions`` (B, A) clipped to [-1, 1] (``mode`` MODE_ROTORS: N
    normalised rotor speeds; MODE_CTBR: thrust and body rates through ``ctl``, the packed inner
    loops of :func:`mjrotor.control.inner.constants`; MODE_SCORE: no flight, score only), ``ticks``
    control ticks of ``substeps`` physics steps of h each (RK4, or semi-implicit Euler); the state
    ``y`` (B, 13 + N), commands ``cmd`` (B, N), winds (B, 3), parameter rows ``prm`` and the task's
    arrays are updated in place, and ``steps``, ``returns``, ``obs`` (float32), ``reward``,
    ``terminated``, ``truncated`` and ``position_error`` (B,) written. The worlds run in
    ``physics.shape[0]`` chunks on numba's threads, each chunk on its rows of the caller's scratch
    (:func:`scratch`): nothing is allocated."""
    B, chunks = y.shape[0], physics.shape[0]
    size = (B + chunks - 1) // chunks
    for c in prange(chunks):
        cc = np.int64(c)  # prange's index is unsigned: typed as step_worlds_serial's, one compilation
        lo = cc * size
        step_chunk(lo, min(B, lo + size), cc, actions, mode, ticks, substeps, h, rk4, y, cmd, wind, prm,
                   ctl, thrust_max, rate_limit, omega_max, omega2_max, rotor_state, task, points, index, phase,
                   heading, steps, action_hz, max_steps, returns, obs, reward, terminated, truncated,
                   position_error, physics, flat)


@njit
def observe_worlds(idx, steps, action_hz, y, rotor_state, cmd, omega_max, omega2_max, task, points, index, phase,
                   heading, obs):
    """The observation of the worlds ``idx`` into their rows of ``obs`` (after a reset)."""
    for m in range(idx.shape[0]):
        b = idx[m]
        observe_world(b, steps[b] / action_hz, y[b], rotor_state, cmd[b], omega_max, omega2_max, task, points,
                      index, phase, heading, obs)


@njit
def step_worlds_serial(actions, mode, ticks, substeps, h, rk4, y, cmd, wind, prm, ctl, thrust_max, rate_limit,
                       omega_max, omega2_max, rotor_state, task, points, index, phase, heading, steps, action_hz,
                       max_steps, returns, obs, reward, terminated, truncated, position_error, physics, flat):
    """:func:`step_worlds` on one thread, on the first chunk's scratch (no thread start: the
    single environment's)."""
    zero = np.int64(0)  # typed as step_worlds' chunk bounds (not literals): one compilation of step_chunk
    step_chunk(zero, np.int64(y.shape[0]), zero, actions, mode, ticks, substeps, h, rk4, y, cmd, wind, prm, ctl,
               thrust_max, rate_limit, omega_max, omega2_max, rotor_state, task, points, index, phase, heading, steps,
               action_hz, max_steps, returns, obs, reward, terminated, truncated, position_error, physics, flat)
