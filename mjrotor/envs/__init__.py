"""Gymnasium environments for learning, for any airframe: ``mjrotor/Hover-v0``, ``Waypoints-v0``, ``Track-v0``.

    import gymnasium, mjrotor.envs
    env = gymnasium.make("mjrotor/Hover-v0", airframe="h6", action="ctbr")
    envs = gymnasium.make_vec("mjrotor/Hover-v0", num_envs=1024, airframe="x4", action="ctbr",
                              randomize={"mass": (0.9, 1.1), "wind": (0.0, 2.0)})

Keyword arguments (both): ``airframe`` (a shipped name, a YAML path or an Airframe), ``action``
(``rotors`` | ``ctbr`` | ``cta``), ``action_hz`` (100), ``physics_hz`` (500), ``control_hz``
(= action_hz), ``episode_s`` (5), ``randomize`` (:mod:`mjrotor.envs.randomization`),
``start_spread`` (1: the random start's scale), ``render_mode`` (``"rgb_array"``). Importing this
package, or ``mjrotor``, registers the ids (:mod:`.registration`: without importing Gymnasium
until it is imported); ``gymnasium.make("mjrotor.envs:mjrotor/Hover-v0")`` needs no import.
The names below load when used.
"""

from __future__ import annotations

import importlib
from typing import Any

from .registration import IDS, register, register_when_gymnasium_loads

_EXPORTS = {"ACTIONS": "fleet", "Fleet": "fleet", "Randomization": "randomization", "RotorEnv": "single",
            "TASKS": "tasks", "RotorVectorEnv": "vector"}

__all__ = ["ACTIONS", "IDS", "TASKS", "Fleet", "Randomization", "RotorEnv", "RotorVectorEnv", "register"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mjrotor.envs' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


register_when_gymnasium_loads()
