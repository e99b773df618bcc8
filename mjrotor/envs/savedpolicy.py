"""A learned policy as data: a JSON description and its weights as plain tensors, nothing that runs.

A policy is two files side by side::

    hover_h6_ctbr.json          the description (schema: PolicySpec, ``mjrotor schema policy``)
    hover_h6_ctbr.safetensors   the weights: 8 bytes (little-endian header length), a JSON header
                                naming each tensor's dtype (F32 or F64), shape and byte range,
                                then the raw little-endian numbers

The description says which network to build (a multilayer perceptron: its layers in order, each a
weight and a bias tensor and an activation), the environment it was trained in (the arguments of
:class:`~mjrotor.envs.single.RotorEnv`, checked like any other) and the weights file's SHA-256.
Reading one parses JSON and copies numbers into arrays (:func:`read_policy`): no unpickler, no
import, no code from the file (a stable-baselines3 ``.zip`` is pickles; it is refused, and
:mod:`mjrotor.envs.sb3convert` converts one, explicitly, by running it). Every size is checked
against the description and the limits before an array is made: the files' sizes
(``MJROTOR_POLICY_MAX_BYTES``), the layers, their widths and the tensors' byte ranges.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field, model_validator

from ..util.atomic import atomic_path
from ..util.envlimit import env_limit
from ..util.errors import InputError
from ..util.safeio import FileRefused, read_regular_file
from ..util.validation import Choice, FieldProblem, Int, Num, SpecModel, Text, Vec, bad, validate
from .mlp import ACTIVATIONS, Layer, MlpPolicy

FORMAT = "mjrotor-policy"
VERSION = 1
MAX_POLICY_BYTES = 64 * 1024**2  # the weights file (the shipped policy: 75 kB)
MAX_DESCRIPTION_BYTES = 1024**2
MAX_HEADER_BYTES = 1024**2  # a safetensors header
MAX_LAYERS = 16
MAX_WIDTH = 4096
MAX_PARAMETERS = 16_000_000
MAX_WEIGHT = 1e4  # |weight|, |bias|: a trained network's are O(1); larger ones overflow float32 in a few layers
DTYPES: dict[str, np.dtype] = {"F32": np.dtype("<f4"), "F64": np.dtype("<f8")}
ZIP_MAGIC = b"PK\x03\x04"
TENSOR_NAME = r"[A-Za-z0-9_.\-]{1,128}"
WEIGHTS_NAME = r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,199}\.safetensors"


def max_policy_bytes() -> int:
    return env_limit("MJROTOR_POLICY_MAX_BYTES", MAX_POLICY_BYTES)


# ---------------------------------------------------------------------------------------------
# the description's schema


class LayerSpec(SpecModel):
    what: ClassVar[str] = "a layer (weight, bias, activation)"
    weight: Annotated[str, Text(pattern=TENSOR_NAME, rule="a tensor name of the weights file")]
    bias: Annotated[str, Text(pattern=TENSOR_NAME, rule="a tensor name of the weights file")]
    activation: Annotated[str, Choice(ACTIVATIONS)]


class NetworkSpec(SpecModel):
    what: ClassVar[str] = "a network (type, observation_size, action_size, layers)"
    type: Annotated[str, Choice(("mlp",))]
    observation_size: Annotated[int, Int("a whole number in [1, 4096]", 1, MAX_WIDTH)]
    action_size: Annotated[int, Int("a whole number in [1, 4096]", 1, MAX_WIDTH)]
    layers: list[LayerSpec] = Field(min_length=1, max_length=MAX_LAYERS)
    action_clip: Annotated[tuple[float, float], Vec(2)] = (-1.0, 1.0)


class EnvSpec(SpecModel):
    """The environment the policy was trained in: :class:`~mjrotor.envs.single.RotorEnv`'s arguments."""

    what: ClassVar[str] = "the environment's arguments (task, airframe, action, ...)"
    task: Annotated[str, Choice(("hover", "waypoints", "track"))] = "hover"
    airframe: Annotated[str, Text(pattern=r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,63}", rule="an airframe name")] = "x4"
    action: Annotated[str, Choice(("rotors", "ctbr", "cta"))] = "ctbr"
    action_hz: Annotated[float, Num("Hz", positive=True)] = 100.0
    physics_hz: Annotated[float, Num("Hz", positive=True)] = 500.0
    control_hz: Annotated[float | None, Num("Hz", positive=True)] = None
    episode_s: Annotated[float, Num("s", positive=True)] = 5.0
    integrator: Annotated[str, Choice(("rk4", "euler"))] = "rk4"
    start_spread: Annotated[float, Num(nonnegative=True)] = 1.0
    randomize: dict[Annotated[str, Text(pattern=r"[a-z_]{1,40}", rule="a parameter name")],
                    Annotated[tuple[float, float], Vec(2)]] | None = None

    def arguments(self) -> dict[str, Any]:
        """The keyword arguments of the environment (those the description gives)."""
        return {k: getattr(self, k) for k in type(self).model_fields if k in self.model_fields_set}


class TrainingSpec(SpecModel):
    what: ClassVar[str] = "how the policy was trained (free text and numbers)"
    algorithm: Annotated[str, Text(max_length=200)] = ""
    steps: Annotated[int, Int("a whole number >= 0", 0, 10**15)] = 0
    wall_s: Annotated[float, Num("s", nonnegative=True)] = 0.0
    seed: Annotated[int, Int("a whole number >= 0", 0, 2**63)] = 0
    note: Annotated[str, Text(max_length=2000)] = ""


class PolicySpec(SpecModel):
    """A policy file's description (``FILE.json``)."""

    what: ClassVar[str] = "a policy description (format, version, weights, network, env)"
    format: Annotated[str, Choice((FORMAT,))]
    version: Annotated[int, Int(f"the format version {VERSION}", VERSION, VERSION)]
    weights: Annotated[str, Text(pattern=WEIGHTS_NAME, rule="a .safetensors file name beside the description")]
    weights_sha256: Annotated[str, Text(pattern=r"[0-9a-f]{64}", rule="64 hexadecimal digits")]
    network: NetworkSpec
    env: EnvSpec
    training: TrainingSpec = TrainingSpec()

    @model_validator(mode="after")
    def _shapes(self) -> PolicySpec:
        net = self.network
        if len({(layer.weight, layer.bias) for layer in net.layers}) < len(net.layers):
            raise bad("two layers name the same tensors", "network.layers")
        return self


# ---------------------------------------------------------------------------------------------
# reading


@dataclass(frozen=True)
class Policy:
    """A policy read from its files: the network and the environment's arguments."""

    network: MlpPolicy
    env: dict[str, Any]
    spec: PolicySpec
    source: Path

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The actions for ``obs``; InputError naming the file if the network gives a NaN or an
        infinity (a chain of ReLU layers can overflow float32 on large observations)."""
        actions = self.network(obs)
        if not np.isfinite(actions).all():
            raise InputError(f"{self.source}: the network's actions are not finite for this observation")
        return actions


def description_path(path: str | os.PathLike) -> Path:
    """The description of a policy given as ``FILE.json`` or ``FILE.safetensors``."""
    p = Path(path)
    return p.with_suffix(".json") if p.suffix.lower() == ".safetensors" else p


def read_policy(path: str | os.PathLike) -> Policy:
    """A policy from its description (``FILE.json``, or ``FILE.safetensors`` with the ``.json``
    beside it). InputError, one line naming the file and the field, for anything else: a
    stable-baselines3 ``.zip`` (pickled code: refused, see ``mjrotor policy convert``), a file that
    is not one, a description against the schema, weights that do not match it."""
    given = Path(path)
    head = _head(given)
    if head.startswith(ZIP_MAGIC):
        raise InputError(
            f"--policy {given}: a zip archive (a stable-baselines3 policy?) holds pickled Python objects, which run "
            "code when loaded, so mjrotor does not load it; if you trust it, convert it once with "
            f"'mjrotor policy convert {given}' (which runs that code) and fly the .json it writes")
    desc = description_path(given)
    spec = read_description(desc)
    weights_path = desc.parent / spec.weights
    try:
        raw = read_regular_file(weights_path, max_policy_bytes(), limit_name="MJROTOR_POLICY_MAX_BYTES")
    except FileRefused as exc:
        raise InputError(f"{desc}: weights: {exc}") from None
    if hashlib.sha256(raw).hexdigest() != spec.weights_sha256:
        raise InputError(f"{desc}: weights_sha256: {weights_path} is not the weights this description was written "
                         "with (its SHA-256 differs)")
    tensors = parse_safetensors(raw, f"{desc}: weights {spec.weights}")
    network = build_network(spec.network, tensors, str(desc))
    return Policy(network, spec.env.arguments(), spec, desc)


def _head(path: Path) -> bytes:
    from ..util.safeio import read_regular_head

    try:
        return read_regular_head(path, 8)
    except FileRefused as exc:
        raise InputError(f"--policy {exc}") from None


def read_description(path: Path) -> PolicySpec:
    """The description file validated against :class:`PolicySpec` (strict JSON: no NaN, no
    duplicate keys, nested at most 32 deep)."""
    try:
        raw = read_regular_file(path, MAX_DESCRIPTION_BYTES)
    except FileRefused as exc:
        raise InputError(f"--policy {exc}") from None
    data = parse_json(raw, str(path))
    if isinstance(data, dict) and "format" not in data and "env" in data:
        raise InputError(f"{path}: not a policy description (no 'format'): the environment file of a "
                         "stable-baselines3 policy? convert the policy with 'mjrotor policy convert FILE.zip'")
    try:
        return validate(PolicySpec, data)
    except FieldProblem as exc:
        where = f" {exc.path}:" if exc.path else ""
        raise InputError(f"{path}:{where} {exc.message}") from None


def parse_json(raw: bytes, source: str, max_depth: int = 32) -> Any:
    """Strict JSON: UTF-8, no NaN or infinity, no key twice, at most ``max_depth`` levels."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{source}: not a text (UTF-8) file") from None
    depth = 0
    for ch in re.sub(r'"(?:[^"\\]|\\.)*"', "", text):  # strings removed: their brackets do not nest
        if ch in "[{":
            depth += 1
            if depth > max_depth:
                raise InputError(f"{source}: refused: nested deeper than {max_depth} levels")
        elif ch in "]}":
            depth -= 1

    def pairs(items: list[tuple[str, Any]]) -> dict:
        out: dict = {}
        for key, value in items:
            if key in out:
                raise ValueError(f"the key {key[:40]!r} appears twice")
            out[key] = value
        return out

    def constant(name: str) -> float:
        raise ValueError(f"{name} is not a number JSON allows")

    try:
        return json.loads(text, object_pairs_hook=pairs, parse_constant=constant)
    except (ValueError, RecursionError) as exc:
        raise InputError(f"{source}: not valid JSON: {' '.join(str(exc).split())[:200]}") from None


def parse_safetensors(raw: bytes, source: str) -> dict[str, np.ndarray]:
    """The tensors of a safetensors file's bytes: every name, dtype, shape and byte range checked
    before an array is made (an array is a copy of its bytes, never a view into a mapped file)."""
    if len(raw) < 8:
        raise InputError(f"{source}: not a safetensors file (shorter than its 8-byte header length)")
    (n,) = struct.unpack_from("<Q", raw, 0)
    if n > MAX_HEADER_BYTES or 8 + n > len(raw):
        raise InputError(f"{source}: not a safetensors file (a header of {n:,} bytes in a file of {len(raw):,})")
    header = parse_json(raw[8 : 8 + n], f"{source} (header)", max_depth=4)
    if not isinstance(header, dict):
        raise InputError(f"{source}: not a safetensors file (its header is not a JSON object)")
    data = memoryview(raw)[8 + n :]
    out: dict[str, np.ndarray] = {}
    total = 0
    for name, entry in header.items():
        if name == "__metadata__":
            continue
        where = f"{source}: tensor {name[:60]!r}"
        if not re.fullmatch(TENSOR_NAME, name):
            raise InputError(f"{where}: names are letters, digits and _ . - (at most 128)")
        if not isinstance(entry, dict) or set(entry) != {"dtype", "shape", "data_offsets"}:
            raise InputError(f"{where}: expected dtype, shape and data_offsets")
        dtype = DTYPES.get(entry["dtype"]) if isinstance(entry["dtype"], str) else None
        if dtype is None:
            raise InputError(f"{where}: dtype {str(entry['dtype'])[:20]!r}; expected F32 or F64")
        shape, offsets = entry["shape"], entry["data_offsets"]
        if not (isinstance(shape, list) and len(shape) <= 4 and all(_whole(x, MAX_PARAMETERS) for x in shape)):
            raise InputError(f"{where}: shape: expected at most 4 whole numbers")
        if not (isinstance(offsets, list) and len(offsets) == 2 and all(_whole(x, len(data)) for x in offsets)):
            raise InputError(f"{where}: data_offsets: expected [begin, end] within the data ({len(data):,} bytes)")
        count = math.prod(shape)
        total += count
        if total > MAX_PARAMETERS:
            raise InputError(f"{source}: refused: more than {MAX_PARAMETERS:,} numbers")
        begin, end = offsets
        if end - begin != count * dtype.itemsize:
            raise InputError(f"{where}: {end - begin} bytes for a shape {shape} of {entry['dtype']}")
        out[name] = np.frombuffer(data[begin:end], dtype=dtype).reshape(shape).astype(dtype.newbyteorder("="))
    return out


def _whole(x: Any, limit: int) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and 0 <= x <= limit


def build_network(net: NetworkSpec, tensors: dict[str, np.ndarray], source: str) -> MlpPolicy:
    """The MLP the description's layers name, each tensor's shape checked against its neighbours'."""
    layers = []
    inputs = net.observation_size
    for k, layer in enumerate(net.layers):
        where = f"{source}: network.layers[{k}]"
        for key in ("weight", "bias"):
            if getattr(layer, key) not in tensors:
                raise InputError(f"{where}.{key}: the weights file has no tensor {getattr(layer, key)!r}")
        w, b = tensors[layer.weight], tensors[layer.bias]
        if w.ndim != 2 or w.shape[1] != inputs or w.shape[0] > MAX_WIDTH:
            raise InputError(f"{where}.weight: shape {list(w.shape)}; expected [outputs, {inputs}] "
                             f"(outputs at most {MAX_WIDTH})")
        if b.shape != (w.shape[0],):
            raise InputError(f"{where}.bias: shape {list(b.shape)}; expected [{w.shape[0]}]")
        if not (np.isfinite(w).all() and np.isfinite(b).all()):
            raise InputError(f"{where}: the weights hold a NaN or an infinity")
        if max(float(np.max(np.abs(w), initial=0.0)), float(np.max(np.abs(b), initial=0.0))) > MAX_WEIGHT:
            raise InputError(f"{where}: a weight beyond +-{MAX_WEIGHT:g} (a trained network's are of order 1)")
        layers.append(Layer(w, b, layer.activation))
        inputs = w.shape[0]
    if inputs != net.action_size:
        raise InputError(f"{source}: network: the last layer gives {inputs} outputs; action_size is {net.action_size}")
    low, high = net.action_clip
    return MlpPolicy(layers, low, high)


# ---------------------------------------------------------------------------------------------
# writing


def safetensors_bytes(tensors: dict[str, np.ndarray], metadata: dict[str, str] | None = None) -> bytes:
    """The safetensors encoding of float32/float64 arrays (names sorted, the header padded to 8 bytes)."""
    header: dict[str, Any] = {}
    blobs = []
    offset = 0
    for name in sorted(tensors):
        a = np.ascontiguousarray(tensors[name])
        code = {np.dtype("float32"): "F32", np.dtype("float64"): "F64"}[a.dtype]
        blob = a.astype(a.dtype.newbyteorder("<")).tobytes()
        header[name] = {"dtype": code, "shape": list(a.shape), "data_offsets": [offset, offset + len(blob)]}
        blobs.append(blob)
        offset += len(blob)
    if metadata:
        header["__metadata__"] = dict(metadata)
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 8)
    return struct.pack("<Q", len(text)) + text + b"".join(blobs)


def write_policy(path: str | os.PathLike, layers: list[tuple[np.ndarray, np.ndarray, str]], env: dict[str, Any],
                 training: dict[str, Any] | None = None, action_clip: tuple[float, float] = (-1.0, 1.0)) -> Path:
    """Write ``path`` (``FILE.json``) and ``FILE.safetensors`` beside it, each atomically (the
    weights first): the MLP ``layers`` (weight (out, in), bias (out,), activation), the
    environment's arguments, and free notes on the training. The description is read back and
    validated before it is written."""
    desc = Path(path)
    if desc.suffix.lower() != ".json":
        raise InputError(f"{desc}: a policy description is a .json file")
    tensors, specs = {}, []
    for k, (w, b, activation) in enumerate(layers):
        name = "output" if k == len(layers) - 1 else f"hidden{k}"
        tensors[f"{name}.weight"], tensors[f"{name}.bias"] = np.asarray(w), np.asarray(b)
        specs.append({"weight": f"{name}.weight", "bias": f"{name}.bias", "activation": activation})
    blob = safetensors_bytes(tensors, {"format": FORMAT})
    weights = desc.with_suffix(".safetensors")
    data = {"format": FORMAT, "version": VERSION, "weights": weights.name,
            "weights_sha256": hashlib.sha256(blob).hexdigest(),
            "network": {"type": "mlp", "observation_size": int(np.shape(layers[0][0])[1]),
                        "action_size": int(np.shape(layers[-1][0])[0]), "layers": specs,
                        "action_clip": [float(action_clip[0]), float(action_clip[1])]},
            "env": env, "training": training or {}}
    spec = validate(PolicySpec, data)
    build_network(spec.network, parse_safetensors(blob, str(weights)), str(desc))
    for target, payload in ((weights, blob), (desc, (json.dumps(data, indent=2) + "\n").encode())):
        with atomic_path(target) as tmp:
            with open(tmp, "wb") as fh:
                fh.write(payload)
                fh.flush()
                os.fsync(fh.fileno())
    return desc
