"""The onboard camera and the sensors in a world: frames offscreen at their rate, the depth at
the image centre against the rangefinder on a scene's wall, the frames and the estimate in the
recording, and the camera's bad input (one line, exit 2)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from mjrotor.cli.run import main
from mjrotor.model.airframe import parse_airframe_text
from mjrotor.scenarios.in_world import fly_in_world
from mjrotor.world.scene import Pose

H6 = Path(__file__).resolve().parents[1] / "airframes" / "h6.yaml"
# the camera and the rangefinder side by side at the nose, both looking along body +x (the rangefinder's
# beam is its site's +z: pitched 90 deg); odd image sizes put a pixel on the optical axis
ONBOARD = """
sensors: {noise: false, imu: {}, mocap: {}, rangefinder: {position: [0.05, 0, 0.02], orientation: [0, 90, 0],
          max_range: 10.0, latency: 0.004, rate: 100}}
camera: {rate: 20, width: 161, height: 121, fovy: 70, position: [0.05, 0, 0.02], latency: 0.01}
"""


@pytest.fixture(scope="module")
def room_flight():
    af = parse_airframe_text(H6.read_text(encoding="utf-8") + ONBOARD, "h6_camera.yaml")
    # 1 m in from the west-east centre line, facing the east wall (inner face at x = 4.0 m)
    return fly_in_world("room", [af], [Pose((1.0, 0.0, 0.02), 0.0)], "hover_hold", duration=0.3,
                        with_crosscheck=False)


def test_frames_at_their_rate_stamped_with_the_latency(room_flight):
    s = room_flight.trajectory.streams
    assert os.environ.get("MUJOCO_GL") or os.environ.get("DISPLAY")
    t = s["camera.time"]
    np.testing.assert_allclose(t, 0.05 * np.arange(1, 7) + 0.01, rtol=0, atol=1e-12)
    assert s["camera.rgb"].shape == (6, 121, 161, 3) and s["camera.rgb"].dtype == np.uint8
    assert s["camera.depth"].shape == (6, 121, 161) and s["camera.depth"].dtype == np.float32


def test_depth_at_the_image_centre_is_the_rangefinder_distance_to_the_wall(room_flight):
    s = room_flight.trajectory.streams
    frame_truth = s["camera.time"] - 0.01
    i = np.searchsorted(s["rangefinder.truth_time"], frame_truth - 1e-9)
    np.testing.assert_allclose(s["rangefinder.truth_time"][i], frame_truth, rtol=0, atol=1e-12)  # the same instants
    distance = s["rangefinder.distance"][i, 0]
    assert np.all(np.abs(distance - 2.95) < 0.05)  # it sees the east wall, 4.0 - 1.0 - 0.05 m ahead
    centre = s["camera.depth"][:, 60, 80].astype(float)
    assert np.abs(centre / distance - 1.0).max() < 0.01


def test_a_colour_frame_of_the_room_is_not_blank(room_flight):
    rgb = room_flight.trajectory.streams["camera.rgb"][-1].astype(float)
    assert rgb.std() > 10.0  # not one colour
    rows = rgb.mean(axis=(1, 2))
    assert rows[-10:].mean() - rows[:10].mean() > 50.0  # the lit floor below, the (dark, translucent) wall above
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50


def test_the_recording_holds_frames_sensor_streams_and_the_estimate(tmp_path, capsys):
    import json

    from mjrotor.recording.reader import blueprint_views, read_recording

    args = ["h6", "--scene", "room", "--scenario", "hover_hold", "--duration", "0.3", "--camera", "--estimator", "ekf",
            "--no-crosscheck", "--out", str(tmp_path), "--name", "cam", "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["estimator"] == "ekf" and out["metrics"]["est_position_rmse_m"] < 0.01
    rec = read_recording(tmp_path / "cam.rrd")
    assert rec.n_rows("camera/colour") == rec.n_rows("camera/depth") == 3  # 10 Hz for 0.3 s
    t, err = rec.scalars("timeseries/estimate/position_error")
    assert err.shape[1] == 3 and len(t) > 100 and np.abs(err).max() < 0.05
    t_imu, accel = rec.scalars("timeseries/onboard/imu/accel")
    assert len(t_imu) == 150 and np.all(np.abs(accel[:, 2] - 9.81) < 1.0)  # 500 Hz; about +g up in a hover
    names = {v["name"] for v in blueprint_views(tmp_path / "cam.rrd")}
    assert {"onboard camera", "onboard depth [m]", "estimation error: position (E)"} <= names


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("camera: {width: 20000, height: 16}", "camera: the renderer (MUJOCO_GL="),
        ("camera: {width: 40000}", "camera.width: expected a whole number of pixels in [1, 32768], got int 40000"),
        ("camera: {rate: -10}", "camera.rate: expected a positive number (Hz), got -10"),
        ("camera: {rate: 300}", "camera.rate: 300 Hz is not a whole number of 0.001 s physics steps"),
        ("camera: {fovy: 200}", "camera.fovy: expected"),
    ],
)
def test_bad_camera_exits_2_with_one_line(tmp_path, capsys, extra, message):
    path = tmp_path / "bad.yaml"
    path.write_text(H6.read_text(encoding="utf-8") + "\n" + extra + "\n", encoding="utf-8")
    assert main([str(path), "--scenario", "hover", "--duration", "0.1", "--no-record", "--no-crosscheck"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1] and "Traceback" not in "\n".join(err), err


def test_frames_beyond_the_run_memory_are_refused_before_flying(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MJROTOR_MAX_RUN_MEMORY", "1e7")
    path = tmp_path / "big.yaml"
    camera = "\ncamera: {width: 640, height: 480, rate: 25}\n"
    path.write_text(H6.read_text(encoding="utf-8") + camera, encoding="utf-8")
    assert main([str(path), "--scenario", "hover_hold", "--duration", "1", "--no-record", "--no-crosscheck"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "of sensor records, estimates and camera frames, more than the 9.54 MiB a run may use" in err[-1], err
    assert "flying" not in "\n".join(err)  # refused before anything flew


def test_streams_and_frames_survive_a_trajectory_file(room_flight, tmp_path):
    from mjrotor.types.trajectory import Trajectory

    traj = room_flight.trajectory
    traj.save(tmp_path / "t.npz")
    back = Trajectory.load(tmp_path / "t.npz")
    assert set(back.streams) == set(traj.streams)
    for k, v in traj.streams.items():
        assert back.streams[k].dtype == v.dtype and np.array_equal(back.streams[k], v), k
