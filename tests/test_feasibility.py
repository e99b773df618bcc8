"""Hover feasibility and yaw balance, checked on load: a layout that cannot hover is refused in one
line naming its rotors, or flown with --allow-infeasible and then says so on every output; no
metric is ever NaN."""

from __future__ import annotations

import copy
import json
import random
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import mjrotor
from mjrotor.cli.main import main
from mjrotor.model.layouts import LAYOUTS
from mjrotor.scenarios.flight import fly
from mjrotor.util.errors import AirframeError, MjrotorError
from mjrotor.util.jsonable import nonfinite

ROOT = Path(__file__).resolve().parents[1]
THREE_CCW = """\
name: x4_3ccw
mass: 0.5
inertia: [1.1090e-03, 1.2290e-03, 2.2526e-03]
rotors:
  - {angle_deg: 45, arm: 0.1125, spin: ccw}
  - {angle_deg: 225, arm: 0.1125, spin: ccw}
  - {angle_deg: 135, arm: 0.1125, spin: ccw}
  - {angle_deg: 315, arm: 0.1125, spin: cw}
propulsion: {propeller: "5030_2", omega_max: 2200.0, motor_time_constant: 0.02, rotor_inertia: 5.0e-06}
"""


def hex_with_a_flipped_spin() -> str:
    spec = yaml.safe_load((ROOT / "airframes" / "h6.yaml").read_text())
    spec.pop("layout"), spec.pop("arm_length")
    spec["name"] = "h6_flipped"
    rotors = []
    for i, lr in enumerate(LAYOUTS["hex_x"]):
        c, s = lr.unit_xy()
        spin = {"cw": "ccw", "ccw": "cw"}[lr.spin] if i == 0 else lr.spin
        rotors.append({"name": lr.name, "angle_deg": float(np.degrees(np.arctan2(s, c))), "arm": 0.14, "spin": spin})
    spec["rotors"] = rotors
    return yaml.safe_dump(spec)


@pytest.fixture
def files(tmp_path):
    (tmp_path / "x4_3ccw.yaml").write_text(THREE_CCW)
    (tmp_path / "h6_flipped.yaml").write_text(hex_with_a_flipped_spin())
    return tmp_path


def test_the_three_ccw_quad_is_refused_naming_the_rotors(files, capsys):
    assert main(["run", str(files / "x4_3ccw.yaml"), "--no-record"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "the hover needs rotors 1 and 2 stopped" in err
    assert "spins 3 CCW (rotors 1, 2 and 3) against 1 CW (rotor 4)" in err


def test_a_hex_with_a_flipped_spin_is_refused_naming_the_rotors(files):
    with pytest.raises(AirframeError) as info:
        mjrotor.load_airframe(files / "h6_flipped.yaml")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(files / "h6_flipped.yaml"))
    assert ("spins 4 CCW (rotors 1 (mid_right), 2 (mid_left), 4 (rear_right) and 5 (front_right)) against 2 CW "
            "(rotors 3 (front_left) and 6 (rear_left))") in msg
    assert "639-1356 rad/s" in msg  # the uneven speeds its hover needs


@pytest.mark.parametrize("name", ["x4_3ccw.yaml", "h6_flipped.yaml"])
def test_flown_with_the_flag_every_output_says_so(files, capsys, name):
    out = files / "runs"
    argv = ["run", str(files / name), "--allow-infeasible", "--duration", "1", "--no-crosscheck", "--out", str(out)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "WARNING: this airframe cannot hold a hover, flown anyway" in captured.out  # the summary
    assert "mjrotor: warning:" in captured.err
    assert main([*argv, "--json", "--no-record"]) == 0
    data = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"non-standard JSON {c}"))
    assert data["infeasible"] and "cannot" not in data["infeasible"][0][:6]
    assert not nonfinite(data)  # strict JSON: null with a reason, never NaN
    from mjrotor.recording import entities as E
    from mjrotor.recording.reader import read_recording

    static = read_recording(next(out.glob("*.rrd"))).static  # the recording's summary and run document
    assert "WARNING: this airframe cannot hold a hover" in static["/" + E.DOC_SUMMARY]["TextDocument:text"][0]
    assert '"infeasible": [' in static["/" + E.DOC_RUN]["TextDocument:text"][0]


def test_the_api_flies_an_infeasible_airframe_only_when_asked(files):
    with pytest.raises(AirframeError):
        mjrotor.load_airframe(files / "x4_3ccw.yaml")
    af = mjrotor.load_airframe(files / "x4_3ccw.yaml", allow_infeasible=True)
    assert af.infeasible
    for scenario in ("hover", "mission"):
        r = fly(af, scenario, duration=0.5, with_crosscheck=False)
        assert not nonfinite(r.metrics), r.metrics
    assert r.metrics["time_saturated_s"] > 0  # the stopped rotors sit at their limit


def test_generated_airframes_refused_in_one_line_or_flown_with_the_flag_without_nan(tmp_path):
    """Held-out-style generated airframes (scripts/fuzz.py's valid family, a seed of its own)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import fuzz
        import fuzzguard
    finally:
        sys.path.pop(0)
    rnd = random.Random(2025)
    refused_for_hover = flown = 0
    for i in range(300):
        path = tmp_path / f"gen{i}.yaml"
        path.write_text(yaml.safe_dump(copy.deepcopy(fuzz.valid_spec(rnd))))
        try:
            mjrotor.load_airframe(path)
            continue
        except MjrotorError as exc:
            msg = str(exc)
            assert "\n" not in msg and len(msg) <= fuzzguard.MAX_MESSAGE and msg.startswith(str(path)), msg
            if "cannot hold a hover" not in msg:
                continue
        refused_for_hover += 1
        af = mjrotor.load_airframe(path, allow_infeasible=True)
        try:
            r = fly(af, "hover", duration=0.05, with_crosscheck=False)
        except MjrotorError as exc:  # a one-line refusal or divergence is an outcome too
            assert "\n" not in str(exc)
            continue
        flown += 1
        assert not nonfinite(r.metrics), (path.read_text(), r.metrics)
    assert refused_for_hover >= 3 and flown >= 1, (refused_for_hover, flown)
