"""What makes a recording read at a glance: plot ranges with labelled ticks, legends where they hide
nothing, events that matter (phases, saturation episodes, failures), Γ_B that fits its pane."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjrotor.cli.job import RunOptions, execute
from mjrotor.control.failure import RotorFailure
from mjrotor.control.reference import Chain, FigureEight, Hold, Steps, Waypoint, Waypoints
from mjrotor.model.airframe import load_airframe
from mjrotor.recording import entities as E
from mjrotor.recording.documents import cas_markdown
from mjrotor.recording.events import episodes, failure_events, reference_events
from mjrotor.recording.framing import (
    CORNERS,
    MAX_LABELS,
    labelled_range,
    legend_box,
    plot_layout,
    points_in,
)
from mjrotor.recording.reader import read_recording
from mjrotor.recording.series import decade, in_decade, rotor_colors


def labels(lo: float, hi: float) -> list[float]:
    """The y labels the viewer draws: multiples of the smallest power of ten giving <= MAX_LABELS steps."""
    step = 10.0 ** math.ceil(math.log10((hi - lo) / MAX_LABELS))
    return [k * step for k in range(math.ceil(lo / step), math.floor(hi / step) + 1)]


@pytest.mark.parametrize(
    "lo, hi", [(1010.0, 1198.0), (1090.0, 1165.0), (-0.35, 0.35), (0.0, 5.6), (-1.1, 1.6), (0.0, 1400.0), (3.0, 3.01)]
)
def test_every_range_gets_at_least_two_labels(lo, hi):
    a, b = labelled_range(lo, hi)
    assert a <= lo and b >= hi and math.isclose(0.5 * (a + b), 0.5 * (lo + hi))
    step = 10.0 ** math.ceil(math.log10((hi - lo) / MAX_LABELS))
    assert len(labels(a, b)) >= (3 if 3 * step <= 2 * (hi - lo) else 2)
    assert b - a <= 2.0 * (hi - lo) * (1 + 1e-12)  # it zooms out at most twice


def test_rotor_speeds_of_a_hover_get_three_labels():
    """The issue: ~1030-1180 rad/s gave a single label (1100)."""
    a, b = labelled_range(1010.0, 1198.0)
    assert labels(a, b) == [1000.0, 1100.0, 1200.0]


def test_legend_goes_to_an_empty_corner():
    t = np.linspace(0.0, 10.0, 2001)
    rising = np.clip(t - 5.0, 0.0, None)  # flat at 0 on the left, rising on the right: top right is full
    layout = plot_layout(t, np.column_stack([rising, 0.5 * rising, 0 * t]), 3)
    assert layout.legend == "LeftTop"  # the first empty corner in order of preference
    lo, hi = layout.y_range
    x = (t - t[0]) / (t[-1] - t[0])
    for v in (rising, 0.5 * rising, 0 * t):
        assert points_in(legend_box(layout.legend, 3), x, (v - lo) / (hi - lo)) == 0


def test_no_legend_when_every_corner_has_data_or_too_many_series():
    t = np.linspace(0.0, 10.0, 2001)
    wave = np.column_stack([np.sin(2.0 * t), np.cos(2.0 * t)])  # reaches every corner
    assert plot_layout(t, wave, 2).legend is None
    assert plot_layout(t, np.column_stack([0 * t + k for k in range(6)]), 6).legend is None
    assert set(CORNERS) == {"RightTop", "LeftTop", "RightBottom", "LeftBottom"}


def test_cross_check_errors_in_scientific_units():
    err = np.array([0.0, 2.1e-13, 5.6e-12])
    values, unit = in_decade(err, "m")
    assert decade(err) == -12 and unit == "1e-12 m" and values.max() == pytest.approx(5.6)
    assert in_decade(np.zeros(3), "rad")[1] == "rad" and decade(np.array([3.0])) == 0


def test_rotor_colours_distinct_and_not_yellow():
    colors = rotor_colors(8)
    assert len(set(colors)) == 8
    for r, g, b, _a in colors:
        lum = 0.2126 * (r / 255) ** 2.2 + 0.7152 * (g / 255) ** 2.2 + 0.0722 * (b / 255) ** 2.2
        assert lum < 0.5  # readable on the light theme's white
    assert len(set(rotor_colors(16))) == 16


def test_saturation_episodes_merge_chatter():
    t = np.arange(0.0, 1.0, 0.001)
    flags = np.zeros_like(t, dtype=bool)
    flags[100:110] = flags[120:130] = True  # 10 ms apart: one episode
    flags[500:600] = True
    flags[950:] = True  # to the end
    assert episodes(t, flags) == [(100, 130), (500, 600), (950, None)]
    assert episodes(t, np.zeros_like(flags)) == []


def test_reference_phases():
    up = Waypoints((0.0, 0.0, 0.0), [Waypoint((0.0, 0.0, 1.5), duration=2.5, hold=0.5)])
    ref = Chain([up, FigureEight((0.0, 0.0, 1.5), laps=2.0), Hold((1.0, 2.0, 0.3), yaw=math.pi / 2)])
    assert ref.phases() == [
        (0.0, "climb to (0, 0, 1.5) m in 2.5 s"),
        (2.5, "hold (0, 0, 1.5) m for 0.5 s"),
        (3.0, "figure-eight around (0, 0, 1.5) m: 1 m, 5 s per lap, 2 laps"),
        (15.0, "hold (1, 2, 0.3) m, yaw 90 deg"),
    ]
    assert Steps([(0.0, (0, 0, 1), 0.0), (1.0, (1, 0, 1), 0.0)]).phases()[1] == (1.0, "setpoint (1, 0, 1) m")
    assert Waypoints((0, 0, 1), [Waypoint((1, 0, 1))]).phases()[0][1].startswith("move to (1, 0, 1) m in ")


def test_failure_and_phase_events_in_a_recording(tmp_path):
    report = execute(RunOptions(airframe="h6", scenario="motor_failure", duration=2.3, out=tmp_path, crosscheck=False),
                     log=lambda _m: None)  # fmt: skip
    rec = read_recording(report["recording"])
    t, texts = rec.column(E.EVENTS, "TextLog:text")
    events = {x[0]: ti for x, ti in zip(texts, t, strict=True)}
    assert events["phase: hold (0, 0, 1) m"] == 0.0
    assert events["failure: rotor 6 fails (its motor is switched off)"] == pytest.approx(2.0)
    assert events["failure detected after 50 ms: the controller allocates without rotor 6"] == pytest.approx(2.05)
    assert any(x == "saturation: rotor 6 switched off until the end" for x in events)
    assert any(x.startswith("largest tracking error: ") for x in events)
    assert len(events) < 12  # a handful of moments, not one per control period


def test_failure_events_only_for_a_failure_policy():
    class Flight:
        time = np.array([0.0, 3.0])

    class Controller:
        period = 0.002

    failure = RotorFailure(Controller(), 2, 1.0, 0.1)  # type: ignore[arg-type]
    assert [e.time for e in failure_events(failure, Flight())] == [1.0, pytest.approx(1.1)]
    assert failure_events(Controller(), Flight()) == []
    assert [e.text for e in reference_events(Hold((0, 0, 1)), Flight())] == ["phase: hold (0, 0, 1) m"]


def test_cas_table_first_and_narrow():
    text = cas_markdown(load_airframe("o8"))
    lines = text.splitlines()
    assert lines[0].startswith("**Γ_B of o8**: rank 4, sets Fz, Tphi, Ttheta, Tpsi")
    assert lines[2].startswith("| | 1 cw | 2 cw | 3 ccw")  # short headers: eight columns fit the pane
    assert len(lines[2]) < 80 and all(len(line) < 120 for line in lines[4:10])
    assert "Rotors: 1 front_right, 2 rear_left" in text


# -- the screenshot script -------------------------------------------------------------------------

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "screenshot_rrd.py"


def test_screenshot_without_a_render_context_says_so_in_one_line(tmp_path):
    rrd = tmp_path / "x.rrd"
    rrd.write_bytes(b"")  # the viewer stops before it would read it
    env = dict(os.environ, VK_ICD_FILENAMES=str(tmp_path / "no-driver.json"))  # hide every Vulkan driver
    res = subprocess.run([sys.executable, str(SCRIPT), str(rrd), str(tmp_path / "x.png"), "--timeout", "60"],
                         capture_output=True, text=True, env=env, timeout=120)  # fmt: skip
    assert res.returncode == 1 and "Traceback" not in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("error: the headless Rerun viewer ")
    assert not (tmp_path / "x.png").exists()


def test_viewer_message_is_the_panic_or_the_last_error(tmp_path):
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        from screenshot_rrd import viewer_message
    finally:
        sys.path.remove(str(SCRIPT.parent))
    log = tmp_path / "log"
    log.write_text("\x1b[32m INFO\x1b[0m started\n\x1b[33m WARN\x1b[0m Software rasterizer detected\n"
                   "thread 'main' panicked at 'Failed to get render context'\nre_viewer/src/app/mod.rs:1425\n")
    assert viewer_message(log) == "Failed to get render context"
    log.write_text(" INFO up\n ERROR cannot bind port 9876\n WARN later\n")
    assert viewer_message(log) == "cannot bind port 9876"
    assert viewer_message(tmp_path / "missing") == ""


def test_native_screenshot_of_a_recording(tmp_path):
    """Where the machine has a Vulkan driver (Debian: mesa-vulkan-drivers), a real screenshot."""
    from PIL import Image

    report = execute(RunOptions(airframe="x4", scenario="hover_hold", duration=1.0, out=tmp_path, crosscheck=False),
                     log=lambda _m: None)  # fmt: skip
    png = tmp_path / "shot.png"
    args = [str(SCRIPT), report["recording"], str(png), "--time", "0.5", "--size", "800x500", "--settle", "0"]
    res = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=180)
    if res.returncode == 1 and "render context" in res.stderr:
        pytest.skip("no Vulkan driver here: " + res.stderr.strip())
    assert res.returncode == 0, res.stderr
    image = Image.open(png)
    pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
    assert image.size == (800, 500) and len(np.unique(pixels, axis=0)) > 50  # a picture, not a blank window
