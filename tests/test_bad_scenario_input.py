"""Bad scenario parameters and impossible flights are bad input (exit 2, one line), not crashes."""

import json
import subprocess
import sys

import pytest
from conftest import ROOT

BIG = """\
name: big
mass: 50
inertia: [1.1e-3, 1.2e-3, 2.3e-3]
layout: quad_x
arm_length: 0.1125
propulsion: {propeller: "5030_2", omega_max: 2200}
"""


def run(*args):
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True)


@pytest.mark.parametrize(
    "args, words",
    [
        (["--scenario", "demo", "--param", "climb_duration=-1"], "climb_duration must be positive"),
        (["--param", "height=nan"], "expected a finite number"),
        (["--scenario", "step_roll", "--param", "step_duration=-0.1"], "expected a duration >= 0"),
    ],
)
def test_bad_parameters_exit_2(args, words):
    r = run("mjrotor.run", "h6", "--no-record", *args)
    assert r.returncode == 2, r.stderr
    assert words in r.stderr and "Traceback" not in r.stderr


def test_too_heavy_airframe(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text(BIG)
    # refused on load, one line naming the rotors and the speed the hover would need
    for command in (("mjrotor.run", str(path), "--scenario", "demo", "--no-record"), ("mjrotor.analyze", str(path))):
        r = run(*command)
        assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
        assert ("cannot hold a hover: the hover needs rotors 1 (front_right), 2 (rear_left), 3 (front_left) and 4 "
                "(rear_right) beyond omega_max (1.146e+04 rad/s against 2200) (--allow-infeasible flies it anyway)"
                ) in r.stderr
    # flown anyway only when asked, then refused where the flight itself cannot be
    r = run("mjrotor.run", str(path), "--scenario", "demo", "--no-record", "--allow-infeasible")
    assert r.returncode == 2 and "cannot climb" in r.stderr and "Traceback" not in r.stderr
    r = run("mjrotor.analyze", str(path), "--simulate", "--allow-infeasible")
    assert r.returncode == 2 and "cannot hover" in r.stderr and "Traceback" not in r.stderr
    r = run("mjrotor.analyze", str(path), "--json", "--allow-infeasible")
    assert r.returncode == 0
    report = json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))
    assert report["hover"]["feasible"] is False
