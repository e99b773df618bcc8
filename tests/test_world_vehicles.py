"""``mjrotor run --vehicles FILE.yaml``: a list of airframes with a spawn pose each, in one world."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from mjrotor.cli.run import main
from mjrotor.model.airframe import load_airframe
from mjrotor.scenarios.flight import fly

ROOT = Path(__file__).resolve().parents[1]


def test_a_vehicles_file_flies_each_airframe_at_its_spawn_as_alone(tmp_path, capsys):
    """h6 and a hex_plus (a file next to the vehicles file) in the room, step_xyz each: the
    hex_plus, turned 90 degrees at (1, -1, 0), ends where it ends alone, turned and moved there."""
    shutil.copy(ROOT / "airframes" / "hex_plus.yaml", tmp_path / "mine.yaml")
    spec = tmp_path / "two.yaml"
    spec.write_text("scene: room\nvehicles:\n  - {airframe: h6, spawn: '-1,1,0'}\n"
                    "  - {airframe: mine.yaml, spawn: [1, -1, 0, 90]}\n")
    assert main(["h6", "--vehicles", str(spec), "--scenario", "step_xyz", "--duration", "1.0",
                 "--no-record", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["crosscheck"] is None
    why = "no cross-check: the vehicles of this world are of different airframes"
    assert any(n.startswith(why) for n in data["notes"])
    vehicles = data["world"]["vehicles"]
    assert [(v["name"], v["airframe"]) for v in vehicles] == [("h6_1", "h6"), ("hex_plus_2", "hex_plus")]
    assert vehicles[1]["spawn"] == {"position_m": [1.0, -1.0, 0.0], "yaw_deg": pytest.approx(90.0, abs=1e-12)}
    assert data["events"] == [] and data["world"]["scene"] == "room"
    flown = fly(load_airframe("hex_plus"), "step_xyz", duration=1.0, with_crosscheck=False)
    alone = flown.trajectory.position[-1]
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    expected = np.array([1.0 + c * alone[0] - s * alone[1], -1.0 + s * alone[0] + c * alone[1], alone[2]])
    assert np.asarray(vehicles[1]["final_position_m"]) == pytest.approx(expected, abs=1e-9)
    for key in ("final_position_error_m", "max_tilt_deg", "overshoot_pct"):  # in its own frame: alone's metrics
        assert vehicles[1]["metrics"][key] == pytest.approx(flown.metrics[key], abs=1e-9), key


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("vehicles:\n  - {airframe: h6}\n  - {airframe: x4}\n",
         ":1: vehicles: the vehicles of one world must share a rotor count, got [4, 6] (h6: 6, x4: 4)"),
        ("vehicles:\n  - {airframe: h7}\n", ":2: vehicles[0].airframe: unknown airframe 'h7' (did you mean 'h6'?)"),
        ("vehicles: []\n", ":1: vehicles: expected 1 to 256 vehicles (N >= 1), got 0"),
        ("scene: room\nvehicles:\n  - {spawn: spwan}\n",
         ":3: vehicles[0].spawn: scene "),
        ("vehicles:\n  - {spawn: pad}\n", ":2: vehicles[0].spawn: site 'pad' needs a scene"),
        ("vehicles:\n  - {airframe: h6, spwan: '1,2,3'}\n",
         ":2: vehicles[0].spwan: unknown key 'spwan' (did you mean 'spawn'?)"),
        ("vehicles:\n  - {spawn: '1,2'}\n", ":2: vehicles[0].spawn: expected 3 or 4 finite numbers"),
        ("scene: rom\nvehicles:\n  - {spawn: '0,0,0'}\n", ":1: scene: unknown scene 'rom' (did you mean 'room'?)"),
        ("scene: room\nvehicles:\n  - {spawn: '1.8,1,0'}\n", "h6 starts inside 'pillar'"),
    ],
)
def test_a_bad_vehicles_file_is_one_line_naming_the_file_line_and_field(tmp_path, capsys, text, needle):
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    assert main(["h6", "--vehicles", str(spec), "--scenario", "hover_hold", "--duration", "0.1", "--no-record"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error:") and needle in err[-1] and not any("Traceback" in x for x in err)
    if "pillar" not in needle:
        assert f"{spec}:" in err[-1]


def test_no_such_vehicles_file_and_spawn_beside_a_file(tmp_path, capsys):
    assert main(["h6", "--vehicles", str(tmp_path / "none.yaml"), "--no-record"]) == 2
    assert "no such file (give a whole number N >= 1 or a vehicles YAML file)" in capsys.readouterr().err
    spec = tmp_path / "one.yaml"
    spec.write_text("vehicles:\n  - {airframe: h6}\n")
    assert main(["h6", "--vehicles", str(spec), "--spawn", "1,1,1", "--no-record"]) == 2
    assert "--spawn and a vehicles file: give each vehicle's spawn in the file" in capsys.readouterr().err


def test_a_vehicles_file_with_the_commands_sensor_flags_is_refused(tmp_path, capsys):
    spec = tmp_path / "one.yaml"
    spec.write_text("vehicles:\n  - {airframe: h6}\n")
    assert main(["h6", "--vehicles", str(spec), "--camera", "--no-record"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: --vehicles FILE.yaml with --sensors, --estimator or --camera")
