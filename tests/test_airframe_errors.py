"""Bad airframe input gives AirframeError naming file, line, field and expectation."""

import subprocess
import sys

import pytest
from conftest import ROOT

import mjrotor
from mjrotor import AirframeError

GOOD = """\
name: t
mass: 0.5
inertia: [1.0e-3, 1.0e-3, 2.0e-3]
layout: quad_x
arm_length: 0.1
propulsion:
  b: 1.0e-6
  d: 1.0e-8
  omega_max: 2000
"""

ROTORS = """\
name: t
mass: 0.5
inertia: [1.0e-3, 1.0e-3, 2.0e-3]
propulsion: {b: 1.0e-6, d: 1.0e-8, omega_max: 2000}
rotors:
  - {angle_deg: 45, arm: 0.1, spin: ccw}
  - {angle_deg: 135, arm: 0.1, spin: cw}
  - {angle_deg: 225, arm: 0.1, spin: ccw}
  - {angle_deg: 315, arm: 0.1, spin: SPIN}
"""


def load(tmp_path, text):
    p = tmp_path / "af.yaml"
    p.write_text(text)
    return mjrotor.load_airframe(p), p


def error_of(tmp_path, text) -> AirframeError:
    with pytest.raises(AirframeError) as info:
        load(tmp_path, text)
    assert str(tmp_path / "af.yaml") in str(info.value)
    return info.value


def test_good_loads(tmp_path):
    af, _ = load(tmp_path, GOOD)
    assert af.n_rotors == 4


@pytest.mark.parametrize(
    "text, path, line, words",
    [
        (GOOD.replace("mass:", "mas:"), "mas", 2, ["unknown key", "did you mean 'mass'"]),
        (GOOD.replace("mass: 0.5\n", ""), "mass", None, ["missing", "positive number"]),
        (GOOD.replace("mass: 0.5", "mass: -1"), "mass", 2, ["positive number"]),
        (GOOD.replace("mass: 0.5", "mass: .nan"), "mass", 2, ["non-finite"]),
        (GOOD.replace("[1.0e-3, 1.0e-3, 2.0e-3]", "[1.0e-3, -1.0e-3, 2.0e-3]"), "inertia", 3, ["positive definite"]),
        (GOOD.replace("[1.0e-3, 1.0e-3, 2.0e-3]", "[1.0e-3, 1.0e-3, 3.0e-3]"), "inertia", 3, ["triangle inequality"]),
        (GOOD.replace("quad_x", "quad_q"), "layout", 4, ["unknown layout", "quad_x"]),
        (GOOD.replace("  b: 1.0e-6", "  b: .inf"), "propulsion.b", 7, ["non-finite"]),
        (ROTORS, "rotors[3].spin", 9, ["cw or ccw"]),
        (GOOD.replace("layout: quad_x\narm_length: 0.1\n", ""), None, None, ["no rotors"]),
        (GOOD.replace("layout: quad_x\narm_length: 0.1\n", "rotors: []\n"), "rotors", 4, ["no rotors"]),
        ("name: [unclosed\n", None, 2, ["not valid YAML"]),
        ("- just\n- a list\n", None, None, ["mapping"]),
        ("!!python/object/apply:os.system ['echo hi']\n", None, 1, ["tag not allowed"]),
        (GOOD + "extra: !!python/name:os.system\n", None, 10, ["tag not allowed"]),
        (GOOD.replace("mass: 0.5", "mass: 0.5\nmass: 0.6"), "mass", 3, ["duplicate key"]),
    ],
)
def test_bad_input(tmp_path, text, path, line, words):
    err = error_of(tmp_path, text)
    msg = str(err)
    if path:
        assert err.path == path, msg
        assert path in msg
    if line:
        assert err.line == line, msg
        assert f":{line}:" in msg
    for w in words:
        assert w in msg, msg


def test_same_place_rotors(tmp_path):
    text = ROTORS.replace("SPIN", "cw").replace("angle_deg: 225", "angle_deg: 45")
    err = error_of(tmp_path, text)
    assert "same place" in str(err) and err.path == "rotors[2].position"


def test_not_utf8(tmp_path):
    p = tmp_path / "af.yaml"
    p.write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(AirframeError, match="not a text"):
        mjrotor.load_airframe(p)


def test_unknown_name_lists_known():
    with pytest.raises(AirframeError, match="known airframes: .*h6"):
        mjrotor.load_airframe("h7")


def test_python_tag_not_executed(tmp_path):
    marker = tmp_path / "pwned"
    text = f"!!python/object/apply:os.system ['touch {marker}']\n"
    with pytest.raises(AirframeError):
        load(tmp_path, text)
    assert not marker.exists()


def test_cli_prints_one_message(tmp_path):
    p = tmp_path / "af.yaml"
    p.write_text(GOOD.replace("mass:", "mas:"))
    r = subprocess.run([sys.executable, "-m", "mjrotor.mjcf", str(p)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "mas" in r.stderr and ":2:" in r.stderr
