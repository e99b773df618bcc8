"""The ``mjrotor`` command: sub-commands, --help, --version, one exit-code wrapper, and the same
output as the ``python -m`` forms."""

from __future__ import annotations

import argparse
import importlib
import json
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

import mjrotor
from mjrotor.cli import exits
from mjrotor.cli.main import COMMANDS
from mjrotor.cli.main import main as mjrotor_main
from mjrotor.util.errors import AirframeError, InputError, SimulationError

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = Path(sys.executable).with_name("mjrotor")  # the console script pip installs beside python
COMMAND_NAMES = ["run", "analyze", "props", "mjcf", "sweep", "schema", "replay", "identify", "import", "export",
                 "policy", "sitl"]
PYTHON_M_FORMS = ["run", "analyze", "props", "mjcf", "sweep"]  # the documented python -m mjrotor.X forms


def mjrotor_cli() -> list[str]:
    """The console script when installed (pip install -e .), else the module it runs."""
    return [str(SCRIPT)] if SCRIPT.is_file() else [sys.executable, "-m", "mjrotor.cli.main"]


def run(cmd: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300)


def test_the_console_script_is_installed():
    assert SCRIPT.is_file(), "pip install -e . should install the mjrotor console script"


def test_help_lists_every_sub_command(tmp_path):
    res = run([*mjrotor_cli(), "--help"], tmp_path)
    assert res.returncode == 0, res.stderr
    assert [c.name for c in COMMANDS] == COMMAND_NAMES
    lines = res.stdout.splitlines()
    for c in COMMANDS:
        assert any(line.startswith(f"  {c.name} ") and line.endswith(c.help) for line in lines), c.name


def test_version_is_declared_once(tmp_path):
    res = run([*mjrotor_cli(), "--version"], tmp_path)
    assert res.returncode == 0 and res.stdout.strip() == f"mjrotor {mjrotor.__version__}"
    assert version("mjrotor") == mjrotor.__version__  # pyproject reads mjrotor/_version.py


@pytest.mark.parametrize("name", COMMAND_NAMES)
def test_every_sub_command_has_help(name, capsys):
    assert mjrotor_main([name, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: mjrotor {name} ")
    assert "Exit status: 0" in out


@pytest.mark.parametrize("name", PYTHON_M_FORMS)
def test_python_dash_m_forms_have_the_same_help(name, tmp_path):
    res = run([sys.executable, "-m", f"mjrotor.{name}", "--help"], tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith(f"usage: python -m mjrotor.{name} ")
    module = importlib.import_module(f"mjrotor.cli.{name}")
    assert callable(module.main)


def test_unknown_command_and_no_command_exit_2(capsys):
    assert mjrotor_main(["nosuch"]) == 2
    assert "invalid choice: 'nosuch'" in capsys.readouterr().err
    assert mjrotor_main([]) == 2
    assert "run" in capsys.readouterr().err


def test_bad_input_through_mjrotor_is_one_line_exit_2(tmp_path):
    res = run([*mjrotor_cli(), "run", "nosuch", "--no-record"], tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().count("\n") == 0 and res.stderr.startswith("error: ") and "known airframes" in res.stderr
    res = run([*mjrotor_cli(), "mjcf", "nosuch"], tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr and "known airframes" in res.stderr


def test_run_json_equals_python_dash_m_run_json_except_timings(tmp_path):
    via_script = run([*mjrotor_cli(), "run", "h6", "--json"], tmp_path)
    via_module = run([sys.executable, "-m", "mjrotor.run", "h6", "--json"], tmp_path)
    assert via_script.returncode == 0, via_script.stderr
    assert via_module.returncode == 0, via_module.stderr
    a, b = json.loads(via_script.stdout), json.loads(via_module.stdout)
    for report in (a, b):
        assert report["wall_time_s"] > 0 and report["timings_s"]["simulation"] > 0
        del report["wall_time_s"], report["timings_s"]
    assert a == b
    assert a["scenario"] == "mission" and a["recording"] == "runs/h6_mission.rrd"
    assert (tmp_path / "runs" / "h6_mission.rrd").is_file()


# ---------------------------------------------------------------------------------------------
# the one wrapper from errors to exit statuses


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="t")
    p.add_argument("--n", type=int)
    return p


@pytest.mark.parametrize(
    "error, status, line",
    [
        (InputError("bad.yaml: mass: expected a positive number"), 2, "error: bad.yaml: mass: expected a positive"),
        (AirframeError("no such file", source="x.yaml"), 2, "error: x.yaml: no such file"),
        (SimulationError("diverged at t = 1 s"), 1, "error: simulation failed: diverged at t = 1 s"),
        (KeyboardInterrupt(), 130, "error: interrupted"),
    ],
)
def test_errors_map_to_exit_statuses(capsys, error, status, line):
    def body(args):
        raise error

    assert exits.run_command(_parser(), [], body) == status
    err = capsys.readouterr().err
    assert err.startswith(line) and err.count("\n") == 1


def test_argparse_exits_are_returned_not_raised(capsys):
    assert exits.run_command(_parser(), ["--n", "x"], lambda args: 0) == exits.EXIT_BAD_INPUT
    assert "invalid int value" in capsys.readouterr().err
    assert exits.run_command(_parser(), ["--help"], lambda args: 1) == exits.EXIT_OK
    assert exits.run_command(_parser(), ["--n", "3"], lambda args: args.n) == 3


def test_a_bug_keeps_its_traceback():
    def body(args):
        raise ZeroDivisionError("a bug, not a user error")

    with pytest.raises(ZeroDivisionError):
        exits.run_command(_parser(), [], body)


def test_exit_statuses_are_defined_once():
    assert (exits.EXIT_OK, exits.EXIT_FAILED, exits.EXIT_BAD_INPUT, exits.EXIT_INTERRUPTED) == (0, 1, 2, 130)
    for path in (ROOT / "mjrotor").rglob("*.py"):
        if path.name != "exits.py":
            text = path.read_text()
            assert "EXIT_OK =" not in text and "= 0, 1, 2, 130" not in text, path
