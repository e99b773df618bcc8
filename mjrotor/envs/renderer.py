"""Offscreen pictures of a world through MuJoCo's renderer (``render_mode="rgb_array"``).

MuJoCo chooses its OpenGL back-end when it is imported: on a machine without a display, start
Python with ``MUJOCO_GL=egl`` (works here) or ``MUJOCO_GL=osmesa`` (Debian's libosmesa6); with a
display, MuJoCo's default (GLFW) works.
"""

from __future__ import annotations

import os

import numpy as np

from ..model.airframe import Airframe
from ..model.mjcf import ROOT_JOINT, build_model
from ..util.errors import SimulationError


class Renderer:
    """A chase camera on the airframe's own MuJoCo model, posed from a world's state."""

    def __init__(self, airframe: Airframe, width: int = 480, height: int = 360) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = build_model(airframe)
        self.data = mujoco.MjData(self.model)
        self.qadr = int(self.model.jnt_qposadr[self.model.joint(ROOT_JOINT).id])
        try:
            self.renderer = mujoco.Renderer(self.model, height=height, width=width)
        except Exception as exc:  # MuJoCo's FatalError or the GL binding's: no usable OpenGL context
            backend = os.environ.get("MUJOCO_GL", "glfw (MuJoCo's default)")
            raise SimulationError(f"render_mode='rgb_array': MuJoCo found no OpenGL context with back-end {backend} "
                                  f"({exc}); on a machine without a display set MUJOCO_GL=egl (or osmesa) before "
                                  "starting Python") from None
        self.camera = mujoco.MjvCamera()
        self.camera.distance, self.camera.elevation, self.camera.azimuth = 1.2, -20.0, 135.0

    def render(self, position: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
        """(height, width, 3) uint8 RGB of the vehicle at ``position`` with ``quaternion`` (w x y z)."""
        mj = self._mujoco
        a = self.qadr
        self.data.qpos[a : a + 3] = position
        self.data.qpos[a + 3 : a + 7] = quaternion
        mj.mj_forward(self.model, self.data)
        self.camera.lookat[:] = position
        self.renderer.update_scene(self.data, camera=self.camera)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()
