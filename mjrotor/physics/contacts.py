"""Contact events of a flight with contacts: touch-down, lift-off, collision, crash.

The engine records, after every step of a flight with contacts, how many contacts MuJoCo found
(``ncon``) and the constraint force on each vehicle's free joint (:class:`~.engine.Chunk`). Two
watchers turn those into :class:`ContactEvent`\\ s, one per kind of engine: a vehicle in its own
world with the ground (free flight, :class:`ContactEvents`, an engine observer) and the vehicles
of a world with a scene (:class:`CollisionWatch`, the engine's own). They share the events, the
crash limits and the tilt.

:class:`ContactEvents`: when the
contact count rises it looks at the contacts themselves (:func:`touches`: the state is set on a
scratch MjData and MuJoCo's collision is run), so that it can say which part of the vehicle
touched which body and how fast they approached:

* ``touchdown``: the first contact after flight (or a start) in the air, below the crash speed;
  ``speed_m_s`` the approach speed along the contact normal, ``vertical_speed_m_s`` the COG's
  downward speed just before;
* ``liftoff``: the last contact ends and the vehicle stays clear for ``debounce_s`` (a bounce is
  not a lift-off); the time is when the contact ended;
* ``crash``: an impact above ``crash_speed_m_s``, a rotor disc touching anything (a rotor
  strike), or a tilt above ``tip_over_deg`` while in contact (tip-over). With ``stop_on_crash``
  the observer asks the engine to end the run there (an outcome, not a divergence);
* ``collision``: a contact with a body that is not the ground (scenes), with its impact speed.

``bodies`` names the vehicle's body first, then the other body (the geom's name for a geom of
the world body, such as ``ground``); ``parts`` the vehicle's geoms in contact.

:class:`CollisionWatch` (a scene, one or many vehicles): only the states near a step with contacts
are looked at again: the state is set into a scratch ``MjData``, positions are
propagated (``mj_kinematics``) and MuJoCo's own collision detection (``mj_collision``) lists the
contacts. A pair of bodies (a vehicle's, and a scene body, another vehicle's, or a geom of the
world body) that touches (contact distance <= 0) and did not touch at the states looked at before
is a collision (a :class:`ContactEvent` of kind ``collision``); it is
reported at the time of the first state at which it touches, with the
approach speed along the contact normal computed from the state one step before. A pair must be
apart for ``REARM_S`` before a new touch counts again (a bounce or a sliding contact that flickers
is one event).

A collision is also a crash (a second event, of kind ``crash``, at the same time and with the same
bodies) when one of the vehicle's rotor discs is in it (``rotor strike``) or its approach speed is
above :attr:`CrashLimits.crash_speed_m_s` (``impact``); a vehicle tilted
more than ``tip_over_deg`` while it touches anything has crashed too (``tip-over``). A vehicle
crashes once; a collision of two vehicles is judged for each of them. The watch's ``crashed``
lists the vehicles that have, and the time of each.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import mujoco
import numpy as np

from ..model.collision import ROLE_ROTOR, part_role
from ..model.spec import GROUND_GEOM, VEHICLE_BODY
from ..types.state import VehicleState
from ..world.compose import World, geom_owner_name, vehicle_side
from .stepper import STATE_SPEC

TOUCHDOWN, LIFTOFF, CRASH, COLLISION = "touchdown", "liftoff", "crash", "collision"
IMPACT, ROTOR_STRIKE, TIP_OVER = "impact", "rotor strike", "tip-over"


@dataclass(frozen=True)
class ContactEvent:
    """One event; ``as_dict`` is its JSON form (``--json``'s ``events``)."""

    time_s: float
    kind: str  # touchdown, liftoff, crash, collision
    bodies: tuple[str, ...]  # the vehicle's body, then the other's
    speed_m_s: float  # approach speed along the contact normal (lift-off: the COG's upward speed)
    vertical_speed_m_s: float = 0.0  # the COG's vertical speed, m/s (negative: descending), just before
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the COG at the event
    parts: tuple[str, ...] = ()  # the vehicle's geoms in contact
    cause: str = ""  # crash: impact, rotor strike, tip-over
    vehicle: int = 0  # index in a batch of worlds

    def as_dict(self) -> dict:
        out = asdict(self)
        out["bodies"] = list(self.bodies)
        out["parts"] = list(self.parts)
        out["position_m"] = list(self.position_m)
        return out

    def describe(self) -> str:
        what = self.kind if not self.cause else f"{self.kind} ({self.cause})"
        return (f"{what} at t = {self.time_s:.3f} s: {' - '.join(self.bodies)}, "
                f"{self.speed_m_s:.3f} m/s" + (f" [{', '.join(self.parts)}]" if self.parts else ""))


@dataclass(frozen=True)
class CrashLimits:
    """What makes a contact a crash."""

    crash_speed_m_s: float = 3.0  # an approach faster than this is an impact crash (a 0.46 m drop)
    tip_over_deg: float = 60.0  # tilted more than this while touching: tip-over


@dataclass(frozen=True)
class Touch:
    """One MuJoCo contact of a vehicle: its geom, the other geom and body, the approach speed."""

    part: str  # the vehicle's geom
    other: str  # the other body's name (the geom's name for a geom of the world body)
    approach_speed: float  # m/s along the contact normal, >= 0 when approaching
    force: float  # N, normal force (0 when the forces were not computed)
    point: np.ndarray  # (3,) world frame, the contact's midpoint
    normal: np.ndarray  # (3,) unit, from the vehicle toward the other body


def touches(model: mujoco.MjModel, data: mujoco.MjData, body: int, forces: bool = False) -> list[Touch]:
    """The contacts of vehicle body ``body`` in ``data`` (after collision), with the approach
    speed of the two geoms' points along the normal; ``forces``: data holds a solved step."""
    out = []
    v6 = np.zeros(6)
    f6 = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        g1, g2 = int(c.geom[0]), int(c.geom[1])
        b1, b2 = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
        if body not in (b1, b2):
            continue
        mine, other, ob = (g1, g2, b2) if b1 == body else (g2, g1, b1)
        normal = np.array(c.frame[:3])  # from geom 1 to geom 2
        rel = np.zeros(3)
        for b, sign in ((b1, 1.0), (b2, -1.0)):  # the velocity of geom 1's point relative to geom 2's
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, v6, 0)
            point_v = v6[3:] + np.cross(v6[:3], np.asarray(c.pos) - data.xpos[b])
            rel += sign * point_v
        approach = float(rel @ normal)  # geom 1 moving toward geom 2 along the normal
        outward = normal if b1 == body else -normal
        force = 0.0
        if forces:
            mujoco.mj_contactForce(model, data, i, f6)
            force = float(f6[0])
        other_name = model.body(ob).name if ob != 0 else (model.geom(other).name or "world")
        out.append(Touch(model.geom(mine).name, other_name, approach, force, np.array(c.pos), outward))
    return out


def _xyz(p) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def tilt_deg(quaternion: np.ndarray) -> np.ndarray:
    """Angle between the body z axis and the world's, degrees (quaternions w, x, y, z)."""
    q = np.asarray(quaternion, dtype=float)
    cos = 1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2) / np.sum(q * q, axis=-1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


@dataclass
class _Vehicle:
    airborne: bool = True
    off_since: float | None = None
    off_speed: float = 0.0
    last_ncon: int = 0
    crashed: bool = False
    events: list[ContactEvent] = field(default_factory=list)


class ContactEvents:
    """Engine observer: the contact events of every vehicle of a run (see the module's docs)."""

    def __init__(
        self,
        engine,
        initial: VehicleState | None = None,
        *,
        limits: CrashLimits | None = None,
        stop_on_crash: bool = False,
        debounce_s: float = 0.05,
    ) -> None:
        self.engine = engine
        self.limits = limits or CrashLimits()
        self.stop_on_crash = stop_on_crash
        self.debounce_s = debounce_s
        self.stop = False
        self.stop_time: float | None = None  # the crash that stopped the run
        self._models = engine._vehicle_models
        self._datas = [mujoco.MjData(m) for m in self._models]
        self._body = [m.body(VEHICLE_BODY).id for m in self._models]
        self._v = [_Vehicle() for _ in self._models]
        self._prev: np.ndarray | None = None  # the state rows before the current chunk
        if initial is not None:
            self._start(initial)

    # --- the contacts at a state ---------------------------------------------------------------
    def _touches_at(self, b: int, row: np.ndarray) -> list[Touch]:
        m, d = self._models[b], self._datas[b]
        mujoco.mj_setState(m, d, row, STATE_SPEC)
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)
        return touches(m, d, self._body[b])

    def _start(self, initial: VehicleState) -> None:
        s = initial.batched(self.engine.B) if initial.n_vehicles is None else initial
        L = self.engine.layout
        rows = np.zeros((self.engine.B, L.size))
        rows[:, L.time] = s.time
        rows[:, L.position] = s.position
        q = np.asarray(s.quaternion, dtype=float)
        rows[:, L.quaternion] = q / np.linalg.norm(q, axis=1, keepdims=True)
        rows[:, L.velocity] = s.velocity
        rows[:, L.omega_body] = s.omega_body
        self._prev = rows
        for b, v in enumerate(self._v):
            t = self._touches_at(b, rows[b])
            v.last_ncon = len(t)
            v.airborne = not t

    # --- the observer --------------------------------------------------------------------------
    def on_chunk(self, chunk) -> None:
        if chunk.ncon is None or self.stop:
            return
        L = chunk.layout
        B, k = chunk.ncon.shape
        if self._prev is None:
            self._prev = chunk.states[:, 0].copy()
        for b in range(B):
            v = self._v[b]
            ncon = chunk.ncon[b]
            states = chunk.states[b]
            tilt = tilt_deg(states[:, L.quaternion]) if not v.crashed else None
            for j in range(k):
                n = int(ncon[j])
                row = states[j]
                before = self._prev[b] if j == 0 else states[j - 1]
                t = float(row[L.time])
                if n > 0:
                    v.off_since = None
                    if v.airborne or n > v.last_ncon:
                        self._contact(b, v, row, before, t, first=v.airborne)
                        v.airborne = False
                    if tilt is not None and not v.crashed and tilt[j] > self.limits.tip_over_deg:
                        self._crash(b, v, row, before, t, TIP_OVER, self._touches_at(b, row), None)
                elif not v.airborne:
                    if v.off_since is None:
                        v.off_since, v.off_speed = t, float(row[L.velocity][2])
                    elif t - v.off_since >= self.debounce_s - 1e-12:
                        self._add(b, v, ContactEvent(
                            v.off_since, LIFTOFF, (VEHICLE_BODY, GROUND_GEOM), max(v.off_speed, 0.0), v.off_speed,
                            _xyz(row[L.position]), vehicle=b,
                        ))
                        v.airborne, v.off_since = True, None
                v.last_ncon = n
                if self.stop:
                    break
            if self.stop:
                break
        self._prev = chunk.states[:, -1].copy()

    def _contact(self, b: int, v: _Vehicle, row, before, t: float, first: bool) -> None:
        L = self.engine.layout
        # the approach is judged on the state before the contact: the speeds at which the surfaces met
        found = self._touches_at(b, row)
        if not found:
            return
        new = found  # after a rise in the count: every contact now present
        # the speed at which the surfaces met: the contact point moving with the vehicle's velocity
        # of the state before the contact (a stiff contact has slowed it within the step already)
        x0 = row[L.position]
        q = before[L.quaternion]
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, q / np.linalg.norm(q))
        w_world = R.reshape(3, 3) @ before[L.omega_body]
        v0 = before[L.velocity]
        speeds = [max(float((v0 + np.cross(w_world, x.point - x0)) @ x.normal), 0.0) for x in new]
        speed = max(speeds) if speeds else 0.0
        vz = float(before[L.velocity][2])
        strike = [x for x in new if part_role(x.part) == ROLE_ROTOR]
        if strike:
            self._crash(b, v, row, before, t, ROTOR_STRIKE, strike, speed)
            return
        if not first:
            return
        other = new[int(np.argmax(speeds))].other if speeds else GROUND_GEOM
        parts = tuple(sorted({x.part for x in new}))
        if speed > self.limits.crash_speed_m_s:
            self._crash(b, v, row, before, t, IMPACT, new, speed)
            return
        kind = TOUCHDOWN if other == GROUND_GEOM else COLLISION
        self._add(b, v, ContactEvent(t, kind, (VEHICLE_BODY, other), speed, vz,
                                     _xyz(row[L.position]), parts, vehicle=b))

    def _crash(self, b: int, v: _Vehicle, row, before, t: float, cause: str, found: list[Touch],
               speed: float | None) -> None:
        if v.crashed:
            return
        L = self.engine.layout
        if speed is None:
            speed = max((max(x.approach_speed, 0.0) for x in found), default=0.0)
        other = found[0].other if found else GROUND_GEOM
        parts = tuple(sorted({x.part for x in found}))
        v.crashed = True
        self._add(b, v, ContactEvent(t, CRASH, (VEHICLE_BODY, other), float(speed), float(before[L.velocity][2]),
                                     _xyz(row[L.position]), parts, cause, vehicle=b))
        if self.stop_on_crash:
            self.stop, self.stop_time = True, t

    def _add(self, b: int, v: _Vehicle, event: ContactEvent) -> None:
        v.events.append(event)

    # --- results -------------------------------------------------------------------------------
    @property
    def events(self) -> list[ContactEvent]:
        """Every vehicle's events, in time order."""
        return sorted((e for v in self._v for e in v.events), key=lambda e: (e.time_s, e.vehicle))

    def vehicle_events(self, b: int = 0) -> list[ContactEvent]:
        return list(self._v[b].events)

    @property
    def crash(self) -> ContactEvent | None:
        return next((e for e in self.events if e.kind == CRASH), None)

    def on_ground(self, b: int = 0) -> bool:
        """Whether vehicle ``b`` was in contact at the end of the last chunk."""
        return not self._v[b].airborne


# --- a world: collisions between bodies -------------------------------------------------------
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
