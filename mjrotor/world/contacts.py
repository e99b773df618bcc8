"""Collision events from the states a world flew: which vehicle body touched which body, when, how fast.

The engine records MuJoCo's contact count ``ncon`` beside every state; only the states near a
step with contacts are looked at again: the state is set into a scratch ``MjData``, positions are
propagated (``mj_kinematics``) and MuJoCo's own collision detection (``mj_collision``) lists the
contacts. A pair of bodies (a vehicle's, and a scene body, another vehicle's, or a geom of the
world body) that touches (contact distance <= 0) and did not touch at the states looked at before
is a collision (a :class:`~mjrotor.physics.contacts.ContactEvent` of kind ``collision``); it is
reported at the time of the first state at which it touches, with the
approach speed along the contact normal computed from the state one step before. A pair must be
apart for ``REARM_S`` before a new touch counts again (a bounce or a sliding contact that flickers
is one event).

A collision is also a crash (a second event, of kind ``crash``, at the same time and with the same
bodies) when one of the vehicle's rotor discs is in it (``rotor strike``) or its approach speed is
above :attr:`~mjrotor.physics.contacts.CrashLimits.crash_speed_m_s` (``impact``); a vehicle tilted
more than ``tip_over_deg`` while it touches anything has crashed too (``tip-over``). A vehicle
crashes once; a collision of two vehicles is judged for each of them. The watch's ``crashed``
lists the vehicles that have, and the time of each.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from ..model.collision import ROLE_ROTOR, part_role
from ..physics.contacts import COLLISION, CRASH, IMPACT, ROTOR_STRIKE, TIP_OVER, ContactEvent, CrashLimits, tilt_deg
from ..physics.stepper import STATE_SPEC
from ..util.callbacks import python_callbacks_suspended
from .compose import World, geom_owner_name, vehicle_side

REARM_S = 0.05


def _unprefixed(name: str) -> str:
    """A vehicle geom's name without its world prefix (``h6_2/disc3`` -> ``disc3``)."""
    return name.rsplit("/", 1)[-1]


class CollisionWatch:
    """Watches the full world states of a run, chunk by chunk, and keeps its collision events."""

    def __init__(self, world: World, limits: CrashLimits | None = None) -> None:
        self.world = world
        self.limits = limits or CrashLimits()
        self.model = world.model
        self._data = mujoco.MjData(self.model)
        self._owner = world.vehicle_of_body()
        self.rearm_steps = max(1, int(round(REARM_S / self.model.opt.timestep)))
        self.refresh_steps = max(1, self.rearm_steps // 2)  # a steady contact is listed again this often
        self.events: list[ContactEvent] = []
        self.points: list[np.ndarray] = []  # the contact point of each event (world frame)
        self.first_contact_step: int | None = None  # the step after which a vehicle first touched anything
        self.reset(None)

    def reset(self, start: np.ndarray | None) -> None:
        """A new run from the full state row ``start``."""
        self.events, self.points = [], []
        self.crashed: dict[int, float] = {}  # vehicle index -> the time of its crash
        self.first_contact_step = None
        self._last_seen: dict[tuple[int, str], int] = {}  # pair -> the last state index it touched at
        self._prev = None if start is None else start.copy()
        self._prev_step = 0
        self._prev_scanned = False
        self._prev_ncon = 0  # the contacts MuJoCo found at the last state handed over
        self._touching: dict[int, tuple[int, str, np.ndarray]] = {}  # vehicle -> (its geom, other, point) last seen
        if start is not None:
            self._prev_ncon = self._look(start, 0, None)  # touching at the start (resting on a pad) is no collision
            self._prev_scanned = True

    def on_chunk(self, start_step: int, states: np.ndarray, ncon: np.ndarray) -> None:
        """``states[j]`` (k, size) is the full state after step ``start_step + j``; ``ncon[j]`` the
        contacts MuJoCo found while taking that step (at the state before it).

        The contacts are listed again (:meth:`_look`) at the states next to a step whose contact
        count differs from the step before (a touch begins or ends), and in a steady contact (a
        vehicle resting on the ground, sliding along a wall) every ``refresh_steps``, which keeps
        a continuing touch one collision; in between, a touching vehicle's tilt is checked from
        its state (tip-over). So a vehicle at rest costs little: the count does not change."""
        k = states.shape[0]
        n = np.asarray(ncon).reshape(k)
        busy = n > 0
        change = n != np.concatenate(([self._prev_ncon], n[:-1]))
        if busy[0] and change[0] and not self._prev_scanned and self._prev is not None:
            self._look(self._prev, self._prev_step, None)
        near = busy.copy()
        near[:-1] |= busy[1:]
        around = change.copy()
        around[:-1] |= change[1:]
        periodic = (start_step + 1 + np.arange(k)) % self.refresh_steps == 0
        wanted = near & (around | periodic)
        looks = np.flatnonzero(wanted)
        skipped = near & ~wanted
        edges = [0, *(looks + 1).tolist()]
        for i, start in enumerate(edges):  # the skipped states before each look (and after the last)
            stop = int(looks[i]) if i < len(looks) else k
            if self._touching and skipped[start:stop].any():
                self._tilt_only(states[start:stop][skipped[start:stop]])
            if i < len(looks):
                j = stop
                before = states[j - 1] if j > 0 else self._prev
                self._look(states[j], int(start_step + j + 1), before)
        self._prev = states[-1].copy()
        self._prev_step = start_step + k
        self._prev_scanned = bool(wanted[-1])
        self._prev_ncon = int(n[-1])

    def _tilt_only(self, rows: np.ndarray) -> None:
        """Between two looks in a steady contact: the touching vehicles' tilt at the states
        ``rows`` (m, size), in time order (tip-over at the first state above the limit)."""
        for index, (mine, other, pos) in self._touching.items():
            if index in self.crashed:
                continue
            v = self.world.vehicles[index]
            over = tilt_deg(rows[:, 1 + v.qposadr + 3 : 1 + v.qposadr + 7]) > self.limits.tip_over_deg
            if over.any():
                self._tip(rows[int(np.argmax(over))], index, mine, other, pos)

    # -- one state -------------------------------------------------------------------------------
    def _set(self, row: np.ndarray) -> mujoco.MjData:
        d = self._data
        mujoco.mj_setState(self.model, d, row, STATE_SPEC)
        return d

    def _look(self, row: np.ndarray, step: int, before: np.ndarray | None) -> int:
        m = self.model
        d = self._set(row)
        with python_callbacks_suspended():
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
        fresh: dict[tuple[int, str], tuple[int, int, np.ndarray, np.ndarray]] = {}
        parts: dict[tuple[int, str], set[str]] = {}  # the vehicle's geoms in each pair's contacts
        theirs: dict[tuple[int, str], set[str]] = {}  # the other body's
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
            parts.setdefault(key, set()).add(m.geom(mine).name or f"geom{mine}")
            theirs.setdefault(key, set()).add(m.geom(other).name or f"geom{other}")
        if fresh and self.first_contact_step is None and step > 0:
            self.first_contact_step = step
        for key, (mine, other, pos, normal) in fresh.items():
            last = self._last_seen.get(key)
            self._last_seen[key] = step
            if step == 0 or (last is not None and step - last <= self.rearm_steps):
                continue
            event = self._event(row, before if before is not None else row, mine, other, pos, normal,
                                tuple(sorted(parts[key])))
            self._add(event, pos)
            self._judge(event, pos)
            hit = int(self._owner[m.geom_bodyid[other]])
            if hit >= 0:  # another vehicle: the same contact seen from its side
                self._judge(replace(event, bodies=event.bodies[::-1], parts=tuple(sorted(theirs[key])), vehicle=hit,
                                    **self._cog(row, before if before is not None else row, hit)), pos)
        self._touching = {int(self._owner[body]): (mine, other_name, pos)
                          for (body, other_name), (mine, _, pos, _) in fresh.items()}
        if step > 0:
            self._tip_over(row, fresh)
        return int(d.ncon)

    def _judge(self, event: ContactEvent, pos: np.ndarray) -> None:
        """A crash beside the collision: a rotor disc in it, or an approach above the crash speed."""
        strike = any(part_role(_unprefixed(x)) == ROLE_ROTOR for x in event.parts)
        if strike or event.speed_m_s > self.limits.crash_speed_m_s:
            self._crash(event, ROTOR_STRIKE if strike else IMPACT, pos)

    def _cog(self, row: np.ndarray, before: np.ndarray, vehicle: int) -> dict:
        """Vehicle ``vehicle``'s COG in ``row`` and its vertical speed in ``before`` (event fields)."""
        v = self.world.vehicles[vehicle]
        cog = row[1 + v.qposadr : 1 + v.qposadr + 3]
        vz = float(before[1 + self.model.nq + v.dofadr + 2])
        return {"position_m": (float(cog[0]), float(cog[1]), float(cog[2])), "vertical_speed_m_s": vz}

    def _add(self, event: ContactEvent, point: np.ndarray) -> None:
        self.events.append(event)
        self.points.append(point)

    def _crash(self, event: ContactEvent, cause: str, point: np.ndarray) -> None:
        if event.vehicle in self.crashed:
            return
        self.crashed[event.vehicle] = event.time_s
        self._add(replace(event, kind=CRASH, cause=cause), point)

    def _tip_over(self, row: np.ndarray, fresh) -> None:
        """A vehicle touching anything tilted more than the limit has crashed (tip-over)."""
        for (body, other), (mine, _, pos, _) in fresh.items():
            index = int(self._owner[body])
            if index in self.crashed:
                continue
            v = self.world.vehicles[index]
            q = row[1 + v.qposadr + 3 : 1 + v.qposadr + 7]
            if float(tilt_deg(q)) > self.limits.tip_over_deg:
                self._tip(row, index, mine, other, pos)

    def _tip(self, row: np.ndarray, index: int, mine: int, other: str, pos: np.ndarray) -> None:
        m = self.model
        v = self.world.vehicles[index]
        cog = row[1 + v.qposadr : 1 + v.qposadr + 3]
        vz = float(row[1 + m.nq + v.dofadr + 2])
        self._crash(ContactEvent(
            float(row[0]), CRASH, (geom_owner_name(m, mine), other), 0.0, vz,
            (float(cog[0]), float(cog[1]), float(cog[2])), (m.geom(mine).name or f"geom{mine}",),
            vehicle=index,
        ), TIP_OVER, pos)

    def _event(self, row, before, mine: int, other: int, pos, normal, parts: tuple[str, ...]) -> ContactEvent:
        m = self.model
        d = self._set(before)
        with python_callbacks_suspended():
            mujoco.mj_forward(m, d)
        rel = self._point_velocity(d, int(m.geom_bodyid[mine]), pos) - self._point_velocity(
            d, int(m.geom_bodyid[other]), pos
        )
        v = int(self._owner[m.geom_bodyid[mine]])
        return ContactEvent(
            time_s=float(row[0]),
            kind=COLLISION,
            bodies=(geom_owner_name(m, mine), geom_owner_name(m, other)),
            speed_m_s=float(abs(rel @ normal)),
            parts=parts,
            vehicle=v,
            **self._cog(row, before, v),
        )

    def _point_velocity(self, d: mujoco.MjData, body: int, point: np.ndarray) -> np.ndarray:
        """World-frame velocity of the point of ``body`` at ``point`` (zero for the world)."""
        if body == 0:
            return np.zeros(3)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        return vel[3:] + np.cross(vel[:3], point - d.xipos[body])
