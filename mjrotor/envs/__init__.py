"""Gymnasium environments for learning, for any airframe: ``mjrotor/Hover-v0``, ``Waypoints-v0``, ``Track-v0``.

    import gymnasium, mjrotor.envs
    env = gymnasium.make("mjrotor/Hover-v0", airframe="h6", action="ctbr")
    envs = gymnasium.make_vec("mjrotor/Hover-v0", num_envs=1024, airframe="x4", action="ctbr",
                              randomize={"mass": (0.9, 1.1), "wind": (0.0, 2.0)})

Keyword arguments (both): ``airframe`` (a shipped name, a YAML path or an Airframe), ``action``
(``rotors`` | ``ctbr`` | ``cta``), ``action_hz`` (100), ``physics_hz`` (500), ``control_hz``
(= action_hz), ``episode_s`` (5), ``randomize`` (:mod:`mjrotor.envs.randomization`),
``start_spread`` (1: the random start's scale), ``render_mode`` (``"rgb_array"``). Importing this
package registers the ids (``gymnasium.make("mjrotor.envs:mjrotor/Hover-v0")`` imports it).
"""

from __future__ import annotations

import gymnasium

from .fleet import ACTIONS, Fleet
from .randomization import Randomization
from .single import RotorEnv
from .tasks import TASKS
from .vector import RotorVectorEnv

IDS = {"hover": "mjrotor/Hover-v0", "waypoints": "mjrotor/Waypoints-v0", "track": "mjrotor/Track-v0"}

__all__ = ["ACTIONS", "IDS", "TASKS", "Fleet", "Randomization", "RotorEnv", "RotorVectorEnv", "register"]


def register() -> None:
    """Register the ids with Gymnasium (done on import; again is harmless)."""
    for task, env_id in IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(env_id, entry_point="mjrotor.envs.single:RotorEnv",
                           vector_entry_point="mjrotor.envs.vector:RotorVectorEnv", kwargs={"task": task})


register()
