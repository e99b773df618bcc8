"""Tasks: where each world starts, what it must follow, its reward and when its episode ends.

Every task shares the reward (per action step, documented in the README)

    r = 1 - |e_p| - 0.1 |e_v| - 0.05 |omega^B|    (e_p, e_v: reference minus state, m and m/s)

and a crash penalty of -10 on the step that ends an episode by a crash. A crash (termination) is,
until the world's ground contact and crash events land: the height below the ground (z < 0), a
tilt beyond 80 deg, a speed above 20 m/s, a body rate above 35 rad/s, a distance above 5 m from
the reference, or a non-finite state. Truncation: the episode's duration (``episode_s``).

* ``hover``: hold (0, 0, 1) m, from a random start around it;
* ``waypoints``: fly through 4 random waypoints in a 4 x 4 x 1.5 m box in turn; a waypoint
  counts as reached within 0.2 m (+5 reward), the next then becomes the reference; the last holds;
* ``track``: follow a horizontal figure-eight (1.5 m by 0.75 m, period 8 s, random phase and
  heading, 1 m up); the reference velocity enters e_v.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..model.airframe import Airframe
from ..physics.newton_euler import LANES
from ..util.jit import njit, njit_inline

ALIVE = 1.0
CRASH_PENALTY = -10.0
WAYPOINT_BONUS = 5.0
WAYPOINT_RADIUS = 0.2  # m
MAX_TILT_DEG = 80.0
MAX_SPEED = 20.0  # m/s
MAX_RATE = 35.0  # rad/s
MAX_DISTANCE = 5.0  # m from the reference
HOME = np.array([0.0, 0.0, 1.0])
COS_MAX_TILT = math.cos(math.radians(MAX_TILT_DEG))
HOVER, WAYPOINTS, TRACK = 0, 1, 2  # the task ids the compiled step (mjrotor.envs.kernel) reads
WAYPOINT_COUNT = 4
TRACK_SIZE = 1.5  # m
TRACK_PERIOD = 8.0  # s


# --- one world's reference and outcome, compiled (mjrotor.util.jit): the one text of the tasks' numbers --


@njit_inline
def reference_world(task, b, t, points, index, phase, heading):
    """World b's reference position and velocity (6 floats) at its episode time t (s): ``points``
    (B, 4, 3) and ``index`` (B,) the waypoints and the current one, ``phase`` and ``heading`` (B,)
    the figure-eight's (arrays of the other tasks are not read)."""
    if task == WAYPOINTS:
        k = index[b]
        return points[b, k, 0], points[b, k, 1], points[b, k, 2], 0.0, 0.0, 0.0
    if task == TRACK:
        w = 2.0 * math.pi / TRACK_PERIOD
        s = w * t + phase[b]
        a = TRACK_SIZE
        x, y = a * math.sin(s), 0.5 * a * math.sin(2.0 * s)
        dx, dy = a * w * math.cos(s), a * w * math.cos(2.0 * s)
        ch, sh = math.cos(heading[b]), math.sin(heading[b])
        return ch * x - sh * y, sh * x + ch * y, 1.0, ch * dx - sh * dy, sh * dx + ch * dy, 0.0
    return 0.0, 0.0, 1.0, 0.0, 0.0, 0.0


@njit_inline
def outcome_world(task, b, y, j, rpx, rpy, rpz, rvx, rvy, rvz, index):
    """World b's (reward, crashed, position error) for its state, lane j of the block y
    (:mod:`mjrotor.physics.newton_euler`: 13 + N rows, quaternion representation), and its reference
    (position, velocity: :func:`reference_world`); a waypoint reached moves ``index[b]`` on."""
    L = LANES
    px, py, pz = y[j], y[L + j], y[2 * L + j]
    vx, vy, vz = y[7 * L + j], y[8 * L + j], y[9 * L + j]
    p, q, r = y[10 * L + j], y[11 * L + j], y[12 * L + j]
    ex, ey, ez = rpx - px, rpy - py, rpz - pz
    fx, fy, fz = rvx - vx, rvy - vy, rvz - vz
    e_p = math.sqrt(ex * ex + ey * ey + ez * ez)
    e_v = math.sqrt(fx * fx + fy * fy + fz * fz)
    rate = math.sqrt(p * p + q * q + r * r)
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    up = 1.0 - 2.0 * (y[4 * L + j] * y[4 * L + j] + y[5 * L + j] * y[5 * L + j])  # R_22: cos of the tilt
    finite = True
    for c in range(len(y) // L):
        if not math.isfinite(y[c * L + j]):
            finite = False
    crashed = (not finite) or pz < 0.0 or up < COS_MAX_TILT or speed > MAX_SPEED or rate > MAX_RATE or (
        e_p > MAX_DISTANCE)
    bonus = 0.0
    if task == WAYPOINTS and e_p < WAYPOINT_RADIUS and index[b] < WAYPOINT_COUNT - 1:
        index[b] += 1
        bonus = WAYPOINT_BONUS
    reward = ALIVE - e_p - 0.1 * e_v - 0.05 * rate + bonus
    if crashed or not math.isfinite(reward):
        reward = CRASH_PENALTY
    return reward, crashed, e_p


@njit
def references(task, t, points, index, phase, heading, out):
    """Every world's reference (B, 6: position, velocity) at their times t (B,)."""
    for b in range(out.shape[0]):
        out[b, 0], out[b, 1], out[b, 2], out[b, 3], out[b, 4], out[b, 5] = reference_world(
            task, b, t[b], points, index, phase, heading)



class TaskArrays(NamedTuple):
    """A task's per-world state as the compiled functions take it (those a task does not use are
    small placeholders)."""

    points: np.ndarray  # (B, 4, 3) waypoints
    waypoint: np.ndarray  # (B,) int64: the current waypoint's index
    phase: np.ndarray  # (B,) the figure-eight's phase, rad
    heading: np.ndarray  # (B,) and heading, rad


class Task:
    """A task over B worlds: its per-world state (:meth:`arrays`), starts and references."""

    name = ""
    task_id = HOVER

    def __init__(self, airframe: Airframe) -> None:
        self.airframe = airframe

    def allocate(self, B: int) -> dict[str, np.ndarray]:
        return {}

    @staticmethod
    def arrays(ts: dict, B: int) -> TaskArrays:
        """The task state ``ts`` as the compiled functions take it (new episodes are drawn by
        :func:`mjrotor.envs.kernel.reset_world`)."""
        return TaskArrays(ts.get("points", np.zeros((1, WAYPOINT_COUNT, 3))), ts.get("index", np.zeros(1, np.int64)),
                          ts.get("phase", np.zeros(1)), ts.get("heading", np.zeros(1)))

    def reference(self, ts: dict, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference position and velocity (B, 3) at the worlds' episode times t (B,)."""
        t = np.ascontiguousarray(t, dtype=float)
        out = np.empty((t.shape[0], 6))
        references(self.task_id, t, *self.arrays(ts, t.shape[0]), out)
        return out[:, 0:3], out[:, 3:6]


class Hover(Task):
    name = "hover"


class Waypoints(Task):
    name = "waypoints"
    task_id = WAYPOINTS
    COUNT = WAYPOINT_COUNT

    def allocate(self, B: int) -> dict[str, np.ndarray]:
        return {"points": np.zeros((B, self.COUNT, 3)), "index": np.zeros(B, dtype=np.int64)}



class Track(Task):
    name = "track"
    task_id = TRACK
    SIZE = TRACK_SIZE
    PERIOD = TRACK_PERIOD

    def allocate(self, B: int) -> dict[str, np.ndarray]:
        return {"phase": np.zeros(B), "heading": np.zeros(B)}


TASKS: dict[str, type[Task]] = {"hover": Hover, "waypoints": Waypoints, "track": Track}
