"""The sensors of one vehicle, sampled from the flight as MuJoCo flies it.

A :class:`SensorSuite` watches the engine's chunks (an engine observer: it sees the state after
every physics step). At each sensor's sample times (t0 + n / rate, a whole number of physics
steps apart) it evaluates MuJoCo's own sensors on the vehicle's model at that state
(:class:`SensorProbe`: ``mj_forward`` on a private MjData, so the accelerometer sees every force of
the force model), passes the exact readings through the sensor's noise model
(:mod:`mjrotor.sensors.measurement`) and stamps each sample ``truth time + latency``. Estimators take
the samples whose stamp has come (:meth:`SensorSuite.take`); the whole record is kept for the
trajectory and the recording (:meth:`SensorSuite.streams`).

Seeds: sensor ``kind`` of vehicle ``vehicle`` in a run seeded ``seed`` draws from
``SeedSequence([seed, sensors.seed, vehicle, index of kind])``: reproducible per run and per
vehicle, independent across sensors.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from ..model.airframe import Airframe, sensor_rate_problem
from ..model.mounts import MJ_SENSORS
from ..model.schema.sensors import SENSOR_KINDS
from ..physics.engine import STATE_SPEC, Chunk
from ..physics.forcemodel import USERDATA_T0, WIND_VALUES
from ..physics.stepper import forward_rows
from ..util.constants import GRAVITY
from ..util.errors import InputError
from ..util.rotations import euler_to_matrix, quat_to_matrix
from .measurement import FIELDS, MODELS

# values per sample of each kind's fields
FIELD_SIZE = {
    "imu": {"accel": 3, "gyro": 3}, "magnetometer": {"field": 3}, "barometer": {"altitude": 1},
    "gps": {"position": 3, "velocity": 3}, "mocap": {"position": 3, "quaternion": 4}, "rangefinder": {"distance": 1},
}
# which MuJoCo sensor gives which field of a kind's exact reading
FIELD_OF = {
    "imu_accel": "accel", "imu_gyro": "gyro", "mag_field": "field", "baro_pos": "altitude", "gps_pos": "position",
    "gps_vel": "velocity", "mocap_pos": "position", "mocap_quat": "quaternion", "range": "distance",
}


class SensorProbe:
    """MuJoCo's sensors of a compiled vehicle model evaluated at given states."""

    def __init__(self, model: mujoco.MjModel, prefix: str = "") -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self._windy = False
        self.slices = {  # the sensors of the vehicle under ``prefix`` (a world's ``h6_2/``), by their own name
            model.sensor(i).name[len(prefix):]: slice(int(model.sensor_adr[i]),
                                                      int(model.sensor_adr[i] + model.sensor_dim[i]))
            for i in range(model.nsensor)
            if model.sensor(i).name.startswith(prefix)
        }

    def read_chunk(self, chunk: Chunk, b: int, j: int) -> np.ndarray:
        """sensordata at step ``j`` of ``chunk`` (vehicle row ``b``: the probe's own model's)."""
        wind = None if chunk.wind is None else chunk.wind[b, j, 2]
        return self.read(chunk.states[b, j], chunk.omega2_cmd[b, j], wind)

    def read_steps(self, chunk: Chunk, b: int, js: np.ndarray) -> np.ndarray:
        """sensordata (len(js), nsensordata) at steps ``js`` of ``chunk``: :meth:`read_chunk` of each,
        compiled (:func:`mjrotor.physics.stepper.forward_rows`)."""
        m = self.model
        rows = chunk.states[b, js]
        userdata = None
        if m.nuserdata >= 1 + WIND_VALUES:
            userdata = np.zeros((len(js), m.nuserdata))
            userdata[:, USERDATA_T0] = rows[:, 0]
            if chunk.wind is not None:
                userdata[:, 1 : 1 + WIND_VALUES] = np.tile(chunk.wind[b, js, 2], (1, 3))
            self._windy = chunk.wind is not None
        return forward_rows(m, self.data, rows, chunk.omega2_cmd[b, js], userdata)

    def read(self, row: np.ndarray, ctrl: np.ndarray, wind: np.ndarray | None = None) -> np.ndarray:
        """sensordata at the state ``row`` (engine STATE_SPEC) under the command ``ctrl`` and the wind."""
        m, d = self.model, self.data
        mujoco.mj_setState(m, d, row, STATE_SPEC)
        d.ctrl[:] = ctrl
        if m.nuserdata >= 1 + WIND_VALUES:
            d.userdata[USERDATA_T0] = d.time
            if wind is not None:
                d.userdata[1 : 1 + WIND_VALUES] = np.tile(wind, 3)
            elif self._windy:
                d.userdata[1 : 1 + WIND_VALUES] = 0.0
            self._windy = wind is not None
        mujoco.mj_forward(m, d)
        return d.sensordata.copy()


@dataclass
class Sample:
    """One measurement: ``stamp`` = ``truth_time`` + latency; ``values`` by field."""

    stamp: float
    truth_time: float
    kind: str
    values: dict[str, np.ndarray]


class SensorSuite:
    """The sensors of one vehicle (``vehicle``: its index in the engine's batch). ``probe`` reads
    MuJoCo's sensors (default: a :class:`SensorProbe` of ``model``; in a world, one that poses
    the whole world)."""

    def __init__(
        self, airframe: Airframe, model: mujoco.MjModel, dt: float, *, seed: int = 0, vehicle: int = 0,
        noise: bool | None = None, probe: SensorProbe | None = None,
    ) -> None:
        spec = airframe.sensors
        if spec is None or not spec.kinds():
            raise InputError(
                f"{airframe.source}: the airframe has no sensors: add a 'sensors:' section (docs/sensors.md)"
            )
        self.kinds = spec.kinds()
        self.vehicle = vehicle
        self.dt = float(dt)
        enabled = spec.noise if noise is None else noise
        self.sections = {k: getattr(spec, k) for k in self.kinds}
        self.period: dict[str, int] = {}
        for k, sec in self.sections.items():
            why = sensor_rate_problem(sec.rate, dt)
            if why is not None:
                raise InputError(f"{airframe.source}: sensors.{k}.rate: {why}")
            self.period[k] = round(1.0 / (sec.rate * dt))
        root = [int(seed) & (2**63 - 1), int(spec.seed), int(vehicle)]
        self.models = {
            k: MODELS[k](sec, np.random.default_rng(np.random.SeedSequence([*root, SENSOR_KINDS.index(k)])), enabled)
            for k, sec in self.sections.items()
        }
        self.probe = probe if probe is not None else SensorProbe(model)
        self._periods = [(k, self.period[k]) for k in self.kinds]
        # per kind: (field, slice of sensordata) of its MuJoCo sensors (the barometer: framepos's z)
        self._fields = {
            k: [(FIELD_OF[name], self._slice(name, k)) for _, name in MJ_SENSORS[k]] for k in self.kinds
        }
        self.pending: list[Sample] = []  # samples not taken yet (only when ``live``: an estimator takes them)
        self.live = False
        self._log: dict[str, list[tuple[np.ndarray, np.ndarray, dict]]] = {k: [] for k in self.kinds}

    def _slice(self, name: str, kind: str) -> slice:
        sl = self.probe.slices[name]
        return slice(sl.start + 2, sl.start + 3) if kind == "barometer" else sl

    def start_offset(self) -> np.ndarray:
        """Where the vehicle's position sensors put it at the start, less where it is (m, world frame):
        the GPS's correlated error then (its white noise averages out while a vehicle waits to take
        off), with the height referenced to the barometer at take-off when there is one (PX4's
        default height source); zero with motion capture or with the noise off."""
        if "mocap" in self.kinds or "gps" not in self.kinds:
            return np.zeros(3)
        offset = np.array(getattr(self.models["gps"], "error", np.zeros(3)), dtype=float)
        if "barometer" in self.kinds:
            offset[2] = 0.0
        return offset

    def imu_at_rest(self, seconds: float, quaternion) -> tuple[np.ndarray, np.ndarray]:
        """The IMU's readings (accelerometer, gyro; (n, 3) each, the sensor frame) over ``seconds`` at
        its rate with the vehicle standing still at attitude ``quaternion`` (w, x, y, z, body -> world)
        before the flight: the true specific force R^T (0, 0, g), the true rate zero, through the
        IMU's own error model, whose bias walk then goes on into the flight. For an estimator's
        alignment (mjrotor.estimation.onboard); (0, 3) arrays when the vehicle has no IMU."""
        if "imu" not in self.kinds or seconds <= 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        imu = self.models["imu"]
        sec = self.sections["imu"]
        n = max(1, int(round(seconds * sec.rate)))
        body_to_world = quat_to_matrix(np.asarray(quaternion, dtype=float))
        mount = euler_to_matrix(np.radians(np.asarray(sec.orientation, dtype=float)))  # sensor -> body
        f = mount.T @ body_to_world.T @ np.array([0.0, 0.0, GRAVITY])
        accel = imu.accel.apply(np.tile(f, (n, 1)))
        gyro = imu.gyro.apply(np.zeros((n, 3)))
        return accel, gyro

    # --- sampling ------------------------------------------------------------------------------
    def on_chunk(self, chunk: Chunk) -> None:
        b = self.vehicle if chunk.states.shape[0] > 1 else 0  # a one-vehicle engine: its only row
        k = chunk.states.shape[1]
        steps = chunk.start + 1 + np.arange(k)  # the state after step j of the chunk is step number start + j + 1
        due = {kind: js for kind, p in self._periods if len(js := np.flatnonzero(steps % p == 0))}
        if not due:
            return
        rows = np.unique(np.concatenate(list(due.values())))
        data = self.probe.read_steps(chunk, b, rows)  # (len(rows), nsensordata), compiled
        t_index = chunk.layout.time
        for kind, js in due.items():
            at = np.searchsorted(rows, js)
            exact = {field: data[at][:, sl] for field, sl in self._fields[kind]}
            measured = self.models[kind].measure(exact)
            truth_t = chunk.states[b, js, t_index].astype(float)
            stamps = truth_t + self.sections[kind].latency
            self._log[kind].append((stamps, truth_t, measured))  # compact: arrays per chunk, not a Sample each
            if self.live:
                for n in range(len(js)):
                    self.pending.append(Sample(float(stamps[n]), float(truth_t[n]), kind,
                                               {f: v[n] for f, v in measured.items()}))

    def take(self, now: float) -> list[Sample]:
        """The samples stamped at or before ``now`` not taken yet, in stamp order."""
        ready = [s for s in self.pending if s.stamp <= now + 1e-12]
        if ready:
            self.pending = [s for s in self.pending if s.stamp > now + 1e-12]
            ready.sort(key=lambda s: (s.stamp, SENSOR_KINDS.index(s.kind)))
        return ready

    # --- the record ----------------------------------------------------------------------------
    def streams(self) -> dict[str, np.ndarray]:
        """Every sample so far as arrays: ``<kind>.time`` (stamps), ``<kind>.truth_time``, ``<kind>.<field>``."""
        out: dict[str, np.ndarray] = {}
        for kind, chunks in self._log.items():
            out[f"{kind}.time"] = np.concatenate([c[0] for c in chunks]) if chunks else np.zeros(0)
            out[f"{kind}.truth_time"] = np.concatenate([c[1] for c in chunks]) if chunks else np.zeros(0)
            for f in FIELDS[kind]:
                rows = [np.asarray(c[2][f], dtype=float).reshape(len(c[0]), -1) for c in chunks]
                out[f"{kind}.{f}"] = np.concatenate(rows) if rows else np.zeros((0, 1))
        return out

def stream_bytes(airframe: Airframe, duration: float) -> int:
    """Bytes the sensors' record of a ``duration`` s flight of ``airframe`` takes (stamps, truth times, values)."""
    spec = airframe.sensors
    if spec is None:
        return 0
    per_sample = {k: (2 + sum(FIELD_SIZE[k].values())) * 8 for k in spec.kinds()}
    return int(sum(n * (duration * getattr(spec, k).rate + 1) for k, n in per_sample.items()))


class SensorObserver:
    """The suites of a batch's vehicles as one engine observer."""

    def __init__(self, suites: Sequence[SensorSuite]) -> None:
        self.suites = list(suites)

    def on_chunk(self, chunk: Chunk) -> None:
        for s in self.suites:
            s.on_chunk(chunk)
