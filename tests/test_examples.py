"""Every script in examples/ runs, with its quick setting, from a fresh folder, and says what it did.

Each example takes ``--quick`` (and ``MJROTOR_QUICK=1``) for a few-second run; the outputs they
write (``runs/examples/...``) land in the test's temporary folder.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mjrotor.recording.reader import read_recording

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))

# what each example must print (regular expressions, each matching one line of its stdout)
EXPECT = {
    "fly_and_record.py": [r"^h6: 6 rotors, 0\.7 kg; CAS matrix Gamma_B: 6 x 6, rank 4",
                          r"^cross-check: MuJoCo and the analytic model differ by at most \d\.\de-1[0-9] m$",
                          r"^recorded runs/examples/h6_mission\.rrd; open it with: rerun "],
    "design_a_frame.py": [r"^airframe +h6 +my_hex +my_hex_short_arms$", r"^hover autonomy \[min\] +12\.2 ",
                          r"^roll margin at hover \[rad/s\^2\] +197 +200 +155$",
                          r"^peak rotor speed \[% of omega_max\] +\d\d\.\d +\d\d\.\d +\d\d\.\d$",
                          r"^tracking: no rotor saturated, and the controller inverts this airframe's own model"],
    "fit_a_propeller.py": [r"^Cyclone T5045C +b = 1\.2949e-06 N s\^2 +R\^2 0\.9978",
                           r"^x4_t5045c +b 1\.295e-06: hover at"],
    "rotor_failure.py": [r"^h6: largest tracking error \d+ mm", r"heading drifts \d+ deg",
                         r"^recorded runs/examples/h6_rotor_failure\.rrd"],
    "sweep_and_table.py": [r"^sweep example: 8 runs in the grid, 8 in the table \(8 ok, 0 failed\)$",
                           r"^model: full aerodynamics .*; mjrotor \d+\.\d+\.\d+$",
                           r"^x4 +5030_2 +0\.12 +0\.416 +0\.9\d\d +\d\.\d\d +0\.\d\d\d +\d+$",
                           r"^x4 +5030_2 +0\.16 +0\.555 +0\.9\d\d "],
    "fleet.py": [r"^256 x 0\.5 s \(128000 vehicle-steps\) in \d+\.\d\d s", r"^distance from the setpoint: median "],
}  # fmt: skip


def test_every_example_has_its_expectations_and_a_quick_setting():
    assert sorted(EXPECT) == sorted(p.name for p in EXAMPLES)
    for path in EXAMPLES:
        text = path.read_text()
        assert text.startswith('"""') and "--quick" in text and "MJROTOR_QUICK" in text, path.name


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_quickly(path, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    start = time.perf_counter()
    res = subprocess.run([sys.executable, str(path), "--quick"], cwd=tmp_path, capture_output=True, text=True,
                         env=env, timeout=300)  # fmt: skip
    wall = time.perf_counter() - start
    assert res.returncode == 0, res.stderr[-3000:]
    assert "Traceback" not in res.stderr and "reached a sweep of its own" not in res.stderr, res.stderr[-3000:]
    lines = res.stdout.splitlines()
    for pattern in EXPECT[path.name]:
        assert any(re.search(pattern, line) for line in lines), f"{pattern!r} not in:\n{res.stdout}"
    print(f"{path.name}: {wall:.1f} s")
    if path.name == "rotor_failure.py":  # its recording lists the failure among the phases
        rec = read_recording(tmp_path / "runs" / "examples" / "h6_rotor_failure.rrd")
        texts = [x[0] for x in rec.column("events", "TextLog:text")[1]]
        assert "failure: rotor 6 fails (its motor is switched off)" in texts
        assert any(x.startswith("phase: move to (1, 0, 1.5) m in 2 s") for x in texts)


UNGUARDED_SWEEP = """
from pathlib import Path
from mjrotor.sweep import run_sweep

Path("s.yaml").write_text("name: unguarded\\nairframes: [x4, h6]\\nscenarios: [{name: climb_max, duration: 0.05}]\\n")
run_sweep(Path("s.yaml"), Path("out"), jobs=2, progress=False, plot=False)  # no `if __name__ == "__main__":`
"""


def test_a_sweep_script_without_the_main_guard_is_told_what_to_change(tmp_path):
    """Workers start with spawn, which runs the driver's script again: a script that starts a
    sweep at its top level gets one line saying what to change, not multiprocessing's traceback."""
    (tmp_path / "unguarded.py").write_text(UNGUARDED_SWEEP)
    res = subprocess.run([sys.executable, "unguarded.py"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert "Traceback" not in res.stderr, res.stderr[-3000:]
    told = [line for line in res.stderr.splitlines() if "reached a sweep of its own" in line]
    assert told, res.stderr[-3000:]
    assert str(tmp_path / "unguarded.py") in told[0] and 'if __name__ == "__main__":' in told[0]
