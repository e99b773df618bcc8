"""The ``mjrotor`` command and its sub-commands (``mjrotor run``, ``analyze``, ``props``, ``mjcf``,
``sweep``); ``python -m mjrotor.run`` and the other ``python -m`` forms call the same code."""

import os as _os


def headless_gl() -> None:
    """Without a display and without ``MUJOCO_GL``, choose EGL for MuJoCo's offscreen renderer (the
    onboard camera, ``render_mode="rgb_array"``): MuJoCo's default, GLFW, needs a display. MuJoCo
    reads ``MUJOCO_GL`` when it is first imported, so this runs before anything imports it."""
    if not _os.environ.get("MUJOCO_GL") and not _os.environ.get("DISPLAY") and not _os.environ.get("WAYLAND_DISPLAY"):
        _os.environ["MUJOCO_GL"] = "egl"


headless_gl()
