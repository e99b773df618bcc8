"""Fly a learned policy in its environment and record the episode (``mjrotor run h6 --policy FILE``).

A policy is a stable-baselines3 ``.zip`` (``scripts/train_hover.py`` writes one) with a
``.json`` beside it holding the environment it was trained in (``{"env": {task, airframe,
action, episode_s, ...}}``); the airframe given on the command line replaces the one there.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..model.paper import model_summary
from ..util.errors import InputError
from .single import RotorEnv


def load_policy(path: Path) -> tuple[Any, dict]:
    """(model, environment settings) of a saved policy; clear errors for what is missing."""
    if not path.is_file():
        raise InputError(f"--policy {path}: no such file")
    meta_path = path.with_suffix(".json")
    settings: dict = {}
    if meta_path.is_file():
        try:
            meta = json.loads(meta_path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"{meta_path}: not a policy description ({exc})") from None
        settings = dict(meta.get("env", {})) if isinstance(meta, dict) else {}
    try:
        from stable_baselines3 import PPO
    except ImportError:
        raise InputError("--policy needs stable-baselines3 (pip install -e '.[rl]')") from None
    try:
        model = PPO.load(str(path), device="cpu")
    except Exception as exc:  # a zip that is not a stable-baselines3 PPO policy
        raise InputError(f"--policy {path}: not a stable-baselines3 PPO policy ({type(exc).__name__}: {exc})") from None
    return model, settings


def fly_policy(path: str | Path, airframe: str, *, seed: int = 0, record: Path | None = None) -> dict:
    """One deterministic episode of the policy from the environment's random start (``seed``):
    its return, length, whether it crashed, the final position error; recorded to ``record``."""
    model, settings = load_policy(Path(path))
    settings = {**settings, "airframe": airframe}
    env = RotorEnv(**settings)
    if env.observation_space.shape != model.observation_space.shape or (
        env.action_space.shape != model.action_space.shape
    ):
        raise InputError(f"--policy {path}: it was trained for observations {model.observation_space.shape} and "
                         f"actions {model.action_space.shape}; {airframe} with action {env.fleet.action_mode!r} "
                         f"has {env.observation_space.shape} and {env.action_space.shape}")
    obs, _ = env.reset(seed=seed)
    total, info, terminated = 0.0, {}, False
    for _ in range(env.fleet.max_steps):
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            break
    f = env.fleet
    y = f.y[0]
    out = {"mjrotor_version": __version__, "model": model_summary(f.airframe),
           "policy": str(path), "airframe": f.airframe.name, "task": f.task.name,
           "action": f.action_mode, "seed": seed, "episode_return": total,
           "episode_steps": int(f.steps[0]), "duration_s": float(f.steps[0] / f.rates.action_hz),
           "crashed": bool(terminated), "final_position_error_m": float(info.get("position_error", math.nan)),
           "final_position": np.asarray(y[0:3]).tolist(), "recording": None}
    if record is not None:
        out["recording"] = str(env.save_recording(record))
    return out


def format_result(r: dict) -> str:
    lines = [f"{r['airframe']}: policy {r['policy']} ({r['task']}, action {r['action']}, seed {r['seed']})",
             f"episode: {r['episode_steps']} steps, {r['duration_s']:.2f} s, return {r['episode_return']:.1f}"
             + (", crashed" if r["crashed"] else ""),
             f"final position [{', '.join(f'{x:.3f}' for x in r['final_position'])}] m, error "
             f"{100 * r['final_position_error_m']:.1f} cm",
             f"model: {r['model']['description']} [--model {r['model']['name']}] (the environment's analytic "
             f"model); mjrotor {r['mjrotor_version']}"]
    if r["recording"]:
        lines.append(f"recording: {r['recording']}")
    return "\n".join(lines)
