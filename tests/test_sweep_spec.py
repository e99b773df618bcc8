"""Sweep specs: expansion, run ids, field paths, and bad input reported before any run."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from mjrotor.sweep import SweepError, expand, load_sweep
from mjrotor.sweep.paths import PathError, parse_path, set_path

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scripts" / "sweeps" / "paper.yaml"


def write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip(), encoding="utf-8")
    return path


def points_of(tmp_path: Path, text: str):
    return expand(load_sweep(write(tmp_path, text)))


def error_of(tmp_path: Path, text: str) -> SweepError:
    path = write(tmp_path, text)
    with pytest.raises(SweepError) as info:
        expand(load_sweep(path))
    return info.value


# ---------------------------------------------------------------------------------------------
# expansion


def test_paper_sweep_expands_to_tables_2_3_and_the_flights():
    points = expand(load_sweep(PAPER))
    # Table 2: 3 layouts x 4 propellers; Table 3: 2 layouts x 4 pairs; 4 flights each
    assert len(points) == (3 * 4 + 2 * 4) * 4
    assert len({p.run_id for p in points}) == len(points)
    coax = [p for p in points if p.inputs["grid"] == "coaxial"]
    assert {(p.inputs["propeller"], p.inputs["propeller_bottom"]) for p in coax} == {
        ("4045_2_BN", "4045_2_BN"),
        ("5030_2", "5030_2"),
        ("5030_2", "5040_2"),
        ("5040_2", "5040_2"),
    }
    # the pair is really on the airframe: bottom rotors carry the pusher's propeller
    p = next(p for p in coax if p.inputs["propeller"] == "5030_2" and p.inputs["propeller_bottom"] == "5040_2")
    assert p.airframe_spec["propulsion"]["propeller"] == "5030_2"
    assert p.airframe_spec["propulsion_bottom"]["propeller"] == "5040_2"
    assert [p.index for p in points] == list(range(len(points)))


def test_grid_is_the_product_of_its_axes_in_order(tmp_path):
    points = points_of(
        tmp_path,
        """
        airframes: [x4, h6]
        propellers: ["5030_2", "5040_2"]
        fields:
          mass: [0.5, 0.6, 0.7]
          propulsion.omega_max: [2000.0, 2200.0]
        scenarios:
          - {name: climb_max, duration: [0.2, 0.3]}
          - {name: step_roll, duration: 0.2, params: {fraction: [0.1, 0.2]}}
        """,
    )
    assert len(points) == 2 * 2 * 3 * 2 * (2 + 2)
    first = points[0]
    assert (first.inputs["airframe"], first.inputs["propeller"], first.inputs["field.mass"]) == ("x4", "5030_2", 0.5)
    assert first.airframe_spec["mass"] == 0.5 and first.airframe_spec["propulsion"]["omega_max"] == 2000.0
    assert points[-1].inputs["airframe"] == "h6" and points[-1].params["fraction"] == 0.2
    assert {p.duration for p in points if p.scenario == "climb_max"} == {0.2, 0.3}


def test_run_id_is_stable_and_depends_on_every_input(tmp_path):
    base = """
        airframes: [x4]
        fields: {mass: [%s]}
        scenarios: [{name: climb_max, duration: 0.2}]
        """
    a = points_of(tmp_path, base % "1")[0]
    b = points_of(tmp_path, base % "1.0")[0]  # an integer and its float are the same value
    c = points_of(tmp_path, base % "1.1")[0]
    again = points_of(tmp_path, base % "1")[0]
    assert a.run_id == b.run_id == again.run_id
    assert a.run_id != c.run_id
    other = points_of(tmp_path, (base % "1").replace("0.2", "0.3"))[0]
    assert other.run_id != a.run_id
    assert len(a.run_id) == 16 and int(a.run_id, 16) >= 0


def test_tilt_of_every_rotor_by_path(tmp_path):
    points = points_of(
        tmp_path,
        """
        airframes: [hex_tilted]
        fields:
          rotors[*].tilt_deg: [5.0, 15.0]
        scenarios: [{name: hover, duration: 0.1}]
        """,
    )
    assert [r["tilt_deg"] for r in points[1].airframe_spec["rotors"]] == [15.0] * 6
    assert points[0].run_id != points[1].run_id


def test_seeds_need_something_random(tmp_path):
    err = error_of(
        tmp_path,
        """
        airframes: [x4]
        scenarios: [{name: hover, duration: 0.1}]
        seeds: 3
        """,
    )
    assert "nothing in this grid is random" in str(err) and ":3:" in str(err)
    points = points_of(
        tmp_path,
        """
        airframes: [x4]
        scenarios: [{name: hover, duration: 0.1}]
        seeds: 3
        perturb: {euler_deg: 2.0}
        """,
    )
    assert [p.seed for p in points] == [0, 1, 2] and len({p.run_id for p in points}) == 3


def test_field_paths():
    assert parse_path("rotors[*].propulsion.b").steps == ("rotors", None, "propulsion", "b")
    spec = {"propulsion": {"b": 1.0, "d": 2.0, "omega_max": 3.0}}
    out = set_path(spec, parse_path("propulsion.propeller"), "5030_2")
    assert out["propulsion"] == {"omega_max": 3.0, "propeller": "5030_2"}  # a propeller sets b and d
    assert spec["propulsion"]["b"] == 1.0  # the input is not modified
    for bad, words in (
        ("mas", "did you mean 'mass'"),
        ("propulsion.omega_mx", "did you mean 'omega_max'"),
        ("mass.x", "is a value"),
        ("propulsion[0]", "not a list"),
        ("rotors[*].", "ends in '.'"),
    ):
        with pytest.raises(PathError, match=words):
            parse_path(bad)


# ---------------------------------------------------------------------------------------------
# bad input: a clear message (file:line: field: ...) before any run starts


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("airframes: [x4]\npropelers: ['5030_2']\nscenarios: [hover]\n", 2, "did you mean 'propellers'"),
        (
            "airframes: [x4]\nscenarios: [hover]\nfields:\n  mas: [0.4]\n",
            4,
            "unknown field 'mas' (did you mean 'mass'?)",
        ),
        (
            "airframes: [x4]\nscenarios: [hover]\nfields:\n  propulsion.omega_mx: [1.0]\n",
            4,
            "did you mean 'omega_max'",
        ),
        ("airframes: []\nscenarios: [hover]\n", 1, "empty list"),
        ("airframes: [x4]\nscenarios: [hover]\nfields:\n  mass: []\n", 4, "empty list"),
        ("grids: []\nairframes: [x4]\nscenarios: [hover]\n", 1, "empty grid"),
        (
            "airframes: [x4, hex_plsu]\nscenarios: [hover]\n",
            1,
            "unknown airframe 'hex_plsu' (did you mean 'hex_plus'?)",
        ),
        ("airframes: [x4]\npropellers: ['5031_2']\nscenarios: [hover]\n", 2, "unknown propeller '5031_2'"),
        ("airframes: [x4]\nscenarios: [hovr]\n", 2, "unknown scenario 'hovr' (did you mean 'hover'?)"),
        (
            "airframes: [x4]\nscenarios:\n  - {name: hover, params: {hieght: 2}}\n",
            3,
            "has no parameter 'hieght'",
        ),
        ("airframes: [x4]\nscenarios: [hover]\nfields:\n  mass: [0.5, -1]\n", 4, "expected a positive number (kg)"),
        (
            "airframes: [x4]\nscenarios: [hover]\nfields:\n  rotors[*].tilt_deg: [10.0]\n",
            4,
            "no 'rotors' list (it uses a named layout)",
        ),
        ("airframes: [x4]\nscenarios: [hover]\n", None, None),
    ],
)
def test_bad_input_names_file_line_and_field(tmp_path, text, line, words):
    path = write(tmp_path, text)
    if words is None:
        assert expand(load_sweep(path))
        return
    with pytest.raises(SweepError) as info:
        expand(load_sweep(path))
    message = str(info.value)
    assert message.startswith(f"{path}:{line}:"), message
    assert words in message, message


def test_cli_bad_input_exit_2_one_line_nothing_run(tmp_path):
    spec = write(tmp_path, "airframes: [x4]\npropellers: ['5030_2', '9999_9']\nscenarios: [hover]\n")
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "mjrotor.sweep", str(spec), "--out", str(out), "-q"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {spec}:2: propellers[1]: unknown propeller '9999_9'")
    assert not out.exists()  # nothing was run or written


def test_dry_run_lists_every_run_and_runs_nothing(tmp_path, capsys):
    from mjrotor.cli.sweep import main

    spec = write(tmp_path, "airframes: [x4, y6]\nscenarios: [climb_max, {name: hover_hold, duration: 0.5}]\n")
    assert main([str(spec), "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-1].startswith("4 runs in 1 grid(s)")
    backends = [line.split()[1] for line in out[:-1]]
    assert backends == ["batch"] * 4  # open and closed loop are batched (by scenario)
    assert not (tmp_path / "sweeps_out").exists()
