"""One environment (``gymnasium.make("mjrotor/Hover-v0", airframe="h6")``): a fleet of one world.

It runs the same code as world i of the vector environment, so B single environments seeded
s, s + 1, ... give the vector environment's numbers bit for bit. Each step's state is kept
(``keep_history``), so that :meth:`RotorEnv.save_recording` writes the episode as a Rerun recording.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ..types.trajectory import Trajectory
from .arguments import check_actions, check_env_arguments, check_fleet, check_seed
from .fleet import Fleet
from .renderer import Renderer
from .vector import env_metadata, spaces_of


class RotorEnv(gym.Env):
    """A multirotor task for one airframe and action mode (see :mod:`mjrotor.envs`)."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, task: str = "hover", render_mode: str | None = None, keep_history: bool = True,
                 **options: Any) -> None:
        if render_mode not in (None, "rgb_array"):
            from ..util.errors import InputError

            raise InputError(f"render_mode: expected 'rgb_array' or None, got {render_mode!r}")
        self.fleet = Fleet(1, task=task, **check_env_arguments(task, options))
        check_fleet(self.fleet)
        self.render_mode = render_mode
        self.metadata = env_metadata(self.fleet)
        self.observation_space, self.action_space = spaces_of(self.fleet)
        self.keep_history = keep_history
        self._history: list[np.ndarray] = []
        self._renderer: Renderer | None = None
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        seed = check_seed(seed, 1)
        super().reset(seed=seed)
        f = self.fleet
        if seed is not None or not self._seeded:
            f.seed(seed)
            self._seeded = True
        f.reset_worlds(np.arange(1))
        self._history = [self._sample()] if self.keep_history else []
        return f.observe()[0].copy(), self._info({"randomization": f.report()})

    def step(self, action):
        f = self.fleet
        a = f.check_action(check_actions(action))
        f.step(a)  # the fused kernel: flight, reward, episode ends, observation
        if self.keep_history:
            self._history.append(self._sample())
        terminated, truncated = bool(f.terminated[0]), bool(f.truncated[0])
        info = self._info({"position_error": f.position_error, "crashed": f.terminated,
                           "randomization": f.report()})
        if terminated or truncated:
            info["episode_return"], info["episode_length"] = float(f.returns[0]), int(f.steps[0])
        return f.obs[0].copy(), float(f.reward[0]), terminated, truncated, info

    @staticmethod
    def _info(d: dict) -> dict:
        out: dict[str, Any] = {}
        for k, v in d.items():
            if isinstance(v, dict):
                out[k] = {kk: vv[0] for kk, vv in v.items()}
            elif isinstance(v, np.ndarray):
                out[k] = v[0].item() if v.ndim == 1 else v[0]
            else:
                out[k] = v
        return out

    def _sample(self) -> np.ndarray:
        f = self.fleet
        return np.concatenate([[f.steps[0] / f.rates.action_hz], f.y[0], f.rotor_omega2()[0], f.cmd[0], f.wind[0]])

    def trajectory(self) -> Trajectory:
        """The episode so far (one sample per action step) as a Trajectory."""
        from ..model.cas import cas_matrix

        f = self.fleet
        if not self._history:
            from ..util.errors import InputError

            raise InputError("no episode to record: call reset() first (and keep_history=True)")
        h = np.array(self._history)
        N = f.N
        y = h[:, 1 : 14 + N]
        omega2 = h[:, 14 + N : 14 + 2 * N]
        cmd = h[:, 14 + 2 * N : 14 + 3 * N]
        meta = {"airframe": f.airframe.name, "integrator": "analytic-rk4-quaternion", "timestep": f.dt,
                "task": f.task.name, "action": f.action_mode, "action_hz": f.rates.action_hz}
        return Trajectory.from_arrays(cas_matrix(f.airframe), h[:, 0], y[:, 0:3], y[:, 3:7], y[:, 7:10], y[:, 10:13],
                                      omega2, cmd, np.zeros((len(h), 6)), meta, wind=h[:, -3:])

    def save_recording(self, path: str | Path) -> Path:
        """Write the episode so far as a Rerun recording (``.rrd``) with its reference as the target."""
        from ..recording.writer import write_recording

        traj = self.trajectory()
        f = self.fleet
        target = np.array([f.task.reference({k: v[:1] for k, v in f.task_state.items()}, np.array([t]))[0][0]
                           for t in traj.time])
        return write_recording(path, f.airframe, traj, target_position=target,
                               run_info={"task": f.task.name, "action": f.action_mode})

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.fleet.airframe)
        y = self.fleet.y
        return self._renderer.render(y[0, 0:3], y[0, 3:7])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
