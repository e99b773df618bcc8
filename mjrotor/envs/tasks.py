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

import numpy as np

from ..model.airframe import Airframe
from .randomization import between

ALIVE = 1.0
CRASH_PENALTY = -10.0
WAYPOINT_BONUS = 5.0
WAYPOINT_RADIUS = 0.2  # m
MAX_TILT_DEG = 80.0
MAX_SPEED = 20.0  # m/s
MAX_RATE = 35.0  # rad/s
MAX_DISTANCE = 5.0  # m from the reference
HOME = np.array([0.0, 0.0, 1.0])


class Task:
    """A task over B worlds; its per-world state lives in a dict of arrays."""

    name = ""

    def __init__(self, airframe: Airframe) -> None:
        self.airframe = airframe

    def allocate(self, B: int) -> dict[str, np.ndarray]:
        return {}

    def reset(self, ts: dict, idx: np.ndarray, u: np.ndarray) -> None:
        """New episodes of the worlds idx from their task draws u (len(idx), 16)."""

    def start_position(self, ts: dict, idx: np.ndarray) -> np.ndarray:
        return np.broadcast_to(HOME, (idx.size, 3))

    def reference(self, ts: dict, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference position and velocity (B, 3) at the worlds' episode times t (B,)."""
        B = t.shape[0]
        return np.broadcast_to(HOME, (B, 3)), np.zeros((B, 3))

    def bonus(self, ts: dict, distance: np.ndarray) -> np.ndarray:
        return np.zeros_like(distance)

    def evaluate(self, ts: dict, y: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        """Reward, crashed (B,) and details of the worlds' states y (B, 13 + N) (quaternion
        representation) at their episode times t (B,)."""
        ref_p, ref_v = self.reference(ts, t)
        e_p = np.linalg.norm(ref_p - y[:, 0:3], axis=1)
        e_v = np.linalg.norm(ref_v - y[:, 7:10], axis=1)
        rate = np.linalg.norm(y[:, 10:13], axis=1)
        qx, qy = y[:, 4], y[:, 5]
        up = 1.0 - 2.0 * (qx * qx + qy * qy)  # R_22: cos of the tilt
        speed = np.linalg.norm(y[:, 7:10], axis=1)
        finite = np.isfinite(y).all(axis=1)
        crashed = ~finite | (y[:, 2] < 0.0) | (up < math.cos(math.radians(MAX_TILT_DEG))) | (speed > MAX_SPEED) | (
            rate > MAX_RATE) | (e_p > MAX_DISTANCE)
        reward = ALIVE - e_p - 0.1 * e_v - 0.05 * rate + self.bonus(ts, e_p)
        reward = np.where(crashed, CRASH_PENALTY, reward)
        reward = np.where(np.isfinite(reward), reward, CRASH_PENALTY)
        return reward, crashed, {"position_error": e_p, "crashed": crashed}


class Hover(Task):
    name = "hover"


class Waypoints(Task):
    name = "waypoints"
    COUNT = 4

    def allocate(self, B: int) -> dict[str, np.ndarray]:
        return {"points": np.zeros((B, self.COUNT, 3)), "index": np.zeros(B, dtype=np.int64)}

    def reset(self, ts: dict, idx: np.ndarray, u: np.ndarray) -> None:
        k = self.COUNT
        pts = np.empty((idx.size, k, 3))
        pts[:, :, 0] = between(u[:, 0:k], -2.0, 2.0)
        pts[:, :, 1] = between(u[:, k : 2 * k], -2.0, 2.0)
        pts[:, :, 2] = between(u[:, 2 * k : 3 * k], 0.5, 2.0)
        ts["points"][idx] = pts
        ts["index"][idx] = 0

    def start_position(self, ts: dict, idx: np.ndarray) -> np.ndarray:
        return np.broadcast_to(HOME, (idx.size, 3))

    def reference(self, ts: dict, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        B = t.shape[0]
        return ts["points"][np.arange(B), ts["index"]], np.zeros((B, 3))

    def bonus(self, ts: dict, distance: np.ndarray) -> np.ndarray:
        reached = (distance < WAYPOINT_RADIUS) & (ts["index"] < self.COUNT - 1)
        ts["index"] += reached
        return np.where(reached, WAYPOINT_BONUS, 0.0)


class Track(Task):
    name = "track"
    SIZE = 1.5  # m
    PERIOD = 8.0  # s

    def allocate(self, B: int) -> dict[str, np.ndarray]:
        return {"phase": np.zeros(B), "heading": np.zeros(B)}

    def reset(self, ts: dict, idx: np.ndarray, u: np.ndarray) -> None:
        ts["phase"][idx] = 2.0 * math.pi * u[:, 0]
        ts["heading"][idx] = 2.0 * math.pi * u[:, 1]

    def _curve(self, ts: dict, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = 2.0 * math.pi / self.PERIOD
        s = w * t + ts["phase"]
        a = self.SIZE
        x, y = a * np.sin(s), 0.5 * a * np.sin(2.0 * s)
        dx, dy = a * w * np.cos(s), a * w * np.cos(2.0 * s)
        ch, sh = np.cos(ts["heading"]), np.sin(ts["heading"])
        p = np.stack([ch * x - sh * y, sh * x + ch * y, np.ones_like(x)], axis=1)
        v = np.stack([ch * dx - sh * dy, sh * dx + ch * dy, np.zeros_like(x)], axis=1)
        return p, v

    def start_position(self, ts: dict, idx: np.ndarray) -> np.ndarray:
        sub = {k: v[idx] for k, v in ts.items()}
        return self._curve(sub, np.zeros(idx.size))[0]

    def reference(self, ts: dict, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._curve(ts, t)


TASKS: dict[str, type[Task]] = {"hover": Hover, "waypoints": Waypoints, "track": Track}
