"""No NaN leaves: reports and ``--json`` are strict JSON, a non-finite figure is null with a reason,
and inputs that would give NaN or never end are refused with one line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mjrotor.cli import props, run
from mjrotor.model.airframe import parse_airframe_text, shipped_airframes
from mjrotor.performance.endurance import simulate_hover_endurance
from mjrotor.types.trajectory import Trajectory
from mjrotor.util.errors import InputError
from mjrotor.util.jsonable import nonfinite


def strict(text: str):
    """json.loads that refuses NaN, Infinity and -Infinity (what json.dumps writes without allow_nan=False)."""

    def refuse(word: str):
        raise AssertionError(f"non-strict JSON: {word}")

    return json.loads(text, parse_constant=refuse)


def test_props_fit_json_of_a_constant_thrust_is_strict(tmp_path, capsys):
    csv = tmp_path / "const.csv"
    csv.write_text("rpm,thrust_n\n1000,0.5\n2000,0.5\n3000,0.5\n4000,0.5\n")
    assert props.main(["fit", str(csv), "--json"]) == 0
    (fit,) = strict(capsys.readouterr().out)
    assert fit["r2"] is None
    assert fit["null_reasons"] == {"r2": "the fitted quantity is constant over the data (R^2 is undefined)"}
    assert fit["b"] > 0


@pytest.mark.parametrize(
    "rows, message",
    [
        ("1000,-0.5\n2000,-1\n3000,-2\n",
         "error: neg: the thrust fits b = -2.09363e-05 N s^2, not a positive number (thrust must grow with the speed: "
         "the data's thrust runs from -2 to -0.5 N)"),
        ("1e200,0.5\n2e200,1\n",
         "error: {csv}:2: data row 1, column 'rpm': rotor speed 1e200 is outside [0.01, 100000] rad/s (or 0)"),
        ("1e-200,0.5\n2e-200,1\n",
         "error: {csv}:2: data row 1, column 'rpm': rotor speed 1e-200 is outside [0.01, 100000] rad/s (or 0)"),
        ("1000,1e300\n2000,1\n",
         "error: {csv}:2: data row 1, column 'thrust_n': 1e300 is beyond +-1e+09 (expected a measurement)"),
    ],
)
def test_props_fit_refuses_what_has_no_fit(tmp_path, capsys, rows, message):
    csv = tmp_path / "neg.csv"
    csv.write_text("rpm,thrust_n\n" + rows)
    assert props.main(["fit", str(csv), "--json"]) == 2
    out = capsys.readouterr()
    assert out.out == ""
    assert out.err.strip() == message.format(csv=csv)


def test_run_json_is_strict_with_reasons_for_null(capsys):
    code = run.main(["h6", "--scenario", "step_xyz", "--duration", "0.6", "--no-record", "--no-crosscheck", "--json"])
    assert code == 0
    data = strict(capsys.readouterr().out)
    assert data["metrics"]["settling_time_s"] is None and data["metrics"]["rise_time_s_z"] is None
    assert data["null_reasons"]["metrics.settling_time_s"] == (
        "the response never settled within +-2 % of the step before the end of the flight")
    assert data["null_reasons"]["metrics.rise_time_s_z"] == (
        "the response never rose from 10 % to 90 % of the step before the end of the flight")
    assert not nonfinite(data)
    nulls = {f"metrics.{k}" for k, v in data["metrics"].items() if v is None}
    assert nulls == set(data["null_reasons"])


def test_summary_says_why_a_metric_is_none(capsys):
    assert run.main(["h6", "--scenario", "step_xyz", "--duration", "0.6", "--no-record", "--no-crosscheck"]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out.lower().replace("nance", "")
    assert "  None: settling_time_s_x, settling_time_s_y, settling_time_s_z, settling_time_s: the response never " \
        "settled within +-2 % of the step before the end of the flight" in out


def test_a_report_without_nulls_has_no_reasons(capsys):
    assert run.main(["x4", "--scenario", "hover", "--duration", "0.2", "--no-record", "--json"]) == 0
    data = strict(capsys.readouterr().out)
    assert "null_reasons" not in data


def test_nonfinite_paths():
    value = {"a": [1.0, math.nan, {"b": np.float64(np.inf)}], "c": np.array([0.0, -np.inf]), "d": "nan", "e": 3}
    assert [p for p, _ in nonfinite(value)] == ["a[1]", "a[2].b", "c[1]"]


def test_hover_endurance_of_a_huge_battery_is_refused_at_once():
    text = shipped_airframes()["x4"].read_text().replace("capacity_mah: 1500", "capacity_mah: 1.0e+7")
    assert "capacity_mah: 1.0e+7" in text
    af = parse_airframe_text(text, source="big_battery.yaml")
    with pytest.raises(InputError) as info:
        simulate_hover_endurance(af)
    msg = str(info.value)
    assert msg.startswith("big_battery.yaml: battery: simulating the hover until the battery ends it would fly up "
                          "to 9.313e+06 s (twice the analytic autonomy of 1293 h), 9.31e+09 physics steps, more than "
                          "the 1e+08 one run may take"), msg


def test_trajectory_meta_with_nan_saves_as_strict_json(tmp_path):
    t = np.linspace(0.0, 1.0, 3)
    z3, z4 = np.zeros((3, 3)), np.tile([1.0, 0, 0, 0], (3, 1))
    traj = Trajectory(t, z3, z4, z3, z3, z3, z3, np.zeros((3, 2)), np.zeros((3, 2)), z3, z3, np.zeros((3, 6)), z3,
                      meta={"x": math.nan, "y": [1.0, math.inf]})
    back = Trajectory.load(traj.save(tmp_path / "t.npz"))
    assert back.meta == {"x": None, "y": [1.0, None]}
