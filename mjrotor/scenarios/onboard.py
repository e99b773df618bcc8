"""What the vehicles of a world carry: each one's sensors, estimator and camera in the world's model.

In a world (a scene, many vehicles) MuJoCo's sensors and the camera must see everything: the
walls for the rangefinder and the camera, the contacts for the accelerometer. So the world's
model is posed, whole, at each sample (:class:`WorldForward`: every vehicle's state put in its
place, the commands and the wind of each, one ``mj_forward`` shared by every vehicle's sensors at
that step), and each vehicle reads its own sensors under its prefix (``h6_2/imu_accel``).

A vehicle flown on an estimate sees the estimate in world coordinates (its sensors measure
there), carried into its scenario's frame like the truth is (the estimator wraps the vehicle's
:class:`~mjrotor.scenarios.in_world.FramedPolicy`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..estimation import EstimatedPolicy
from ..model.airframe import Airframe
from ..model.mounts import CAMERA_NAME
from ..physics import forcemodel as fm
from ..physics.engine import Chunk, MujocoEngine
from ..physics.stepper import forward_rows
from ..sensors import SensorSuite
from ..sensors.camera import OnboardCamera, check_frame_memory
from ..sensors.suite import SensorProbe


class WorldForward:
    """The world's model posed at a chunk's steps, once per step for all the vehicles' sensors."""

    def __init__(self, engine: MujocoEngine) -> None:
        self.engine = engine
        self.model = engine.model
        self.data = mujoco.MjData(self.model)
        self._chunk: int | None = None
        self._rows: dict[int, np.ndarray] = {}  # the chunk's steps posed so far: sensordata

    def sensordata(self, chunk: Chunk, j: int) -> np.ndarray:
        return self.sensordata_steps(chunk, np.array([j]))[0]

    def sensordata_steps(self, chunk: Chunk, js: np.ndarray) -> np.ndarray:
        """sensordata (len(js), nsensordata) at steps ``js`` of ``chunk``: the whole world posed at each
        (every vehicle's state, command and wind), ``mj_forward`` compiled, shared by the suites."""
        if chunk.start != self._chunk:
            self._chunk, self._rows = chunk.start, {}
        todo = np.array([j for j in np.unique(js) if int(j) not in self._rows], dtype=int)
        if len(todo):
            e, m = self.engine, self.model
            rows = e.full_rows(chunk.states[:, todo])
            ctrl = np.zeros((len(todo), m.nu))
            ctrl[:, e._ctrl_cols] = chunk.omega2_cmd[:, todo].transpose(1, 0, 2).reshape(len(todo), -1)
            userdata = np.zeros((len(todo), m.nuserdata))
            userdata[:, fm.USERDATA_T0] = rows[:, 0]
            if chunk.wind is not None:
                userdata[:, 1:] = np.tile(chunk.wind[:, todo, 2], (1, 1, 3)).transpose(1, 0, 2).reshape(len(todo), -1)
            for j, row in zip(todo.tolist(), forward_rows(m, self.data, rows, ctrl, userdata), strict=True):
                self._rows[j] = row
        return np.stack([self._rows[int(j)] for j in js])


class WorldProbe(SensorProbe):
    """One vehicle's MuJoCo sensors in a world (names under ``prefix``), read from a shared pose."""

    def __init__(self, forward: WorldForward, prefix: str) -> None:
        super().__init__(forward.model, prefix)
        self.forward = forward

    def read_chunk(self, chunk: Chunk, b: int, j: int) -> np.ndarray:
        return self.forward.sensordata(chunk, j)

    def read_steps(self, chunk: Chunk, b: int, js: np.ndarray) -> np.ndarray:
        return self.forward.sensordata_steps(chunk, js)


@dataclass
class WorldOnboard:
    """Each vehicle's suite (None: no sensors) and camera (None: none), and the observers to run."""

    suites: list[SensorSuite | None]
    cameras: list[OnboardCamera | None]
    observers: list = field(default_factory=list)
    estimates: dict[int, EstimatedPolicy] = field(default_factory=dict)

    def streams(self, i: int) -> dict[str, np.ndarray]:
        """Vehicle ``i``'s sensor samples, estimate and camera frames (see Trajectory.streams)."""
        out: dict[str, np.ndarray] = {}
        for source in (self.suites[i], self.estimates.get(i), self.cameras[i]):
            if source is not None:
                out.update(source.streams())
        return out

    def close(self) -> None:
        for cam in self.cameras:
            if cam is not None:
                cam.close()


def world_onboard(engine: MujocoEngine, airframes: Sequence[Airframe], prefixes: Sequence[str], duration: float,
                  seed: int) -> WorldOnboard:
    """The sensors and cameras of a world's vehicles (checked before anything flies)."""
    forward = WorldForward(engine)
    suites: list[SensorSuite | None] = []
    cameras: list[OnboardCamera | None] = []
    for i, (a, prefix) in enumerate(zip(airframes, prefixes, strict=True)):
        suite = None
        if a.sensors is not None and a.sensors.kinds():
            suite = SensorSuite(a, engine.model, engine.dt, seed=seed, vehicle=i, probe=WorldProbe(forward, prefix))
        suites.append(suite)
        camera = None
        if a.camera is not None:
            check_frame_memory(a, duration)
            camera = OnboardCamera(a, engine.model, engine.dt, camera_name=prefix + CAMERA_NAME,
                                   rows=lambda chunk, j: engine.full_row(chunk.states[:, j]))
        cameras.append(camera)
    observers = [o for o in [*suites, *cameras] if o is not None]
    return WorldOnboard(suites, cameras, observers)
