"""A learned policy's network in numpy: a multilayer perceptron, y = f_k(W_k ... f_1(W_1 x + b_1) ... + b_k).

What stable-baselines3's ``MlpPolicy`` computes for a deterministic action (its policy network and
its action head; the action then clipped to the action box), with no torch: the weights are plain
arrays read from a policy file (:mod:`mjrotor.envs.savedpolicy`). The arithmetic is in the weights'
own precision (float32 for a network trained with torch), so the actions agree with torch's to
float32 rounding.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

ACTIVATIONS = ("tanh", "relu", "identity")


@dataclass(frozen=True)
class Layer:
    weight: np.ndarray  # (outputs, inputs)
    bias: np.ndarray  # (outputs,)
    activation: str  # one of ACTIVATIONS


class MlpPolicy:
    """``policy(obs)`` -> actions: obs (obs_size,) or (B, obs_size), actions clipped to [low, high]."""

    def __init__(self, layers: Sequence[Layer], action_low: float = -1.0, action_high: float = 1.0) -> None:
        if not layers:
            raise ValueError("a network needs at least one layer")
        for k, layer in enumerate(layers):
            if layer.activation not in ACTIVATIONS:
                raise ValueError(f"layer {k}: unknown activation {layer.activation!r}")
            if layer.weight.ndim != 2 or layer.bias.shape != (layer.weight.shape[0],):
                raise ValueError(f"layer {k}: weight {layer.weight.shape} and bias {layer.bias.shape} do not match")
            if k and layer.weight.shape[1] != layers[k - 1].weight.shape[0]:
                raise ValueError(f"layer {k}: takes {layer.weight.shape[1]} inputs, the layer before gives "
                                 f"{layers[k - 1].weight.shape[0]}")
        self.layers = tuple(layers)
        self.dtype = np.result_type(*(x.dtype for layer in layers for x in (layer.weight, layer.bias)))
        self.observation_size = int(layers[0].weight.shape[1])
        self.action_size = int(layers[-1].weight.shape[0])
        self.low, self.high = float(action_low), float(action_high)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=self.dtype)
        single = x.ndim == 1
        if single:
            x = x[None]
        if x.ndim != 2 or x.shape[1] != self.observation_size:
            raise ValueError(f"observations of shape {np.shape(obs)}; the network takes {self.observation_size}")
        for layer in self.layers:
            x = x @ layer.weight.T + layer.bias
            if layer.activation == "tanh":
                x = np.tanh(x)
            elif layer.activation == "relu":
                x = np.maximum(x, 0)
        out = np.clip(x, self.low, self.high)
        return out[0] if single else out
