"""``python -m mjrotor.run``: the JSON report, the text summary, bad input, failure and interrupt."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjrotor.cli import run
from mjrotor.model.airframe import load_airframe, shipped_airframes
from mjrotor.model.cas import cas_matrix, hover_allocation
from mjrotor.recording.reader import read_recording
from mjrotor.scenarios import scenario_names
from mjrotor.util.constants import GRAVITY

REQUIRED_KEYS = {
    "airframe", "scenario", "duration_s", "steps", "cas_rank", "hover_omega_rad_s", "max_vertical_accel_m_s2",
    "final_state", "crosscheck", "metrics", "recording", "wall_time_s",
}  # fmt: skip


def cli(*args: str, cwd: Path, code: str | None = None) -> subprocess.CompletedProcess:
    """Run the command in a fresh interpreter (``code`` replaces ``-m mjrotor.run`` when given)."""
    cmd = [sys.executable, "-c", code, *args] if code else [sys.executable, "-m", "mjrotor.run", *args]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def json_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    args = ["--scenario", "step_roll", "--duration", "0.3", "--param", "step_time=0.1", "--out", "out", "--json"]
    res = cli("x4", *args, cwd=tmp)
    return tmp, res


def test_json_is_one_object_with_the_keys(json_run):
    tmp, res = json_run
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)  # the whole of stdout is one JSON object
    assert isinstance(data, dict) and REQUIRED_KEYS <= set(data)
    assert res.stdout.strip().count("\n") == 0  # and nothing else on stdout
    assert "flying" in res.stderr  # progress goes to stderr
    assert data["airframe"] == "x4" and data["scenario"] == "step_roll"
    assert data["steps"] == 300 and data["duration_s"] == pytest.approx(0.3)
    assert set(data["final_state"]) >= {"position", "velocity", "euler"}
    assert set(data["crosscheck"]) >= {"max_position_error_m", "max_attitude_error_rad"}
    assert data["crosscheck"]["max_position_error_m"] < 1e-6  # RK4 at 1 ms agrees with the analytic model
    assert "step_torque_nm" in data["metrics"]


def test_json_figures_come_from_the_airframe(json_run):
    _, res = json_run
    data = json.loads(res.stdout)
    af = load_airframe("x4")
    assert data["cas_rank"] == 4
    assert data["hover_omega_rad_s"] == pytest.approx(float(np.sqrt(hover_allocation(af).omega2).mean()))
    expected = float(cas_matrix(af)[2] @ af.omega_max**2) / af.mass - GRAVITY
    assert data["max_vertical_accel_m_s2"] == pytest.approx(expected, rel=1e-12)
    assert data["final_state"]["euler"][0] > 0  # a positive roll torque step rolled it positive


def test_json_recording_is_written(json_run):
    tmp, res = json_run
    data = json.loads(res.stdout)
    path = tmp / data["recording"]
    assert path == tmp / "out" / "x4_step_roll.rrd" and path.is_file()
    assert read_recording(path).n_rows("timeseries/position") == data["steps"] + 1
    assert sorted(p.name for p in path.parent.iterdir()) == ["x4_step_roll.rrd"]


def test_text_summary(tmp_path, capsys):
    out = tmp_path / "o"
    code = run.main(["x4", "--scenario", "hover", "--duration", "0.2", "--out", str(out), "--name", "mine"])
    text = capsys.readouterr().out
    assert code == 0
    for needle in ("rank 4", "hover: omega", "max vertical acceleration", "cross-check", "wall time", "open it: rerun"):
        assert needle in text
    assert (out / "mine.rrd").is_file() and str(out / "mine.rrd") in text


def test_no_record_no_crosscheck(tmp_path, capsys):
    code = run.main(["x4", "--scenario", "hover", "--duration", "0.1", "--out", str(tmp_path / "o"),
                     "--no-record", "--no-crosscheck", "--json"])  # fmt: skip
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["recording"] is None and data["crosscheck"] is None
    assert not (tmp_path / "o").exists()


def test_options_reach_the_simulator(tmp_path, capsys):
    code = run.main(["x4", "--scenario", "step_pitch", "--duration", "0.1", "--dt", "0.002", "--integrator", "euler",
                     "--param", "fraction=0.2", "--seed", "7", "--no-record", "--json"])  # fmt: skip
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["steps"] == 50 and data["timestep_s"] == 0.002 and data["integrator"] == "euler"
    assert data["params"]["fraction"] == 0.2 and data["seed"] == 7


def test_list(capsys):
    assert run.main(["--list"]) == 0
    text = capsys.readouterr().out
    for name in [*shipped_airframes(), *scenario_names()]:
        assert f"  {name} " in text
    assert run.main(["--list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [a["name"] for a in data["airframes"]] == list(shipped_airframes())
    assert sum(s["default"] for s in data["scenarios"]) == 1


@pytest.mark.parametrize(
    "args, needle",
    [
        (["nosuch"], "known airframes: h6"),
        (["x4", "--duration", "-1"], "--duration must be a positive number"),
        (["x4", "--out", "FILE/sub"], "--out FILE/sub: cannot write there"),
    ],
)
def test_bad_input_exits_2_without_traceback(tmp_path, args, needle):
    (tmp_path / "FILE").write_text("a file, not a folder")
    res = cli(*args, "--json", cwd=tmp_path)
    assert res.returncode == 2
    assert needle in res.stderr and "Traceback" not in res.stderr
    assert res.stdout == ""
    assert not list(tmp_path.rglob("*.rrd"))


@pytest.mark.parametrize(
    "args, needle",
    [
        (["x4", "--scenario", "nope"], "unknown scenario 'nope'"),
        (["x4", "--param", "nope=1"], "has no parameter 'nope'"),
        (["x4", "--scenario", "demo", "--param", "fraction=abc"], "expected a number"),
        (["x4", "--name", "a/b"], "--name 'a/b'"),
        (["x4", "--dt", "0"], "--dt must be a positive number"),
        (["x4", "--duration", "nan"], "--duration must be a positive number"),
        (["x4", "--integrator", "rk5"], "invalid choice"),
        (["missing.yaml"], "missing.yaml: no such file"),
        ([], "give an airframe"),
    ],
)
def test_more_bad_input(tmp_path, capsys, args, needle):
    code = run.main([*args, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())


def test_simulation_failure_exits_1(capsys):
    # the paper's model: without drag the climb never reaches a terminal speed and leaves the bounding box
    code = run.main(["x4", "--scenario", "climb_max", "--duration", "40", "--dt", "0.01", "--integrator", "euler",
                     "--no-record", "--no-crosscheck", "--model", "paper"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 1 and "simulation failed" in err and "bounding box" in err and "Traceback" not in err


INTERRUPT = """
import os, signal, sys
import mjrotor.recording.writer as w
real = w.send_plots
def send_then_interrupt(*a, **k):
    real(*a, **k)
    # Ctrl-C in the middle of writing the file: raise_signal delivers SIGINT to this thread and
    # Python runs its handler before raise_signal returns, so the KeyboardInterrupt comes from
    # here, every time (os.kill to the process could be taken by another thread and handled later,
    # after the file was complete: the run then ended 0)
    signal.raise_signal(signal.SIGINT)
    raise AssertionError("the interrupt did not arrive")
w.send_plots = send_then_interrupt
from mjrotor.run import main
sys.exit(main(sys.argv[1:]))
"""


def test_ctrl_c_while_recording_leaves_no_rrd(tmp_path):
    res = cli("x4", "--scenario", "hover", "--duration", "0.5", "--out", "out", cwd=tmp_path, code=INTERRUPT)
    assert res.returncode == 130, res.stderr
    assert "interrupted" in res.stderr and "Traceback" not in res.stderr
    assert list((tmp_path / "out").iterdir()) == []  # neither the .rrd nor its temporary file


def test_python_dash_m_mjrotor(tmp_path):
    res = subprocess.run([sys.executable, "-m", "mjrotor", "--list"], capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 0 and "scenarios:" in res.stdout
    # a sub-command's name is the mjrotor command's (python -m mjrotor export px4 x4 is mjrotor export px4 x4)
    res = subprocess.run([sys.executable, "-m", "mjrotor", "export", "px4", "x4", "-o", "x4.params"],
                         capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
    assert res.returncode == 0 and "CA_ROTOR_COUNT" in (tmp_path / "x4.params").read_text(), res.stderr


@pytest.mark.skipif("hover_hold" not in scenario_names(), reason="no closed-loop scenarios (mjrotor.control)")
def test_closed_loop_run_records_its_target(tmp_path, capsys):
    code = run.main(["x4", "--scenario", "hover_hold", "--duration", "0.2", "--out", str(tmp_path), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["scenario"] == "hover_hold"
    rec = read_recording(data["recording"])
    t, target = rec.scalars("timeseries/position/target")
    assert target.shape == (data["steps"] + 1, 3) and np.all(np.isfinite(target))
    assert "/docs/controller" in rec.entities


def test_same_command_same_recording(tmp_path, capsys):
    args = ["x4", "--scenario", "spin_up", "--duration", "0.2", "--out", str(tmp_path / "o"), "--no-crosscheck"]
    assert run.main(args) == 0
    first = tmp_path / "first.rrd"
    (tmp_path / "o" / "x4_spin_up.rrd").rename(first)
    assert run.main(args) == 0
    capsys.readouterr()
    rerun = Path(sys.executable).with_name("rerun")
    env = {"XDG_CONFIG_HOME": str(tmp_path / "cfg"), "XDG_DATA_HOME": str(tmp_path / "data"), "HOME": str(tmp_path)}
    res = subprocess.run(
        [str(rerun), "rrd", "compare", str(first), str(tmp_path / "o" / "x4_spin_up.rrd")],
        capture_output=True, text=True, env={**os.environ, **env}, timeout=60,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout[-1500:] + res.stderr[-1500:]


def test_param_text_takes_the_default_type():
    from mjrotor.cli.job import coerce_param
    from mjrotor.util.errors import InputError

    assert coerce_param("s", "flag", False, "yes") is True and coerce_param("s", "flag", True, "0") is False
    with pytest.raises(InputError, match="expected true or false"):
        coerce_param("s", "flag", False, "maybe")
    assert coerce_param("s", "setpoint", "", "1") == "1"  # a string parameter stays a string
    assert coerce_param("s", "height", 1.0, "2.5") == "2.5"  # numbers: converted by Scenario.params
    assert coerce_param("s", "gains", None, "[1, 2]") == [1, 2]


_SPY = """
import os, sys, threading
seen = []
class Spy:
    def find_spec(self, name, path=None, target=None):
        if name == "rerun":
            seen.append((os.environ.get("RUST_LOG"), threading.current_thread().name))
        return None
sys.meta_path.insert(0, Spy())
from mjrotor.cli.main import main
try:
    main(["run", "x4", "--scenario", "hover", "--duration", "0.2", "--no-crosscheck", "--out", sys.argv[1]])
except SystemExit:
    pass
print("SEEN", seen)
"""


def test_rerun_is_first_imported_with_its_rust_logger_quiet(tmp_path):
    """Rerun reads RUST_LOG once, at its import; a recording run imports it on a thread while it
    flies, and that first import must already see RUST_LOG=off (else a failed write prints Rerun's
    own ERROR and WARN lines beside mjrotor's one-line error)."""
    env = {k: v for k, v in os.environ.items() if k != "RUST_LOG"}
    res = subprocess.run([sys.executable, "-c", _SPY, str(tmp_path)], capture_output=True, text=True, env=env,
                         timeout=300, cwd=tmp_path)
    seen = next(line for line in res.stdout.splitlines() if line.startswith("SEEN"))
    assert "('off'," in seen and "None" not in seen, (seen, res.stderr[-2000:])
