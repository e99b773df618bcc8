"""MuJoCo's physics callbacks and its compiler: compile models with Python callbacks set aside."""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator

import mujoco


@contextlib.contextmanager
def python_callbacks_suspended() -> Iterator[None]:
    """MuJoCo's compiler runs the physics once, and a Python physics callback raises there ("engine
    error: Python exception raised"): mjrotor's force model runs as Python callbacks on a machine
    without a C compiler, so models are compiled with the callbacks removed, then put back."""
    getters = (mujoco.get_mjcb_passive, mujoco.get_mjcb_act_dyn, mujoco.get_mjcb_act_gain)
    setters = (mujoco.set_mjcb_passive, mujoco.set_mjcb_act_dyn, mujoco.set_mjcb_act_gain)
    saved = [get() for get in getters]
    c_function = ctypes._CFuncPtr  # type: ignore[attr-defined]  # the type of every ctypes function pointer
    python = [cb is not None and not isinstance(cb, c_function) for cb in saved]
    for is_python, set_cb in zip(python, setters, strict=True):
        if is_python:
            set_cb(None)
    try:
        yield
    finally:
        for is_python, set_cb, cb in zip(python, setters, saved, strict=True):
            if is_python:
                set_cb(cb)
