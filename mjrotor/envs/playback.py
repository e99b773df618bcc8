"""Fly a learned policy in its environment and record the episode (``mjrotor run h6 --policy FILE``).

A policy is a description ``FILE.json`` and its weights ``FILE.safetensors``
(:mod:`mjrotor.envs.savedpolicy`: data only, read without any unpickler; ``scripts/train_hover.py``
writes them); the network runs in numpy (:mod:`mjrotor.envs.mlp`), so flying one needs neither
torch nor stable-baselines3. The environment is the one in the description, its arguments
checked like any other's; the airframe given on the command line replaces the one there.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._version import __version__
from ..model.paper import model_summary
from ..util.errors import InputError
from .savedpolicy import Policy, read_policy
from .single import RotorEnv


def load_policy(path: str | Path) -> Policy:
    """The policy of ``path`` (``FILE.json`` or ``FILE.safetensors``); InputError, one line, otherwise."""
    return read_policy(path)


def policy_env(policy: Policy, airframe: str) -> RotorEnv:
    """The policy's environment with ``airframe``, its observation and action sizes the network's."""
    try:
        env = RotorEnv(**{**policy.env, "airframe": airframe})
    except InputError as exc:
        text = str(exc)
        if text.startswith(f"{airframe}") or "airframe" in text.split(":")[0]:
            raise
        raise InputError(f"{policy.source}: env.{text}") from None
    net = policy.network
    if env.observation_space.shape != (net.observation_size,) or env.action_space.shape != (net.action_size,):
        raise InputError(f"--policy {policy.source}: it was trained for observations ({net.observation_size},) and "
                         f"actions ({net.action_size},); {airframe} with action {env.fleet.action_mode!r} has "
                         f"{env.observation_space.shape} and {env.action_space.shape}")
    return env


def fly_policy(path: str | Path, airframe: str, *, seed: int = 0, record: Path | None = None) -> dict:
    """One deterministic episode of the policy from the environment's random start (``seed``):
    its return, length, whether it crashed, the final position error; recorded to ``record``."""
    policy = load_policy(path)
    env = policy_env(policy, airframe)
    obs, _ = env.reset(seed=seed)
    total, info, terminated = 0.0, {}, False
    for _ in range(env.fleet.max_steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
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
