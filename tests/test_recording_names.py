"""Recordings: a default name per scenario, scene, vehicles, estimator, camera and model; a 3D view
that follows each vehicle; rotor series labelled with their rotor."""

from __future__ import annotations

from pathlib import Path

from mjrotor.cli.job import RunOptions, default_name
from mjrotor.cli.main import main
from mjrotor.model.airframe import load_airframe
from mjrotor.recording.reader import blueprint_components, blueprint_views
from mjrotor.recording.series import rotor_key, rotor_label


def test_runs_that_differ_get_files_that_differ():
    h6 = load_airframe("h6")
    name = lambda **kw: default_name(RunOptions(airframe="h6", scenario=kw.pop("scenario", "mission"), **kw),  # noqa: E731
                                     h6, "mission")
    assert name() == "h6_mission"
    assert name(scene="room", vehicles=4) == "h6_mission_room_4vehicles"
    assert name(scene="/some/where/my_world.xml") == "h6_mission_my_world"
    assert name(vehicles="examples/fleet.yaml") == "h6_mission_fleet"
    assert name(estimator="ekf") == "h6_mission_ekf"
    assert name(scene="room", camera=True) == "h6_mission_room_camera"
    assert name(model="paper") == "h6_mission_paper"
    assert len({name(), name(scene="room"), name(estimator="ekf"), name(camera=True), name(model="paper")}) == 5


def test_rotor_series_name_their_rotor():
    h6 = load_airframe("h6")
    assert rotor_label(h6, 0) == "ω1 mid_right CW"
    assert rotor_key(6) == "1 blue, 2 orange, 3 green, 4 red, 5 purple, 6 brown"


def test_a_world_recording_follows_every_vehicle(tmp_path: Path):
    argv = ["run", "x4", "--vehicles", "2", "--duration", "0.3", "--no-crosscheck", "--out", str(tmp_path)]
    assert main(argv) == 0
    path = tmp_path / "x4_mission_2vehicles.rrd"
    names = [v["name"] for v in blueprint_views(path)]
    assert "follow x4" in names and "follow x4_2" in names, names
    tracked = {c["EyeControls3D:tracking_entity"][0] for _, c in blueprint_components(path)
               if "EyeControls3D:tracking_entity" in c}
    assert tracked == {"world/vehicle", "world/vehicles/x4_2"}, tracked
