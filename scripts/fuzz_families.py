"""The fuzz campaign's families beyond airframes: scenes, ULogs, policies, environments.

``scripts/fuzz.py`` and ``tests/test_fuzz_properties.py`` draw from these. A family is a generator
(``make(rnd, tmp, index)`` -> an example: a path, or a dict of arguments) and a checker
(``check(example, timeout)`` -> ``(outcome, detail)``) registered in :data:`FAMILIES`; a reader
added later adds its pair there.

Outcomes: ``accepted`` (read, and what it describes runs with finite numbers), ``refused`` (one
line, an MjrotorError naming the file where there is one, at most 400 characters), or a defect:
``crash`` (any other exception), ``nan`` (a non-finite number from an accepted input), ``hang``
(over the time limit), ``bad_message`` (several lines, too long, or not naming the file).
"""

from __future__ import annotations

import base64
import json
import math
import os
import pickle
import random
import struct
import sys
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from fuzzguard import MAX_MESSAGE, special_path  # noqa: E402  (scripts/fuzzguard.py)
from fuzzguard import guarded as _guarded  # noqa: E402


def guarded(run: Callable[[], tuple[str, str]], timeout: float, source: str | None) -> tuple[str, str]:
    """:func:`fuzzguard.guarded` as these families take it: warnings ignored, a refusal naming
    ``source`` (None: no file), the source's length on top of the message limit."""
    return _guarded(run, timeout, None if source is None else (lambda msg: source in msg),
                    allowance=len(source or ""), quiet=True)


_SPECIAL = ("fifo", "dir", "zero", "null", "loop", "missing", "empty", "proc")


def _special(rnd: random.Random, tmp: Path, index: int, suffix: str) -> Path:
    """A path that is not a plain file: a FIFO, a folder, a device, a link loop, a missing file."""
    kind = rnd.choice(_SPECIAL)
    kind = {"zero": "link_zero", "null": "link_null", "proc": "proc_link"}.get(kind, kind)
    return special_path(kind, tmp / f"sp{index}{suffix}", tmp, rnd)


def _flip(rnd: random.Random, raw: bytes, start: int = 0, most: int = 16) -> bytes:
    b = bytearray(raw)
    for _ in range(rnd.randint(1, most)):
        b[rnd.randrange(start, len(b))] = rnd.randrange(256)
    return bytes(b)


# ---------------------------------------------------------------------------------------------
# scenes


def _big(rnd: random.Random) -> str:
    return rnd.choice(("0", "-1", "1", "1e9", "2000000000", "99999999999999999999", "nan", "inf", "1e300", "abc",
                       str(rnd.randint(0, 10**rnd.randint(1, 12)))))


SCENE_PIECES = (
    lambda r: f'<size nuserdata="{_big(r)}"/>',
    lambda r: f'<size memory="{r.choice(("1K", "64M", "3G", "9E", "-1", "x", _big(r)))}"/>',
    lambda r: f'<size nkey="{_big(r)}" nuser_body="{_big(r)}"/>',
    lambda r: f'<asset><hfield name="h" nrow="{_big(r)}" ncol="{_big(r)}" size="1 1 1 0.1"/></asset>',
    lambda r: f'<asset><texture name="t" type="2d" builtin="checker" width="{_big(r)}" height="{_big(r)}"/></asset>',
    lambda r: f'<asset><mesh name="m" builtin="sphere" params="{_big(r)}"/></asset>',
    lambda r: "<worldbody>" + "".join(f'<replicate count="{_big(r)}" offset="1 0 0">' for _ in range(r.randint(1, 4)))
    + '<body><geom size="0.1"/></body>' + "</replicate>" * 9 + "</worldbody>",
    lambda r: '<include file="' + r.choice(("/etc/passwd", "/dev/zero", "missing.xml", "/proc/self/environ",
                                             "self.xml")) + '"/>',
    lambda r: '<worldbody><site name="spawn" pos="' + " ".join(_big(r) for _ in range(3)) + '"/></worldbody>',
    lambda r: '<worldbody><body pos="0 0 1"><geom type="box" size="' + " ".join(_big(r) for _ in range(3))
    + '"/></body></worldbody>',
    lambda r: "<!DOCTYPE m [<!ENTITY a \"aaaa\">]>",
    lambda r: "<worldbody>" + "".join(f'<body pos="{i * 0.3} 0 0.5"><geom size="0.1"/></body>'
                                      for i in range(r.randint(1, 60))) + "</worldbody>",
)


def make_scene(rnd: random.Random, tmp: Path, index: int) -> Path:
    """An MJCF scene: a shipped scene with hostile pieces added or bytes flipped, or a special file."""
    roll = rnd.random()
    if roll < 0.1:
        return _special(rnd, tmp, index, ".xml")
    p = tmp / f"scene{index}.xml"
    base = (ROOT / "assets" / "scenes" / rnd.choice(("room.xml", "field.xml"))).read_text()
    if roll < 0.25:
        p.write_bytes(_flip(rnd, base.encode(), most=8))
        return p
    if roll < 0.55:  # within the limits: obstacles added to a shipped scene
        pieces = SCENE_PIECES[-1](rnd) + (SCENE_PIECES[-3](rnd) if rnd.random() < 0.3 else "")
    else:
        pieces = "".join(rnd.choice(SCENE_PIECES)(rnd) for _ in range(rnd.randint(1, 3)))
    text = base.replace("</mujoco>", pieces + "</mujoco>") if rnd.random() < 0.7 else f"<mujoco>{pieces}</mujoco>"
    p.write_text(text.replace('"self.xml"', f'"{p.name}"'))
    return p


def check_scene(path: Path, timeout: float = 20.0) -> tuple[str, str]:
    def run() -> tuple[str, str]:
        from mjrotor.model.airframe import load_airframe
        from mjrotor.world.compose import compose
        from mjrotor.world.scene import Pose, load_scene

        load_scene(path)
        compose(str(path), [load_airframe("x4")], [Pose((0.0, 0.0, 1.0))])
        return "accepted", ""

    return guarded(run, timeout, str(path))


# ---------------------------------------------------------------------------------------------
# ULogs


SAMPLE_ULOG = ROOT / "tests" / "data" / "px4" / "sample_px4_events_params.ulg"


def _ulog_message(kind: bytes, body: bytes) -> bytes:
    return struct.pack("<HB", len(body) & 0xFFFF, kind[0]) + body


def make_ulog(rnd: random.Random, tmp: Path, index: int) -> Path:
    """A ULog: the shipped one flipped, cut, or with hostile messages spliced in; or a special file."""
    roll = rnd.random()
    if roll < 0.1:
        return _special(rnd, tmp, index, ".ulg")
    raw = SAMPLE_ULOG.read_bytes()
    p = tmp / f"log{index}.ulg"
    if roll < 0.4:
        out = _flip(rnd, raw, 16)
    elif roll < 0.6:
        out = raw[: rnd.randrange(0, len(raw))]
    else:
        hostile = rnd.choice((
            _ulog_message(b"F", b"t0:uint64_t timestamp;uint8_t[65535] a") + _ulog_message(b"A", b"\x00\x01\x00t0"),
            _ulog_message(b"F", b"t0:uint64_t timestamp;t0[2] a") + _ulog_message(b"A", b"\x00\x01\x00t0"),
            b"".join(_ulog_message(b"F", f"t{k + 1}:t{k}[255] a".encode()) for k in range(4))
            + _ulog_message(b"F", b"t0:uint8_t[255] x") + _ulog_message(b"A", b"\x00\x01\x00t4"),
            _ulog_message(b"B", bytes(16) + struct.pack("<3Q", rnd.randrange(2**64), 0, 0)),
            struct.pack("<HB", 65535, ord("I")) + b"x" * 10,
            bytes(rnd.randrange(1, 5000)),
            _ulog_message(b"D", b"\x05\x00" + os.urandom(rnd.randrange(0, 64))),
        ))
        cut = rnd.randrange(16, len(raw))
        out = raw[:cut] + hostile + (raw[cut:] if rnd.random() < 0.5 else b"")
    p.write_bytes(out)
    return p


def check_ulog(path: Path, timeout: float = 20.0) -> tuple[str, str]:
    def run() -> tuple[str, str]:
        from mjrotor.interop.parameter_files import read_parameters
        from mjrotor.interop.ulogfile import open_ulog

        open_ulog(path)
        params = read_parameters(path)
        if any(not math.isfinite(float(v)) for v in params.values.values()):
            return "nan", "a non-finite parameter accepted"
        return "accepted", ""

    return guarded(run, timeout, str(path))


# ---------------------------------------------------------------------------------------------
# policies


SHIPPED_POLICY = ROOT / "docs" / "policies" / "hover_h6_ctbr.json"


class _Payload:
    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple:
        return (exec, (f"open({self.marker!r}, 'w').write('ran')",))


def _odd(rnd: random.Random) -> Any:
    return rnd.choice((None, True, -1, 0, 1e300, -1e300, 2**70, "x" * rnd.randint(0, 300), [], {}, [1, 2],
                       {"a": 1}, 1e-300, 1e7, 1e9, "../../etc/passwd", "nan"))


def _set_random(rnd: random.Random, data: Any) -> None:
    """Change, delete or add one field somewhere in a JSON document."""
    node = data
    for _ in range(rnd.randint(0, 3)):
        children = list(node.items()) if isinstance(node, dict) else list(enumerate(node)) if isinstance(node, list) \
            else []
        kids = [(k, v) for k, v in children if isinstance(v, (dict, list)) and v]
        if not kids:
            break
        _, node = rnd.choice(kids)
    if isinstance(node, dict) and node:
        key = rnd.choice(list(node))
        action = rnd.random()
        if action < 0.15:
            del node[key]
        elif action < 0.3:
            node[f"extra{rnd.randint(0, 9)}"] = _odd(rnd)
        else:
            node[key] = _odd(rnd)
    elif isinstance(node, list) and node:
        node[rnd.randrange(len(node))] = _odd(rnd)


def make_policy(rnd: random.Random, tmp: Path, index: int) -> Path:
    """A policy description (and weights): the shipped one with fields changed or bytes flipped,
    a hostile stable-baselines3 zip under any name, or a special file."""
    roll = rnd.random()
    if roll < 0.08:
        return _special(rnd, tmp, index, ".json")
    d = tmp / f"policy{index}"
    d.mkdir()
    weights = SHIPPED_POLICY.with_suffix(".safetensors").read_bytes()
    data = json.loads(SHIPPED_POLICY.read_text())
    p = d / "p.json"
    if roll < 0.18:
        blob = base64.b64encode(pickle.dumps(_Payload(str(tmp / "PAYLOAD_RAN")))).decode()
        z = d / rnd.choice(("p.zip", "p.json", "p.safetensors"))
        with zipfile.ZipFile(z, "w") as f:
            f.writestr("data", json.dumps({"policy_class": {":serialized:": blob}}))
        return z
    if roll < 0.35:
        import hashlib

        n = int.from_bytes(weights[:8], "little")
        weights = _flip(rnd, weights, 0 if rnd.random() < 0.5 else 8 + n, most=4) if rnd.random() < 0.7 else \
            weights[: rnd.randrange(len(weights))]
        if rnd.random() < 0.8:
            data["weights_sha256"] = hashlib.sha256(weights).hexdigest()
    elif roll < 0.45:
        text = _flip(rnd, json.dumps(data).encode(), most=4)
        (d / "p.safetensors").write_bytes(weights)
        p.write_bytes(text)
        return p
    elif roll < 0.6:  # accepted changes: another task, duration, spread, randomisation
        data["env"].update(rnd.choice(({"episode_s": 0.5}, {"task": "track"}, {"start_spread": 3.0},
                                       {"randomize": {"mass": [0.5, 2.0], "wind": [0.0, 10.0]}}, {"physics_hz": 1000},
                                       {"integrator": "euler"})))
    else:
        for _ in range(rnd.randint(1, 3)):
            _set_random(rnd, data)
    data["weights"] = "p.safetensors" if data.get("weights") == "hover_h6_ctbr.safetensors" else data.get("weights")
    (d / "p.safetensors").write_bytes(weights)
    p.write_text(json.dumps(data, allow_nan=True, default=str))
    return p


def check_policy(path: Path, timeout: float = 30.0) -> tuple[str, str]:
    def run() -> tuple[str, str]:
        import numpy as np

        from mjrotor.envs.playback import load_policy, policy_env

        policy = load_policy(path)
        env = policy_env(policy, "h6")
        env.fleet.max_steps = min(env.fleet.max_steps, 20)
        obs, _ = env.reset(seed=0)
        for _ in range(5):
            a = policy(obs)  # an InputError (refused) if the network's actions are not finite
            if not np.isfinite(a).all():
                return "nan", "non-finite actions"
            obs, reward, *_ = env.step(a)
            if not (np.isfinite(obs).all() and math.isfinite(reward)):
                return "nan", "non-finite observation or reward"
        return "accepted", ""

    marker = path.parent / "PAYLOAD_RAN" if path.suffix == ".zip" else path.parents[1] / "PAYLOAD_RAN"
    outcome = guarded(run, timeout, str(path))
    if marker.exists():
        return "crash", "the hostile zip's payload ran"
    return outcome


# ---------------------------------------------------------------------------------------------
# environments


ENV_VALUES: dict[str, tuple[tuple, tuple]] = {  # (accepted values, the corners included; values to refuse)
    "airframe": (("x4", "h6", "hex_tilted", "y6", "o8"), (3, ["x4"], None, "nope")),
    "action": (("rotors", "ctbr", "cta"), ("rates", 1, None)),
    "action_hz": ((100.0, 50.0, 250, 25.0), (1.0, 10.0, 0, -1, 1e9, math.nan, True, "100")),
    "physics_hz": ((500.0, 1000, 200, 2000, 100), (20, 1e9, 0, math.inf)),
    "control_hz": ((None,), (1e9, 0.5, "x")),
    "episode_s": ((5.0, 0.05, 0.3, 2.0), (1e7, 1e300, -1, 0, math.nan)),
    "integrator": (("rk4", "euler"), ("implicit", 0)),
    "start_spread": ((1.0, 0.0, 10.0, 3.0), (1e6, -1, math.inf)),
    "randomize": ((None, {}, {"mass": (0.1, 10.0)}, {"inertia": (0.1, 0.1)}, {"b": (10.0, 10.0)}, {"d": (0.1, 10)},
                   {"motor_time_constant": (0.1, 10.0)}, {"wind": (0.0, 50.0)},
                   {k: (0.1, 10.0) for k in ("mass", "inertia", "b", "d", "motor_time_constant")}),
                  ({"mass": (1e-300, 1e-300)}, {"b": (1e300, 1e300)}, {"wind": (0, 1e9)}, {"mas": (1, 1)},
                   {"mass": "ab"}, [1, 2], {"mass": (True, 2)})),
    "task": (("hover", "waypoints", "track"), (["hover"], "hoover")),
}


def make_env(rnd: random.Random, tmp: Path, index: int) -> dict[str, Any]:
    """Constructor arguments, a seed and actions for a vector or single environment: mostly within
    the accepted ranges (their corners included), some beyond them or of the wrong type."""
    hostile = rnd.random() < 0.4
    kwargs = {k: rnd.choice(bad if hostile and rnd.random() < 0.3 else good)
              for k, (good, bad) in ENV_VALUES.items() if rnd.random() < 0.5}
    if hostile and rnd.random() < 0.1:
        kwargs["foo"] = 1
    vector = rnd.random() < 0.6
    num = rnd.choice((1, 2, 7, 16)) if rnd.random() < 0.95 else rnd.choice((0, True, 10**7, 2.5))
    seed = rnd.choice((0, 1, 12345, 2**63, 2**64 - 1, None)) if rnd.random() < 0.9 else rnd.choice((-1, 2**70, 1.5))
    action = rnd.choice(("complex", "string", "dict", "nan", "wide")) if hostile and rnd.random() < 0.3 else \
        rnd.choice(("uniform", "bang", "wide"))
    return {"vector": vector, "num_envs": num, "kwargs": kwargs, "seed": seed, "action": action,
            "steps": rnd.randint(1, 40), "rng": rnd.randrange(2**32)}


def _actions(kind: str, shape: tuple[int, ...], rng: Any) -> Any:
    import numpy as np

    if kind == "bang":
        return rng.choice([-1.0, 1.0], size=shape)
    if kind == "complex":
        return rng.uniform(-1, 1, size=shape) + 1j
    if kind == "string":
        return np.full(shape, "a")
    if kind == "dict":
        return {"a": 1}
    if kind == "nan":
        a = rng.uniform(-1, 1, size=shape)
        a.flat[0] = np.nan
        return a
    if kind == "wide":
        return rng.uniform(-1e6, 1e6, size=shape)
    return rng.uniform(-1, 1, size=shape)


def check_env(example: dict[str, Any], timeout: float = 60.0) -> tuple[str, str]:
    def run() -> tuple[str, str]:
        import numpy as np

        from mjrotor.envs import RotorEnv, RotorVectorEnv

        rng = np.random.default_rng(example["rng"])
        if example["vector"]:
            env: Any = RotorVectorEnv(num_envs=example["num_envs"], **example["kwargs"])
        else:
            env = RotorEnv(**example["kwargs"])
        obs, _ = env.reset(seed=example["seed"])
        for _ in range(example["steps"]):
            obs, reward, term, trunc, info = env.step(_actions(example["action"], env.action_space.shape, rng))
            values = [obs, reward, info["position_error"]] + ([info["final_obs"]] if "final_obs" in info else [])
            if not all(np.isfinite(np.asarray(v, dtype=float)).all() for v in values):
                return "nan", f"non-finite numbers from {example['kwargs']}"
        return "accepted", ""

    return guarded(run, timeout, None)


# ---------------------------------------------------------------------------------------------
# the firmware bridge: RC scripts and the firmware's motor packets


def _rc_value(rnd: random.Random) -> Any:
    return rnd.choice((0.0, 0.5, 1.0, -0.3, 1.7, 1e300, math.nan, math.inf, "hover+0.1", "hover-2", "hold 1.5",
                       "hold -1", "hold 1e400", "ramp", True, False, None, [], {}, "acro", "angle", "x" * 300, 2**70))


def make_rc(rnd: random.Random, tmp: Path, index: int) -> Path:
    """An RC script: a shipped one with steps, keys and values changed, bytes flipped or cut; or a special file."""
    from mjrotor.firmware.rc import shipped_scripts

    roll = rnd.random()
    if roll < 0.08:
        return _special(rnd, tmp, index, ".yaml")
    text = rnd.choice(sorted(shipped_scripts().values())).read_text()
    p = tmp / f"rc{index}.yaml"
    if roll < 0.35:
        out = _flip(rnd, text.encode(), most=6) if rnd.random() < 0.7 else text.encode()[: rnd.randrange(len(text))]
        p.write_bytes(out)
        return p
    import yaml

    data = yaml.safe_load(text)
    steps = data["steps"]
    for _ in range(rnd.randint(1, 4)):
        what = rnd.random()
        if what < 0.45 and steps:
            step = rnd.choice(steps)
            key = rnd.choice(("at", "arm", "mode", "throttle", "roll", "pitch", "yaw", "ramp", "aux3", "foo"))
            step[key] = _rc_value(rnd) if key != "at" else rnd.choice((-1.0, 1e9, math.nan, "1", 0.0, 5.5))
        elif what < 0.6:
            steps.append({"at": rnd.uniform(0, 30), rnd.choice(("throttle", "roll")): _rc_value(rnd)})
        elif what < 0.7:
            rnd.shuffle(steps)
        elif what < 0.8:
            data[rnd.choice(("duration", "hover", "description", "steps", "bar"))] = _odd(rnd)
        elif what < 0.9 and len(steps) < 100:  # once: the list grows to at most some 3,000 steps
            data["steps"] = steps = steps * rnd.choice((0, 2, 500))
        else:
            data.pop(rnd.choice(sorted(data)), None)
    try:
        p.write_text(yaml.safe_dump(data) if rnd.random() < 0.9 else json.dumps(data, default=str))
    except yaml.YAMLError:  # a value PyYAML cannot write (a tuple): as JSON, which YAML reads
        p.write_text(json.dumps(data, default=str))
    return p


def check_rc(path: Path, timeout: float = 10.0) -> tuple[str, str]:
    def run() -> tuple[str, str]:
        import numpy as np

        from mjrotor.firmware.rc import load_script

        script = load_script(path).resolved(0.4)
        samples = [script.at(t) for t in np.linspace(0.0, script.duration, 50)]
        if not (math.isfinite(script.duration) and all(np.isfinite(v).all() for v in samples)):
            return "nan", "a non-finite channel value or duration accepted"
        if any(((v[:4] < -1.0) | (v[:4] > 1.0)).any() for v in samples):
            return "nan", "a stick outside -1..1 accepted"
        return "accepted", ""

    return guarded(run, timeout, str(path))


def make_packet(rnd: random.Random, tmp: Path, index: int) -> dict[str, Any]:
    """A motor packet the firmware might send: a good one with bytes flipped, cut or grown, odd
    floats (NaN, inf, subnormal, huge) in the outputs, a motor count that is not the airframe's."""
    import numpy as np

    from mjrotor.firmware.betaflight import packets as P

    n = rnd.choice((4, 6, 8))
    values = [rnd.uniform(900.0, 2100.0) for _ in range(n)] + [0.0] * (16 - n)
    raw = bytearray(P.MOTORS_RAW.pack(n if rnd.random() < 0.85 else rnd.randrange(65536), *values))
    roll = rnd.random()
    if roll < 0.3:
        raw = bytearray(_flip(rnd, bytes(raw), most=4))
    elif roll < 0.5:
        struct.pack_into("<f", raw, 4 + 4 * rnd.randrange(n), rnd.choice(
            (math.nan, math.inf, -math.inf, 1e-45, 3.4e38, -3.4e38, 0.0, -0.0)))
    elif roll < 0.65:
        raw = raw[: rnd.randrange(len(raw))] if rnd.random() < 0.5 else raw + bytes(rnd.randrange(1, 16))
    size = len(raw)
    reply = bytearray(P.MOTORS_RAW_SIZE + 16)  # the link's receive buffer
    reply[: min(size, len(reply))] = raw[: len(reply)]
    return {"reply": bytes(reply), "size": size, "n": n, "perm": np.array(rnd.sample(range(n), n))}


def check_packet(example: dict[str, Any], timeout: float = 5.0) -> tuple[str, str]:
    def run() -> tuple[str, str]:
        import numpy as np

        from mjrotor.firmware.betaflight.packets import motor_outputs

        out = np.full(example["n"], 0.5)
        wrong = motor_outputs(bytearray(example["reply"]), example["size"], example["n"], example["perm"], out)
        if wrong is not None:
            if "\n" in wrong or len(wrong) > MAX_MESSAGE:
                return "bad_message", wrong[:300]
            return ("refused", wrong) if (out == 0.5).all() else ("nan", f"{wrong}, and the outputs changed")
        if not (np.isfinite(out).all() and ((out >= 0.0) & (out <= 1.0)).all()):
            return "nan", f"outputs {out} from an accepted packet"
        return "accepted", ""

    return guarded(run, timeout, None)


@dataclass(frozen=True)
class Family:
    make: Callable[[random.Random, Path, int], Any]
    check: Callable[[Any, float], tuple[str, str]]
    timeout: float


def _log_family(name: str) -> Family:
    """A flight-log family of scripts/fuzz_logs.py: a file read, replayed over 0.1 s horizons and
    identified when it can be (mjrotor replay / identify)."""
    import fuzz_logs  # scripts/fuzz_logs.py, beside this file

    return Family(lambda rnd, tmp, index: fuzz_logs.make_example(name, rnd, tmp, index),
                  lambda path, timeout: fuzz_logs.check_log_file(path, timeout=timeout), 20.0)


FAMILIES: dict[str, Family] = {
    "scene": Family(make_scene, check_scene, 20.0),
    "ulog": Family(make_ulog, check_ulog, 10.0),
    "policy": Family(make_policy, check_policy, 30.0),
    "env": Family(make_env, check_env, 60.0),
    "rc": Family(make_rc, check_rc, 10.0),  # the firmware bridge's RC scripts
    "packet": Family(make_packet, check_packet, 5.0),  # the firmware's motor packets as the bridge reads them
    # the flight-log readers (the neutral CSV valid, mutated and raw; a PX4 ULog; special files)
    **{f"log_{name}": _log_family(name) for name in ("csv_valid", "csv_mutation", "csv_raw", "ulog", "special")},
}
