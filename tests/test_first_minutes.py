"""What a new user types in the first minutes: names mistyped on the command line, the order of
hints, what is printed before a parameter error, the listing's columns, scripts' --help, progress
of long calls and the benchmark verdicts."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from mjrotor.cli import run
from mjrotor.model.airframe import load_airframe, parse_airframe
from mjrotor.performance.endurance import simulate_hover_endurance
from mjrotor.util.errors import AirframeError
from mjrotor.util.progress import progress_bar
from mjrotor.util.suggest import closest, edit_distance, natural_key, suggest

ROOT = Path(__file__).resolve().parents[1]


def command(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def test_unknown_airframe_did_you_mean(tmp_path):
    res = command("-m", "mjrotor.run", "h7", cwd=tmp_path)
    assert res.returncode == 2 and res.stdout == ""
    line = res.stderr.strip()
    assert "\n" not in line and "Traceback" not in res.stderr
    assert line.startswith("error: unknown airframe 'h7' (did you mean 'h6'?); known airframes: h6, ")


def test_unknown_scenario_did_you_mean(tmp_path):
    res = command("-m", "mjrotor.run", "h6", "--scenario", "misson", cwd=tmp_path)
    assert res.returncode == 2 and "\n" not in res.stderr.strip()
    assert res.stderr.startswith("error: unknown scenario 'misson' (did you mean 'mission'?); known scenarios: ")
    assert not (tmp_path / "runs").exists()


def test_flying_is_announced_only_after_the_parameters_are_checked(tmp_path):
    res = command("-m", "mjrotor.run", "h6", "--scenario", "track", cwd=tmp_path)
    assert res.returncode == 2
    assert res.stderr.strip() == (
        "error: track: give exactly one of reference=FILE.yaml, waypoints='x,y,z;...' or setpoint='x,y,z'"
    )
    ok = command("-m", "mjrotor.run", "h6", "--scenario", "hover", "--duration", "0.05", "--no-record", cwd=tmp_path)
    assert ok.returncode == 0 and "mjrotor: flying h6, scenario hover ..." in ok.stderr


def test_airframe_error_from_python_names_the_closest(tmp_path):
    with pytest.raises(AirframeError) as err:
        load_airframe("hexplus")
    assert str(err.value).startswith("unknown airframe 'hexplus' (did you mean 'hex_plus'?)")


def test_hint_order_prefers_the_first_in_natural_order():
    props = ["4040_2", "4045_2_BN", "5030_3", "5030_2", "5040_2", "5050_3_BN"]
    assert suggest("5030", props) == " (did you mean '5030_2'?)"
    assert closest("5030_", props) == "5030_2"
    assert closest("h7", ["x4", "h6", "o8"]) == "h6"  # one edit away: short names get a hint too
    assert closest("x5", ["x8", "x4"]) == "x4"  # a tie: natural order
    assert closest("zzzz", ["h6", "x4"]) is None and suggest("zzzz", ["h6"]) == ""
    assert natural_key("5030_10") > natural_key("5030_2")
    assert edit_distance("misson", "mission") == 1 and edit_distance("hxe", "hex") == 1
    assert edit_distance("abc", "abc") == 0 and edit_distance("", "ab") == 2


def test_props_show_suggests_5030_2(tmp_path):
    res = command("-m", "mjrotor.props", "show", "5030", cwd=tmp_path)
    assert res.returncode == 2 and "did you mean '5030_2'?" in res.stderr


def test_listing_columns_hold_with_long_names():
    data = run.listing()
    long = {"name": "a_scenario_with_a_very_long_name", "duration_s": 123.5, "closed_loop": True, "default": False,
            "description": "LONG", "params": {}}  # fmt: skip
    data["scenarios"].append(long)
    data["airframes"].append({"name": "an_airframe_name_longer_than_any", "rotors": 12, "mass_kg": 1.5,
                              "description": "BIG"})  # fmt: skip
    lines = run.format_listing(data).splitlines()
    split = lines.index("scenarios:")
    end = next(i for i, line in enumerate(lines) if line.startswith("scenes "))  # the shipped scenes follow
    for block, descriptions in ((lines[1:split], data["airframes"]), (lines[split + 1 : end], data["scenarios"])):
        starts = {line.index(d["description"], 2 + len(d["name"])) for line, d in zip(block, descriptions, strict=True)}
        assert len(starts) == 1, block  # every description starts in the same column
    assert "  an_airframe_name_longer_than_any  12 rotors  1.500 kg  BIG" in lines
    assert any(line.startswith("  a_scenario_with_a_very_long_name  123.5 s  LONG") for line in lines)


def test_control_figures_help_is_quick():
    start = time.perf_counter()
    res = command(str(ROOT / "scripts" / "control_figures.py"), "--help", cwd=ROOT)
    assert res.returncode == 0 and res.stdout.startswith("usage: ") and "| airframe |" not in res.stdout
    assert time.perf_counter() - start < 30  # the whole table flies 36 flights (about a minute)
    bad = command(str(ROOT / "scripts" / "control_figures.py"), "h7", cwd=ROOT)
    assert bad.returncode == 2 and "did you mean 'h6'?" in bad.stderr


def test_benchmark_verdicts_are_plain():
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        from benchutil import load_average, verdict
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    assert verdict(0.36, 0.3) == "ratio 0.36x, target >= 0.30x: met"
    assert verdict(1.03, 1.2, at_most=True) == "ratio 1.03x, target <= 1.20x: met"
    slow = verdict(0.25, 0.3)
    assert slow.startswith("ratio 0.25x, target >= 0.30x: below the target (load average ") and "NOT" not in slow
    assert "above the target" in verdict(1.3, 1.2, at_most=True)
    assert load_average().startswith("load average ") and "cores" in load_average()
    for script in ROOT.glob("scripts/bench_*.py"):
        text = script.read_text()
        assert "NOT met" not in text and "BELOW TARGET" not in text, script.name
        assert "load_average()" in text, f"{script.name} does not print the machine's load"


def test_simulated_endurance_reports_progress():
    spec = dict(load_airframe("x4").spec)
    spec["battery"] = {**spec["battery"], "capacity_mah": 30, "usable_fraction": 1.0}
    af = parse_airframe(spec, source="<x4, 30 mAh>")
    seen: list[tuple[float, float]] = []
    r = simulate_hover_endurance(af, chunk=5.0, progress=lambda done, total: seen.append((done, total)))
    assert len(seen) >= 2 and all(total == pytest.approx(r.analytic.time) for _, total in seen)
    flown = [done for done, _ in seen]
    assert flown == sorted(flown) and flown[0] == pytest.approx(5.0) and flown[-1] >= r.time


def test_progress_bar_is_drawn_only_once_reported(capsys):
    with progress_bar("nothing yet") as report:
        pass
    assert capsys.readouterr().err == ""  # a call that fails before its first report draws nothing
    with progress_bar("steps", unit="step") as report:
        report(5, 10)
        report(10, 10)
    err = capsys.readouterr().err
    assert "steps:" in err and "/10 step" in err  # drawn on stderr (and erased when done)


def test_license_file_says_mit():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "WITHOUT WARRANTY OF ANY KIND" in text
