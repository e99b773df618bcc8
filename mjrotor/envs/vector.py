"""The vector environment: B worlds in one :class:`~mjrotor.envs.fleet.Fleet`, no loop over worlds.

``gymnasium.make_vec("mjrotor/Hover-v0", num_envs=B, airframe="x4", action="ctbr")`` returns it
(the ids' vector entry point). Autoreset in the same step (``AutoresetMode.SAME_STEP``): a world
whose episode ended this step is reset before the observation is returned; its last observation
is ``info["final_obs"]`` (rows where ``info["_final_obs"]``) and its episode's return, length and
randomised parameters are in ``info["final_info"]``. ``info["randomization"]`` holds every world's
parameters of its current episode (mass kg, inertia kg m^2 (principal moments), b, d, the time
constants' factor, wind m/s).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .arguments import check_actions, check_env_arguments, check_fleet, check_num_envs, check_seed
from .fleet import Fleet
from .renderer import Renderer


def env_metadata(fleet: Fleet) -> dict[str, Any]:
    return {"render_modes": ["rgb_array"], "action_hz": fleet.rates.action_hz, "physics_hz": fleet.rates.physics_hz,
            "control_hz": fleet.rates.control_hz, "render_fps": int(round(fleet.rates.action_hz))}


def spaces_of(fleet: Fleet) -> tuple[spaces.Box, spaces.Box]:
    obs = spaces.Box(-np.inf, np.inf, (fleet.obs_size,), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, (fleet.action_size,), dtype=np.float32)
    return obs, act


class RotorVectorEnv(VectorEnv):
    """B environments of one airframe, task and action mode (see :mod:`mjrotor.envs`)."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, task: str = "hover", render_mode: str | None = None, **options: Any):
        if render_mode not in (None, "rgb_array"):
            from ..util.errors import InputError

            raise InputError(f"render_mode: expected 'rgb_array' or None, got {render_mode!r}")
        checked = check_env_arguments(task, options)
        num_envs = check_num_envs(num_envs)
        self.fleet = Fleet(num_envs, task=task, autoreset=True, **checked)
        check_num_envs(num_envs, self.fleet.N)
        check_fleet(self.fleet)
        self.num_envs = self.fleet.B
        self.render_mode = render_mode
        self.metadata = {**env_metadata(self.fleet), "autoreset_mode": AutoresetMode.SAME_STEP}
        self.single_observation_space, self.single_action_space = spaces_of(self.fleet)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._renderer: Renderer | None = None
        self._seeded = False

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        f = self.fleet
        if isinstance(seed, (list, tuple)):
            seed = seed[0] if seed else None
        seed = check_seed(seed, f.B)
        if seed is not None or not self._seeded:
            f.seed(seed)
            self._seeded = True
        f.reset_worlds(np.arange(f.B))
        return f.observe().copy(), {"randomization": f.report()}

    def step(self, actions):
        f = self.fleet
        a = f.check_action(check_actions(actions))
        f.step(a)  # the fused kernel: flight, reward, episode ends, observation, and the finished worlds' next episode
        e = f.episodes
        terminated, truncated = e.terminated.copy(), e.truncated.copy()
        info: dict[str, Any] = {"position_error": e.position_error.copy(), "crashed": terminated}
        done = e.done
        if done.any():
            d = done.copy()
            info["final_obs"] = np.where(d[:, None], e.final_obs, e.obs)
            info["_final_obs"] = d
            info["final_info"] = {"episode_return": np.where(d, e.final_return, e.returns),
                                  "episode_length": np.where(d, e.final_steps, e.steps),
                                  "position_error": info["position_error"], "crashed": terminated,
                                  "randomization": f.final_report(), "_episode_return": d}
        info["randomization"] = f.report()
        return e.obs.copy(), e.reward.copy(), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.fleet.airframe)
        y = self.fleet.y
        return self._renderer.render(y[0, 0:3], y[0, 3:7])

    def close(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
