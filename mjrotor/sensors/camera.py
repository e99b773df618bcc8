"""The onboard camera: colour and depth frames rendered offscreen from the flight.

An :class:`OnboardCamera` watches the engine's chunks (an engine observer) and, at the camera's
``rate`` (a whole number of physics steps per frame), poses a private MjData of the model it
was given at that step's state (``rows``: the model's full state row for a chunk's step, so that
a camera on a vehicle in a world sees the scene and the other vehicles) and renders it through
the camera ``onboard`` (:mod:`mjrotor.model.mounts`) with ``mujoco.Renderer``: an RGB frame
(uint8) and, with ``depth``, a depth frame (float32, metres along the optical axis: MuJoCo's
linearised depth buffer). Frames are stamped with the truth time plus the camera's latency.

OpenGL: MuJoCo picks its back-end when it is first imported. Headless, ``MUJOCO_GL=egl`` works
on these machines (Mesa's EGL, software rendering), as does ``MUJOCO_GL=osmesa`` given Debian's
``libosmesa6``; the ``mjrotor`` command sets ``MUJOCO_GL=egl`` itself when there is no display
(:func:`mjrotor.cli.headless_gl`). A back-end that cannot give a buffer of the camera's size is
an InputError naming the camera, the size and the back-end.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import mujoco
import numpy as np

from ..model.airframe import Airframe, sensor_rate_problem
from ..model.mounts import CAMERA_NAME
from ..physics.engine import STATE_SPEC, Chunk
from ..util.errors import InputError

FRAME_MEMORY_LIMIT = 1024**3  # bytes the frames of one run may take (colour 3 + depth 4 bytes per pixel)
RowFn = Callable[[Chunk, int], np.ndarray]


def gl_backend() -> str:
    """The OpenGL back-end MuJoCo uses in this process (its ``MUJOCO_GL``)."""
    return os.environ.get("MUJOCO_GL", "") or "glfw (MuJoCo's default)"


def frame_bytes(airframe: Airframe) -> int:
    """Bytes one frame of the airframe's camera takes (RGB, and float32 depth when on)."""
    cam = airframe.camera
    if cam is None:
        return 0
    return cam.width * cam.height * (3 + (4 if cam.depth else 0))


def frame_rate(airframe: Airframe) -> float:
    """Frames per second of the airframe's camera (0: none)."""
    return 0.0 if airframe.camera is None else float(airframe.camera.rate)


def check_frame_memory(airframe: Airframe, duration: float, what: str = "") -> None:
    """InputError, with the numbers, when the frames of a ``duration`` s flight would not fit in memory."""
    cam = airframe.camera
    if cam is None:
        return
    n = int(duration * cam.rate) + 1
    need = n * frame_bytes(airframe)
    if need > FRAME_MEMORY_LIMIT:
        raise InputError(
            f"{airframe.source}: camera: {n:,} frames of {cam.width} x {cam.height} pixels at {cam.rate:g} Hz take "
            f"{need / 1024**2:,.0f} MiB, more than the {FRAME_MEMORY_LIMIT / 1024**2:,.0f} MiB a run may keep; "
            f"lower camera.rate or the resolution{what}"
        )


_NO_CONTEXT: list[str] = []  # why this process's GL back-end gave no context (then it is not tried again)


def make_renderer(model: mujoco.MjModel, width: int, height: int, source: str) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` of ``width`` x ``height``; InputError when the back-end cannot allocate it.

    A back-end that could not make a GL context once is not asked again in this process: GLFW
    without a display aborts the whole process (a C++ ``recursive initialization``) the second
    time it is initialised, which the fuzz campaign (scripts/fuzz.py) found."""
    if _NO_CONTEXT:
        raise _renderer_error(source, width, height, _NO_CONTEXT[0])
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # MuJoCo's FatalError, a ValueError, or the GL binding's own
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:200]
        if "context" in first.lower() or "platform" in first.lower() or "glfw" in first.lower():
            _NO_CONTEXT.append(first)
        raise _renderer_error(source, width, height, first) from None


def _renderer_error(source: str, width: int, height: int, why: str) -> InputError:
    headless = os.environ.get("MUJOCO_GL", "").lower() in ("egl", "osmesa")
    hint = "choose a smaller camera.width/height" if headless else (
        "on a machine without a display set MUJOCO_GL=egl (or osmesa); else choose a smaller camera.width/height")
    return InputError(
        f"{source}: camera: the renderer (MUJOCO_GL={gl_backend()}) cannot allocate a {width} x {height} "
        f"offscreen frame ({why}); {hint}"
    )


def vehicle_rows(vehicle: int = 0) -> RowFn:
    """Rows of a one-vehicle model: the engine's own state row (STATE_SPEC) of vehicle ``vehicle``."""

    def row(chunk: Chunk, j: int) -> np.ndarray:
        b = vehicle if chunk.states.shape[0] > 1 else 0
        return chunk.states[b, j]

    return row


class OnboardCamera:
    """The airframe's ``camera`` rendered from ``model`` (the vehicle's own, or a world's with
    ``camera_name`` under the vehicle's prefix and ``rows`` giving the world's state)."""

    def __init__(
        self,
        airframe: Airframe,
        model: mujoco.MjModel,
        dt: float,
        *,
        rows: RowFn | None = None,
        camera_name: str = CAMERA_NAME,
    ) -> None:
        cam = airframe.camera
        if cam is None:
            raise InputError(f"{airframe.source}: the airframe has no camera: add a 'camera:' section "
                             "(docs/sensors.md)")
        why = sensor_rate_problem(cam.rate, dt)
        if why is not None:
            raise InputError(f"{airframe.source}: camera.rate: {why}")
        self.section = cam
        self.period = round(1.0 / (cam.rate * dt))
        self.model = model
        self.data = mujoco.MjData(model)
        self.rows = rows or vehicle_rows()
        self.camera_id = int(model.camera(camera_name).id)
        self.renderer = make_renderer(model, cam.width, cam.height, airframe.source)
        self.times: list[float] = []
        self.rgb: list[np.ndarray] = []
        self.depth: list[np.ndarray] = []
        self.render_seconds = 0.0

    def frame(self) -> tuple[np.ndarray, np.ndarray | None]:
        """Colour (H, W, 3) uint8 and depth (H, W) float32 m (None when off) at the data's pose."""
        r = self.renderer
        r.update_scene(self.data, camera=self.camera_id)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(self.section.shadows)
        rgb = r.render().copy()
        depth = None
        if self.section.depth:
            r.enable_depth_rendering()
            depth = r.render().astype(np.float32)
            r.disable_depth_rendering()
        return rgb, depth

    def pose(self, row: np.ndarray) -> None:
        """Put the model's data at the full state ``row`` (STATE_SPEC) and its cameras in place."""
        mujoco.mj_setState(self.model, self.data, row, STATE_SPEC)
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)

    def on_chunk(self, chunk: Chunk) -> None:
        t_index = chunk.layout.time
        for j in range(chunk.states.shape[1]):
            if (chunk.start + j + 1) % self.period:
                continue
            row = self.rows(chunk, j)
            t0 = time.perf_counter()
            self.pose(row)
            rgb, depth = self.frame()
            self.render_seconds += time.perf_counter() - t0
            self.times.append(float(chunk.states[0, j, t_index]) + self.section.latency)
            self.rgb.append(rgb)
            if depth is not None:
                self.depth.append(depth)

    def streams(self) -> dict[str, np.ndarray]:
        """``camera.time`` (stamps), ``camera.rgb`` (n, H, W, 3) uint8, ``camera.depth`` (n, H, W) float32 m."""
        h, w = self.section.height, self.section.width
        out = {
            "camera.time": np.array(self.times),
            "camera.rgb": np.array(self.rgb, dtype=np.uint8).reshape(len(self.rgb), h, w, 3),
        }
        if self.section.depth:
            out["camera.depth"] = np.array(self.depth, dtype=np.float32).reshape(len(self.depth), h, w)
        return out

    def close(self) -> None:
        self.renderer.close()
