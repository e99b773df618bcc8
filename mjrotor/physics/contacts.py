"""Contact events of a flight in a world with contacts: touch-down, lift-off, collision, crash.

The engine records, after every step of a world with contacts, how many contacts MuJoCo found
(``ncon``) and the constraint force on the vehicle's free joint (:class:`~.engine.Chunk`).
:class:`ContactEvents` (an engine observer) turns those into :class:`ContactEvent`\\ s; when the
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
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from ..model.collision import ROLE_ROTOR, part_role
from ..model.spec import GROUND_GEOM, VEHICLE_BODY
from ..types.state import VehicleState

TOUCHDOWN, LIFTOFF, CRASH, COLLISION = "touchdown", "liftoff", "crash", "collision"
IMPACT, ROTOR_STRIKE, TIP_OVER = "impact", "rotor strike", "tip-over"
STATE_SPEC = (
    mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS | mujoco.mjtState.mjSTATE_QVEL
    | mujoco.mjtState.mjSTATE_ACT
)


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

