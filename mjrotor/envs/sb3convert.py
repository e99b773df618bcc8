"""A stable-baselines3 PPO policy as mjrotor policy files (the explicit, code-running conversion).

A stable-baselines3 ``.zip`` holds pickled Python objects (``cloudpickle`` entries in its ``data``
and torch files): loading one runs whatever code its author put there. mjrotor never loads one
to fly it (:mod:`mjrotor.envs.savedpolicy` refuses a zip); this module is what converts one, once,
for a user who trusts the file: ``mjrotor policy convert FILE.zip`` loads it with
stable-baselines3 (running its code), takes the deterministic actor's weights (the MLP policy
network and the action head) out as plain arrays, checks on random observations that the numpy
network gives stable-baselines3's actions, and writes ``FILE.json`` and ``FILE.safetensors``.
It needs torch and stable-baselines3 (the ``[rl]`` extra); ``scripts/train_hover.py`` uses
:func:`layers_of` on the model it has just trained, with no file loaded.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..util.errors import InputError
from ..util.safeio import FileRefused, read_regular_file
from .mlp import Layer, MlpPolicy
from .savedpolicy import EnvSpec, parse_json, write_policy
from .savedpolicy import read_policy as read_mjrotor_policy

AGREEMENT = 1e-5  # largest |action difference| accepted between stable-baselines3 and the numpy network


def layers_of(model: Any) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """(weight, bias, activation) of a stable-baselines3 ``ActorCriticPolicy``'s deterministic actor:
    its features extractor a flatten, the policy network Linear/activation pairs, then the action
    head (identity). InputError for any other architecture."""
    import torch.nn as nn
    from stable_baselines3.common.torch_layers import FlattenExtractor

    policy = model.policy
    if not isinstance(getattr(policy, "pi_features_extractor", policy.features_extractor), FlattenExtractor):
        raise InputError("only policies with a flattening features extractor (MlpPolicy) can be converted")
    if getattr(policy, "squash_output", False):
        raise InputError("a policy with squashed outputs (tanh after the action head) cannot be converted")
    names = {nn.Tanh: "tanh", nn.ReLU: "relu", nn.Identity: "identity"}
    layers: list[tuple[np.ndarray, np.ndarray, str]] = []
    for module in policy.mlp_extractor.policy_net:
        if isinstance(module, nn.Linear):
            layers.append((_array(module.weight), _array(module.bias), "identity"))
        elif type(module) in names and layers:
            w, b, _ = layers[-1]
            layers[-1] = (w, b, names[type(module)])
        else:
            raise InputError(f"the policy network has a {type(module).__name__} layer; only Linear, Tanh and ReLU "
                             "convert")
    head = policy.action_net
    if not isinstance(head, nn.Linear):
        raise InputError(f"the action head is a {type(head).__name__}; only a Linear one converts")
    layers.append((_array(head.weight), _array(head.bias), "identity"))
    return layers


def _array(tensor: Any) -> np.ndarray:
    return tensor.detach().cpu().numpy().astype(np.float32, copy=True)


def agreement(model: Any, layers: list[tuple[np.ndarray, np.ndarray, str]], n: int = 512, seed: int = 0) -> float:
    """The largest |action difference| between ``model.predict(obs, deterministic=True)`` and the
    numpy network on ``n`` random observations (standard normal, and ten times that)."""
    net = MlpPolicy([Layer(w, b, a) for w, b, a in layers])
    rng = np.random.default_rng(seed)
    obs = rng.standard_normal((n, net.observation_size)).astype(np.float32)
    obs[n // 2 :] *= 10.0
    theirs, _ = model.predict(obs, deterministic=True)
    return float(np.max(np.abs(np.asarray(theirs, dtype=np.float64) - net(obs))))


def convert(zip_path: str | Path, out: str | Path | None = None) -> tuple[Path, float]:
    """Convert ``zip_path`` (loading it RUNS CODE from it) with the environment of the ``.json``
    beside it into ``out`` (default: that ``.json``, replaced) and its ``.safetensors``. Returns
    the description written and the agreement measured."""
    zip_path = Path(zip_path)
    env_file = zip_path.with_suffix(".json")
    env, training = _old_description(env_file)
    try:
        from stable_baselines3 import PPO
    except ImportError:
        raise InputError("converting a stable-baselines3 policy needs stable-baselines3 and torch: pip install "
                         "'mjrotor[rl]' (on a CPU-only machine: pip install torch --index-url of the CPU wheels "
                         "first)") from None
    try:
        model = PPO.load(str(zip_path), device="cpu")  # runs the file's pickled code: the user asked for it
    except Exception as exc:
        raise InputError(f"{zip_path}: stable-baselines3 cannot load it as a PPO policy: "
                         f"{' '.join(str(exc).split())[:200]}") from None
    layers = layers_of(model)
    worst = agreement(model, layers)
    if worst > AGREEMENT:
        raise InputError(f"{zip_path}: the converted network differs from stable-baselines3's actions by {worst:.3g} "
                         f"(more than {AGREEMENT:g}); not written")
    target = Path(out) if out is not None else env_file
    training = {"algorithm": f"PPO (stable-baselines3 {_version('stable_baselines3')})", **training,
                "note": f"converted from {zip_path.name} by mjrotor policy convert; numpy actions within "
                        f"{worst:.2g} of stable-baselines3's on 512 random observations"}
    space = model.action_space
    clip = (float(np.min(space.low)), float(np.max(space.high)))
    if not (np.all(space.low == clip[0]) and np.all(space.high == clip[1])):
        raise InputError(f"{zip_path}: its action box is not the same interval for every component")
    write_policy(target, layers, env, training, action_clip=clip)
    read_mjrotor_policy(target)  # what was written reads back
    return target, worst


def _old_description(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The environment (and the training's steps and time) of a stable-baselines3 policy's ``.json``."""
    try:
        raw = read_regular_file(path, 1024**2)
    except FileRefused as exc:
        raise InputError(f"{exc}: a stable-baselines3 policy converts with the .json beside it that holds its "
                         "environment ({\"env\": {\"task\": ..., \"airframe\": ..., \"action\": ...}})") from None
    data = parse_json(raw, str(path))
    if not isinstance(data, dict) or not isinstance(data.get("env"), dict):
        raise InputError(f"{path}: expected {{\"env\": {{...}}}}, the environment the policy was trained in")
    from ..util.validation import FieldProblem, validate

    try:
        env = validate(EnvSpec, data["env"]).arguments()
    except FieldProblem as exc:
        raise InputError(f"{path}: env.{exc.path}: {exc.message}") from None
    training = {}
    for key in ("steps", "wall_s", "seed"):
        if isinstance(data.get(key), (int, float)) and not isinstance(data.get(key), bool):
            training[key] = int(data[key]) if key != "wall_s" else float(data[key])
    return json.loads(json.dumps(env)), training


def _version(module: str) -> str:
    try:
        return str(__import__(module).__version__)
    except Exception:  # pragma: no cover - the version is only a note
        return "?"
