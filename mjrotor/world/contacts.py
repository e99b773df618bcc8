"""Collision events from the states a world flew: which vehicle body touched which body, when, how fast.

The engine records MuJoCo's contact count ``ncon`` beside every state; only the states near a
step with contacts are looked at again: the state is set into a scratch ``MjData``, positions are
propagated (``mj_kinematics``) and MuJoCo's own collision detection (``mj_collision``) lists the
contacts. A pair of bodies (a vehicle's, and a scene body, another vehicle's, or a geom of the
world body) that touches (contact distance <= 0) and did not touch at the states looked at before
is a collision; it is reported at the time of the first state at which it touches, with the
approach speed along the contact normal computed from the state one step before. A pair must be
apart for ``REARM_S`` before a new touch counts again (a bounce or a sliding contact that flickers
is one event).
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..physics.engine import STATE_SPEC
from ..util.callbacks import python_callbacks_suspended
from .compose import World, geom_owner_name, vehicle_side
from .events import COLLISION, Event

REARM_S = 0.05


class CollisionWatch:
    """Watches the full world states of a run, chunk by chunk, and keeps its collision events."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.model = world.model
        self._data = mujoco.MjData(self.model)
        self._owner = world.vehicle_of_body()
        self.rearm_steps = max(1, int(round(REARM_S / self.model.opt.timestep)))
        self.events: list[Event] = []
        self.first_contact_step: int | None = None  # the step after which a vehicle first touched anything
        self.reset(None)

    def reset(self, start: np.ndarray | None) -> None:
        """A new run from the full state row ``start``."""
        self.events = []
        self.first_contact_step = None
        self._last_seen: dict[tuple[int, str], int] = {}  # pair -> the last state index it touched at
        self._prev = None if start is None else start.copy()
        self._prev_step = 0
        self._prev_scanned = False
        if start is not None:
            self._look(start, 0, None)  # touching at the start (resting on a pad) is no collision
            self._prev_scanned = True

    def on_chunk(self, start_step: int, states: np.ndarray, ncon: np.ndarray) -> None:
        """``states[j]`` (k, size) is the full state after step ``start_step + j``; ``ncon[j]`` the
        contacts MuJoCo found while taking that step."""
        k = states.shape[0]
        busy = np.asarray(ncon).reshape(k) > 0
        if busy[0] and not self._prev_scanned and self._prev is not None:
            self._look(self._prev, self._prev_step, None)
        wanted = busy.copy()
        wanted[:-1] |= busy[1:]
        for j in np.flatnonzero(wanted):
            before = states[j - 1] if j > 0 else self._prev
            self._look(states[j], int(start_step + j + 1), before)
        self._prev = states[-1].copy()
        self._prev_step = start_step + k
        self._prev_scanned = bool(wanted[-1])

    # -- one state -------------------------------------------------------------------------------
    def _set(self, row: np.ndarray) -> mujoco.MjData:
        d = self._data
        mujoco.mj_setState(self.model, d, row, STATE_SPEC)
        return d

    def _look(self, row: np.ndarray, step: int, before: np.ndarray | None) -> None:
        m = self.model
        d = self._set(row)
        with python_callbacks_suspended():
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
        fresh: dict[tuple[int, str], tuple[int, int, np.ndarray, np.ndarray]] = {}
        for i in range(d.ncon):
            c = d.contact[i]
            if c.exclude != 0 or c.dist > 0:
                continue
            side = vehicle_side(m, self._owner, int(c.geom1), int(c.geom2))
            if side is None:
                continue
            _, mine, other = side
            key = (int(m.geom_bodyid[mine]), geom_owner_name(m, other))
            normal = np.array(c.frame[:3]) * (1.0 if mine == c.geom1 else -1.0)  # from the vehicle outward
            if key not in fresh:
                fresh[key] = (mine, other, np.array(c.pos), normal)
        if fresh and self.first_contact_step is None and step > 0:
            self.first_contact_step = step
        for key, (mine, other, pos, normal) in fresh.items():
            last = self._last_seen.get(key)
            self._last_seen[key] = step
            if step == 0 or (last is not None and step - last <= self.rearm_steps):
                continue
            self.events.append(self._event(row, step, before if before is not None else row, mine, other, pos, normal))

    def _event(self, row, step, before, mine: int, other: int, pos, normal) -> Event:
        m = self.model
        d = self._set(before)
        with python_callbacks_suspended():
            mujoco.mj_forward(m, d)
        rel = self._point_velocity(d, int(m.geom_bodyid[mine]), pos) - self._point_velocity(
            d, int(m.geom_bodyid[other]), pos
        )
        v = int(self._owner[m.geom_bodyid[mine]])
        time = float(row[0])
        return Event(
            time_s=time,
            kind=COLLISION,
            bodies=(geom_owner_name(m, mine), geom_owner_name(m, other)),
            speed_m_s=float(abs(rel @ normal)),
            vehicle=v,
            detail={
                "geoms": [m.geom(mine).name or f"geom{mine}", m.geom(other).name or f"geom{other}"],
                "position_m": [float(x) for x in pos],
                "normal": [float(x) for x in normal],
                "relative_speed_m_s": float(np.linalg.norm(rel)),
                "step": int(step),
            },
        )

    def _point_velocity(self, d: mujoco.MjData, body: int, point: np.ndarray) -> np.ndarray:
        """World-frame velocity of the point of ``body`` at ``point`` (zero for the world)."""
        if body == 0:
            return np.zeros(3)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        return vel[3:] + np.cross(vel[:3], point - d.xipos[body])
