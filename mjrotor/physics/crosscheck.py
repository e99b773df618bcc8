"""Cross-check: the MuJoCo engine against the independent analytic model, on the same inputs.

The analytic model (:mod:`mjrotor.physics.analytic`) is integrated from the flight's first state
with the commands, the disturbance and the wind the engine actually applied, step for step, and
the two are compared at every step: position, attitude (the angle of the relative rotation),
linear and angular velocity, as max and RMS errors. Two ways:

* :class:`StreamingCrossCheck` watches a run as it flies (an engine observer): nothing of the
  flight is kept but the running errors, so it works for flights of any length; ``max_seconds``
  bounds its cost (the analytic model is plain Python);
* :func:`crosscheck` replays a trajectory recorded at every step.

Agreement shows that the two implementations are consistent with each other (they share the
model, not the code); accuracy against the true solution is shown separately, against finer
steps and closed forms (tests/test_forces.py).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..model.airframe import Airframe
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from ..util.errors import InputError
from ..util.rotations import euler_to_matrix, euler_to_quat, rotation_angle_between
from .analytic import AnalyticModel
from .engine import Chunk, MujocoEngine
from .forcemodel import ALL_EFFECTS, Effects
from .wind import Wind, as_wind


@dataclass(frozen=True)
class CrossCheck:
    max_position_error_m: float
    rms_position_error_m: float
    max_attitude_error_rad: float
    rms_attitude_error_rad: float
    max_velocity_error_m_s: float
    rms_velocity_error_m_s: float
    max_rate_error_rad_s: float
    rms_rate_error_rad_s: float
    n_samples: int
    seconds: float = 0.0  # the length of flight compared
    # in a world with contacts: the intervals [start, end] s in which a contact acted, where the
    # analytic model (free flight) does not apply; it restarts from MuJoCo's state after each
    contact_intervals: tuple[tuple[float, float], ...] = ()

    def as_dict(self) -> dict:
        out = asdict(self)
        out["contact_intervals"] = [list(x) for x in self.contact_intervals]
        out["contact_s"] = self.contact_s
        return out

    @property
    def contact_s(self) -> float:
        """Seconds of flight the contacts made the cross-check inapplicable."""
        return float(sum(b - a for a, b in self.contact_intervals))

    @classmethod
    def compare(cls, a: Trajectory, b: Trajectory) -> CrossCheck:
        return compare(a, b)


class _Errors:
    """Running max and sum of squares of the four error norms."""

    def __init__(self) -> None:
        self.max = np.zeros(4)
        self.sq = np.zeros(4)
        self.n = 0

    def add(self, pos, att, vel, rate) -> None:
        for i, e in enumerate((pos, att, vel, rate)):
            e = np.asarray(e, dtype=float).ravel()
            if e.size:
                self.max[i] = max(self.max[i], float(e.max()))
                self.sq[i] += float(np.sum(e**2))
        self.n += int(np.size(pos))

    def result(self, seconds: float, contacts: tuple[tuple[float, float], ...] = ()) -> CrossCheck:
        rms = np.sqrt(self.sq / max(self.n, 1))
        m = self.max
        return CrossCheck(
            float(m[0]), float(rms[0]), float(m[1]), float(rms[1]), float(m[2]), float(rms[2]), float(m[3]),
            float(rms[3]), self.n, float(seconds), contacts,
        )


def _compare(errors: _Errors, ys: np.ndarray, position, quaternion, velocity, omega) -> None:
    """Add the errors of analytic packed states ys (..., 12 + N) against the engine's arrays."""
    R = euler_to_matrix(ys[..., 3:6])
    vel_e = np.einsum("...ij,...j->...i", R, ys[..., 6:9])
    errors.add(
        np.linalg.norm(ys[..., 0:3] - position, axis=-1),
        rotation_angle_between(euler_to_quat(ys[..., 3:6]), quaternion),
        np.linalg.norm(vel_e - velocity, axis=-1),
        np.linalg.norm(ys[..., 9:12] - omega, axis=-1),
    )


class StreamingCrossCheck:
    """An engine observer that flies the analytic model beside the run, every vehicle of it.

    ``record_every`` keeps the analytic states at the samples the run keeps (the same
    ``record_every``), for :meth:`analytic_trajectory` (the recording plots the error over time);
    ``max_seconds`` stops comparing after that much flight. Vehicles of different airframes are
    each flown by their own airframe's model; :meth:`result` gives every vehicle's errors or one's.

    In a world with contacts the analytic model (free flight) applies only in the air: a step
    that starts or ends with a contact is not compared, and after it the analytic model restarts
    from MuJoCo's state; the result lists those contact intervals. In a batch, a vehicle that
    touches is left out of the step while the others are compared, and the intervals are those
    in which any vehicle touched."""

    def __init__(
        self,
        engine: MujocoEngine,
        initial: VehicleState,
        *,
        record_every: int | None = None,
        max_seconds: float | None = None,
    ) -> None:
        integrator = "euler" if engine.integrator != "rk4" else "rk4"
        models: dict[int, tuple[AnalyticModel, list[int]]] = {}  # one per airframe, with its vehicles
        for b, a in enumerate(engine.airframes):
            if id(a) not in models:
                models[id(a)] = (AnalyticModel(a, engine.dt, integrator=integrator, effects=engine.effects,
                                               ground=engine.ground), [])
            models[id(a)][1].append(b)
        self.groups = [(m, np.array(idx)) for m, idx in models.values()]
        self.model = self.groups[0][0]
        self.model_of = [m for b in range(engine.B) for m, idx in self.groups if b in idx]
        state = initial if initial.n_vehicles is not None else initial.batched(engine.B)
        self.y = self.pack(state)
        self.t0 = float(initial.time)
        self.t = self.t0
        self.dt = engine.dt
        self.batched = engine.batched
        self.limit = None if max_seconds is None else int(round(max_seconds / engine.dt))
        self.steps = 0
        self.errors = _Errors()  # over every vehicle
        self.vehicle_errors = [_Errors() for _ in range(engine.B)]
        self.every = record_every
        self._rows: list[np.ndarray] = [self.y[:, None].copy()]
        self._steps: list[int] = [0]
        self._cmds: list[np.ndarray] = []
        self._last: tuple[np.ndarray, int, np.ndarray] | None = None
        self.engine = engine
        self._touching = self._touching_at(initial)  # in contact at the last state
        self._contact_start: float | None = None
        self._intervals: list[tuple[float, float]] = []

    def pack(self, state: VehicleState) -> np.ndarray:
        """The analytic model's packed states (B, 12 + N) of a batched state, each by its own airframe's model."""
        if len(self.groups) == 1:
            return self.model.pack(state)
        y = np.empty((int(state.n_vehicles or 1), 12 + self.model.n))
        for m, idx in self.groups:
            y[idx] = m.pack(state[idx])
        return y

    def _simulate(self, y, cmd, dist, wind, t0) -> np.ndarray:
        if len(self.groups) == 1:
            return self.model.simulate_packed(y, cmd, dist, wind, t0)
        out = np.empty((y.shape[0], cmd.shape[1] + 1, y.shape[1]))
        for m, idx in self.groups:
            out[idx] = m.simulate_packed(y[idx], cmd[idx], dist, None if wind is None else wind[idx], t0)
        return out

    def _touching_at(self, state: VehicleState) -> np.ndarray:
        """(B,) whether each vehicle touches something at ``state`` (for the start)."""
        e, L = self.engine, self.engine.layout
        if not getattr(e, "contacts", False):
            return np.zeros(e.B, dtype=bool)
        s = state.batched(e.B) if state.n_vehicles is None else state
        rows = np.zeros((e.B, 1, L.size))
        rows[:, 0, L.time] = s.time
        rows[:, 0, L.position] = s.position
        rows[:, 0, L.quaternion] = s.quaternion / np.linalg.norm(s.quaternion, axis=-1, keepdims=True)
        return e.in_contact(rows)[:, 0]

    @property
    def done(self) -> bool:
        return self.limit is not None and self.steps >= self.limit

    def on_chunk(self, chunk: Chunk) -> None:
        k = chunk.states.shape[1]
        if self.limit is not None:
            k = min(k, self.limit - self.steps)
        if k <= 0:
            return
        if chunk.ncon is None:
            self._fly(chunk, 0, k, None)
            return
        # a step is in contact if MuJoCo found contacts in it, or a state it starts or ends at touches
        touch = (chunk.ncon[:, :k] > 0) | self.engine.in_contact(chunk.states[:, :k])
        j = 0
        while j < k:  # airborne stretches in one call; a step with a contact before or after it alone
            t_start = self.t  # the time at the start of step j
            if not touch[:, j].any() and not self._touching.any():
                if self._contact_start is not None:
                    self._intervals.append((self._contact_start, t_start))
                    self._contact_start = None
                e = j + int(np.argmax(touch[:, j:].any(axis=0))) if touch[:, j:].any() else k
                self._fly(chunk, j, e, None)
                j = e
                continue
            skip = touch[:, j] | self._touching
            if self._contact_start is None:
                self._contact_start = t_start
            self._fly(chunk, j, j + 1, skip)
            self._touching = touch[:, j].copy()
            j += 1

    def _fly(self, chunk: Chunk, j: int, e: int, skip: np.ndarray | None) -> None:
        """Steps j..e of the chunk; vehicles in ``skip`` are not compared, and restart from MuJoCo's
        state after the step."""
        k = e - j
        L = chunk.layout
        dist = None if chunk.disturbance is None else chunk.disturbance[None, j:e]
        wind = None if chunk.wind is None else chunk.wind[:, j:e]
        cmd = chunk.omega2_cmd[:, j:e]
        s = chunk.states[:, j:e]
        if skip is not None and skip.all():  # every vehicle touches: nothing to fly, restart from MuJoCo
            ys = np.empty((self.y.shape[0], k, self.y.shape[1]))
        else:
            ys = self._simulate(self.y, cmd, dist, wind, self.t)[:, 1:]
        keep = None
        if skip is not None and skip.any():
            rows = s[:, -1]
            state = self.engine.state_of_rows(rows, self.engine.rotor_omega2(rows, cmd[:, -1]))
            ys[skip, -1] = self.pack(state)[skip]
            keep = ~skip
            if keep.any():
                _compare(self.errors, ys[keep], s[keep][..., L.position], s[keep][..., L.quaternion],
                         s[keep][..., L.velocity], s[keep][..., L.omega_body])
        else:
            _compare(self.errors, ys, s[..., L.position], s[..., L.quaternion], s[..., L.velocity],
                     s[..., L.omega_body])
        if len(self.vehicle_errors) > 1:  # each vehicle's own (a batch's points)
            for b, errors in enumerate(self.vehicle_errors):
                if keep is None or keep[b]:
                    _compare(errors, ys[b], s[b, :, L.position], s[b, :, L.quaternion], s[b, :, L.velocity],
                             s[b, :, L.omega_body])
        if self.every is not None:
            starts = self.steps + np.arange(k)
            starting = starts % self.every == 0
            if starting.any():  # a chunk of a step or two mostly keeps nothing: append nothing
                self._cmds.append(cmd[:, starting])
            ends = starts + 1
            kept = ends % self.every == 0
            if kept.any():
                self._rows.append(ys[:, kept])
                self._steps.extend(ends[kept].tolist())
            self._last = (ys[:, -1:].copy(), int(ends[-1]), cmd[:, -1:].copy())
        self.y = ys[:, -1]
        self.t += k * self.dt
        self.steps += k

    def result(self, vehicle: int | None = None) -> CrossCheck:
        """The errors over every vehicle, or over ``vehicle``'s alone."""
        intervals = list(self._intervals)
        if self._contact_start is not None:
            intervals.append((self._contact_start, self.t))
        merged: list[tuple[float, float]] = []
        for a, b in intervals:  # bounces a few steps apart are one contact
            if merged and a - merged[-1][1] <= 10 * self.dt + 1e-12:
                merged[-1] = (merged[-1][0], b)
            else:
                merged.append((a, b))
        compared = max(self.steps * self.dt - sum(b - a for a, b in merged), 0.0)
        errors = self.errors if vehicle is None or len(self.vehicle_errors) == 1 else self.vehicle_errors[vehicle]
        return errors.result(compared, tuple((round(a, 9), round(b, 9)) for a, b in merged))

    def analytic_trajectory(self):
        """The analytic model's trajectory at the samples the run kept (``record_every``); for a batch
        of several airframes, a list of each vehicle's."""
        if self.every is None or self._last is None:
            raise InputError("the cross-check kept no samples (give record_every)")
        rows, steps, cmds = list(self._rows), list(self._steps), list(self._cmds)
        last_row, last_step, last_cmd = self._last
        if steps[-1] != last_step:
            rows.append(last_row)
            steps.append(last_step)
        states = np.concatenate(rows, axis=1)
        cmd = np.concatenate([*cmds, last_cmd], axis=1)[:, : states.shape[1]]
        time = self.t0 + np.asarray(steps) * self.dt
        meta = {"integrator": f"analytic-{self.model.integrator}"}
        if len(self.groups) > 1:  # each vehicle by its own airframe's model, one vehicle at a time
            return [self.model_of[b].trajectory(states[b : b + 1], cmd[b : b + 1], None, time, meta).vehicle(0)
                    for b in range(states.shape[0])]
        traj = self.model.trajectory(states, cmd, None, time, meta)
        return traj if self.batched else traj.vehicle(0)


def analytic_replay(
    airframe: Airframe,
    traj: Trajectory,
    *,
    wind: Wind | None = None,
    ground: float | None = None,
    effects: Effects = ALL_EFFECTS,
    progress=None,
) -> Trajectory:
    """The analytic model flown on the commands, disturbance and ``wind`` recorded in a one-vehicle
    ``traj`` (recorded at every step), as a Trajectory at the same samples."""
    if traj.meta.get("record_every", 1) != 1:
        raise InputError("the cross-check needs a trajectory recorded at every physics step (record_every = 1)")
    dt = float(traj.meta.get("timestep", airframe.simulation.timestep))
    integrator = "rk4" if traj.meta.get("integrator", "rk4") == "rk4" else "euler"
    model = AnalyticModel(airframe, dt, integrator=integrator, effects=effects, ground=ground)
    initial = VehicleState(
        traj.position[0], traj.quaternion[0], traj.velocity[0], traj.omega_body[0], traj.omega[0] ** 2,
        float(traj.time[0]),
    )
    n = traj.n_samples - 1
    w = as_wind(wind)
    stages = None if w is None else w.stage_samples(float(traj.time[0]), dt, n)[None]
    dist = traj.disturbance[None, :-1] if np.any(traj.disturbance) else None
    cmd = traj.omega2_cmd[None]
    states = model.simulate(initial, cmd[:, :-1], dist, stages, progress)
    return model.trajectory(states, cmd, traj.disturbance[None], traj.time, {"integrator": f"analytic-{integrator}"},
                            None if w is None else traj.wind[None]).vehicle(0)


def compare(a: Trajectory, b: Trajectory) -> CrossCheck:
    """Max and RMS errors between two one-vehicle trajectories sampled at the same times."""
    if a.n_samples != b.n_samples:
        raise InputError(f"trajectories differ in length ({a.n_samples} vs {b.n_samples})")
    errors = _Errors()
    errors.add(
        np.linalg.norm(a.position[1:] - b.position[1:], axis=-1),
        rotation_angle_between(a.quaternion[1:], b.quaternion[1:]),
        np.linalg.norm(a.velocity[1:] - b.velocity[1:], axis=-1),
        np.linalg.norm(a.omega_body[1:] - b.omega_body[1:], axis=-1),
    )
    return errors.result(float(a.time[-1] - a.time[0]))


def crosscheck(airframe: Airframe, traj: Trajectory, **kwargs) -> CrossCheck:
    """Max and RMS errors between a recorded MuJoCo trajectory and the analytic model on its inputs."""
    return compare(traj, analytic_replay(airframe, traj, **kwargs))
