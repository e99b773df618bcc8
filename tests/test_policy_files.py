"""Learned policies are data: a JSON description and safetensors weights, read without any unpickler.

The shipped policy (converted once from the stable-baselines3 zip it was trained as) flies the
episode that zip flew; a stable-baselines3 zip, hostile or not, is refused in one line without
running anything from it; every malformed description or weights file is one line naming the file
and the field; the network is the MLP its closed form says.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import pickle
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from mjrotor.cli.main import main as mjrotor_main
from mjrotor.cli.run import main as run_main
from mjrotor.envs.mlp import Layer, MlpPolicy
from mjrotor.envs.savedpolicy import parse_safetensors, safetensors_bytes, write_policy
from mjrotor.util.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "docs" / "policies" / "hover_h6_ctbr.json"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def one_error_line(err: str) -> str:
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


# ---------------------------------------------------------------------------------------------
# the network


def test_mlp_is_its_closed_form():
    w1, b1 = np.array([[1.0, -2.0], [0.5, 0.25], [0.0, 1.0]]), np.array([0.1, -0.2, 0.0])
    w2, b2 = np.array([[2.0, -1.0, 0.5]]), np.array([0.3])
    net = MlpPolicy([Layer(w1, b1, "tanh"), Layer(w2, b2, "identity")], -1.0, 1.0)
    x = np.array([0.2, -0.4])
    h = np.tanh(w1 @ x + b1)
    expected = np.clip(w2 @ h + b2, -1, 1)
    assert np.allclose(net(x), expected, rtol=0, atol=1e-15)
    relu = MlpPolicy([Layer(w1, b1, "relu"), Layer(w2 * 0.01, b2, "identity")])
    assert np.allclose(relu(x), 0.01 * w2 @ np.maximum(w1 @ x + b1, 0) + b2, atol=1e-15)
    batch = np.array([[0.2, -0.4], [5.0, 5.0]])
    assert net(batch).shape == (2, 1) and np.allclose(net(batch)[0], expected)
    big = MlpPolicy([Layer(np.array([[100.0, 0.0]]), np.zeros(1), "identity")])
    assert big(np.array([1.0, 0.0]))[0] == 1.0 and big(np.array([-1.0, 0.0]))[0] == -1.0  # clipped to the box


def test_safetensors_round_trip_and_layout():
    a = np.arange(6, dtype=np.float32).reshape(2, 3)
    b = np.array([1.5, -2.5], dtype=np.float64)
    raw = safetensors_bytes({"a": a, "b": b})
    n = int.from_bytes(raw[:8], "little")
    header = json.loads(raw[8 : 8 + n])
    assert (8 + n) % 8 == 0 and header["a"] == {"dtype": "F32", "shape": [2, 3], "data_offsets": [0, 24]}
    out = parse_safetensors(raw, "t.safetensors")
    assert out["a"].dtype == np.float32 and np.array_equal(out["a"], a) and np.array_equal(out["b"], b)


# ---------------------------------------------------------------------------------------------
# the shipped policy


def test_shipped_policy_flies_the_episode_stable_baselines3_flew(tmp_path, capsys):
    """Seed 7 with the stable-baselines3 zip the policy was converted from gives return 396.1606 and a
    final error of 0.7290 cm on h6 with its aerodynamics (torch 2.13.0, stable-baselines3 2.9.2: the
    zip's own network, deterministic; seeds 0, 3, 7 equal to 4 decimals, actions within 8.4e-7); the
    numpy network flies the same episode."""
    assert "torch" not in sys.modules and "stable_baselines3" not in sys.modules
    code = run_main(["h6", "--policy", str(SHIPPED), "--seed", "7", "--json", "--out", str(tmp_path)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert abs(out["episode_return"] - 396.1606) < 2e-3 and out["episode_steps"] == 500 and not out["crashed"]
    assert abs(out["final_position_error_m"] - 0.007290) < 2e-5
    assert Path(out["recording"]).name == "h6_policy_hover_h6_ctbr.rrd"
    assert "torch" not in sys.modules and "stable_baselines3" not in sys.modules
    spec = json.loads(SHIPPED.read_text())
    weights = SHIPPED.with_suffix(".safetensors").read_bytes()
    assert spec["weights_sha256"] == hashlib.sha256(weights).hexdigest()


def test_policy_show(capsys):
    assert mjrotor_main(["policy", "show", str(SHIPPED)]) == 0
    out = capsys.readouterr().out
    assert "24 -> 128 (tanh) -> 128 (tanh) -> 4 (identity), 20,228 parameters" in out and "action=ctbr" in out


# ---------------------------------------------------------------------------------------------
# a stable-baselines3 zip is refused; the hostile one of the issue runs nothing

PAYLOAD = "open({marker!r}, 'w').write('the payload ran')"


class _Payload:
    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (exec, (PAYLOAD.format(marker=self.marker),))


def hostile_zip(path: Path, marker: Path) -> Path:
    """A stable-baselines3-shaped zip whose ``data`` holds a ``:serialized:`` cloudpickle entry that
    writes ``marker`` when unpickled (what PPO.load passes to cloudpickle.loads)."""
    blob = base64.b64encode(pickle.dumps(_Payload(str(marker)))).decode()
    data = {"policy_class": {":type:": "<class 'abc.ABCMeta'>", ":serialized:": blob},
            "observation_space": {":serialized:": blob}, "n_envs": 1}
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps(data))
        z.writestr("_stable_baselines3_version", "2.3.0")
        z.writestr("policy.pth", b"\x80\x02}q\x00.")
    return path


def test_the_hostile_zip_is_real(tmp_path):
    """The payload does what it says when unpickled (in a child process), so the test below could fail."""
    marker = tmp_path / "ran.txt"
    z = hostile_zip(tmp_path / "p.zip", marker)
    with zipfile.ZipFile(z) as f:
        blob = json.loads(f.read("data"))["policy_class"][":serialized:"]
    subprocess.run([sys.executable, "-c", "import base64, pickle, sys; pickle.loads(base64.b64decode(sys.argv[1]))",
                    blob], check=True, timeout=60)
    assert marker.read_text() == "the payload ran"


@pytest.mark.parametrize("name", ["hover.zip", "hover.json", "hover.safetensors"])
def test_a_stable_baselines3_zip_is_refused_without_running_its_payload(tmp_path, name):
    marker = tmp_path / "ran.txt"
    z = hostile_zip(tmp_path / name, marker)
    (tmp_path / "hover.json").write_text(json.dumps({"env": {"task": "hover", "airframe": "h6"}})) \
        if name != "hover.json" else None
    res = subprocess.run([sys.executable, "-m", "mjrotor", "run", "h6", "--policy", str(z), "--out", "out"],
                         cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120)
    line = one_error_line(res.stderr)
    assert res.returncode == 2 and res.stdout == ""
    assert "zip archive" in line and "run code" in line and "mjrotor policy convert" in line
    assert not marker.exists() and not (tmp_path / "out" / "h6_policy.rrd").exists()


def test_convert_says_it_runs_code(capsys):
    assert mjrotor_main(["policy", "convert", "--help"]) == 0
    help_text = " ".join(capsys.readouterr().out.split())
    assert "runs Python code stored in the file" in help_text and "convert only a file you trust" in help_text
    learning = " ".join((ROOT / "docs" / "learning.md").read_text().split())
    assert "runs code from the file" in learning


def test_convert_without_stable_baselines3_is_one_line(tmp_path, capsys):
    if "stable_baselines3" in sys.modules or _importable("stable_baselines3"):
        pytest.skip("stable-baselines3 is installed here: the conversion would load the file")
    z = hostile_zip(tmp_path / "p.zip", tmp_path / "ran.txt")
    (tmp_path / "p.json").write_text(json.dumps({"env": {"task": "hover", "airframe": "h6"}}))
    assert mjrotor_main(["policy", "convert", str(z)]) == 2
    assert "needs stable-baselines3" in one_error_line(capsys.readouterr().err.split("\n", 1)[1])
    assert not (tmp_path / "ran.txt").exists()


def _importable(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(name) is not None


# ---------------------------------------------------------------------------------------------
# malformed descriptions and weights: one line naming the file and the field


def small_policy(tmp_path: Path, env: dict | None = None) -> Path:
    rng = np.random.default_rng(0)
    layers = [(rng.standard_normal((8, 22)).astype(np.float32), np.zeros(8, np.float32), "tanh"),
              (rng.standard_normal((4, 8)).astype(np.float32) * 0.01, np.zeros(4, np.float32), "identity")]
    return write_policy(tmp_path / "p.json", layers, env or {"task": "hover", "airframe": "x4", "action": "ctbr"})


def edited(tmp_path: Path, change) -> Path:
    p = small_policy(tmp_path)
    data = json.loads(p.read_text())
    change(data)
    p.write_text(json.dumps(data))
    return p


def _set(path: str, value):
    def change(data):
        keys = path.split(".")
        node = data
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return change


@pytest.mark.parametrize("change, needle", [
    (_set("foo", 1), "foo: unknown key"),
    (_set("env", [1, 2]), "env: expected the environment's arguments"),
    (_set("env.foo", 1), "env.foo: unknown key"),
    (_set("env.episode_s", 1e7), "episode_s: an episode of 1e+07 s at physics_hz 500 is 5e+09 physics steps"),
    (_set("env.physics_hz", 1e9), "physics_hz: expected a number in [25, 100000] Hz"),
    (_set("env.task", "hoover"), "env.task: expected one of hover, waypoints, track, got 'hoover'"),
    (_set("network.layers", []), "network.layers"),
    (_set("network.action_size", 5), "the last layer gives 4 outputs; action_size is 5"),
    (_set("network.observation_size", 23), "network.layers[0].weight: shape [8, 22]; expected [outputs, 23]"),
    (_set("weights", "../../etc/passwd"), "weights: expected a string (a .safetensors file name"),
    (_set("weights_sha256", "0" * 64), "is not the weights this description was written with"),
    (_set("network.layers", [{"weight": "hidden0.weight", "bias": "hidden0.bias", "activation": "gelu"}]),
     "network.layers[0].activation: expected one of tanh, relu, identity"),
])
def test_bad_description_is_one_line(tmp_path, capsys, change, needle):
    p = edited(tmp_path, change)
    assert run_main(["x4", "--policy", str(p), "--no-record"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert needle in line, line
    with pytest.raises(InputError) as info:
        from mjrotor.envs.playback import fly_policy

        fly_policy(p, "x4")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("text, needle", [
    ('{"format": NaN}', "NaN is not a number JSON allows"),
    ('{"a": 1, "a": 2}', "the key 'a' appears twice"),
    ("[" * 100000 + "]" * 100000, "refused: nested deeper than 32 levels"),
    (b"\xff\xfe", "not a text (UTF-8) file"),
    ('{"env": {"task": "hover"}, "steps": 1}', "not a policy description (no 'format')"),
])
def test_bad_json_is_one_line(tmp_path, capsys, text, needle):
    p = tmp_path / "p.json"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    assert run_main(["x4", "--policy", str(p), "--no-record"]) == 2
    assert needle in one_error_line(capsys.readouterr().err)


def test_bad_weights_are_one_line(tmp_path, capsys):
    p = small_policy(tmp_path)
    w = p.with_suffix(".safetensors")
    raw = w.read_bytes()
    spec = json.loads(p.read_text())
    data_start = 8 + int.from_bytes(raw[:8], "little")
    for blob, needle in [
        (raw[:-10], "data_offsets: expected [begin, end] within the data"),
        ((10**12).to_bytes(8, "little") + raw[8:], "not a safetensors file (a header of"),
        (raw[:8] + raw[8:].replace(b'"F32"', b'"I64"', 1), "expected F32 or F64"),
        (raw[:data_start] + b"\x00\x00\xc0\x7f" + raw[data_start + 4 :], "NaN or an infinity"),
    ]:
        w.write_bytes(blob)
        spec["weights_sha256"] = hashlib.sha256(blob).hexdigest()
        p.write_text(json.dumps(spec))
        assert run_main(["x4", "--policy", str(p), "--no-record"]) == 2
        assert needle in one_error_line(capsys.readouterr().err), needle


def test_special_and_huge_policy_files_are_refused(tmp_path, capsys, monkeypatch):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    assert run_main(["x4", "--policy", str(fifo), "--no-record"]) == 2
    assert "is a FIFO (named pipe)" in one_error_line(capsys.readouterr().err)
    p = small_policy(tmp_path)
    monkeypatch.setenv("MJROTOR_POLICY_MAX_BYTES", "100")
    assert run_main(["x4", "--policy", str(p), "--no-record"]) == 2
    assert "refused: the file is larger than the limit of 100 bytes (MJROTOR_POLICY_MAX_BYTES)" in one_error_line(
        capsys.readouterr().err)


def test_policy_name_is_checked_like_a_runs(tmp_path, capsys):
    p = small_policy(tmp_path)
    for name, needle in [("../../x", "give a file name without a folder"), ("/abs/x", "without a folder"),
                         ("a" * 300, "300 bytes, at most 200")]:
        assert run_main(["x4", "--policy", str(p), "--name", name, "--out", str(tmp_path / "out")]) == 2
        assert needle in one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
    assert not list(tmp_path.parent.glob("x.rrd"))


def test_a_policy_recording_on_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    """The disk fills as Rerun closes the file: its writer logs that and returns; the footer check
    finds the file without its end."""
    import rerun as rr

    import mjrotor.recording.writer as writer

    real = rr.RecordingStream.disconnect

    def disconnect_and_lose_the_footer(self):
        real(self)
        for part in (tmp_path / "out").glob(".*.part"):
            with open(part, "r+b") as fh:
                fh.truncate(max(0, part.stat().st_size - 20))

    class Usage:
        free = 0

    monkeypatch.setattr(rr.RecordingStream, "disconnect", disconnect_and_lose_the_footer)
    monkeypatch.setattr(writer.shutil, "disk_usage", lambda path: Usage())
    p = small_policy(tmp_path)
    code = run_main(["x4", "--policy", str(p), "--out", str(tmp_path / "out")])
    line = one_error_line(capsys.readouterr().err)
    assert code == 1 and "No space left on device" in line and "no recording was kept" in line
    assert list((tmp_path / "out").iterdir()) == []
