"""The Rerun recording: read back with rerun.chunk.RrdReader, it holds exactly what was flown."""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjrotor.model.airframe import load_airframe
from mjrotor.performance.figures import electrical_power_series
from mjrotor.physics.crosscheck import analytic_replay
from mjrotor.recording import entities as E
from mjrotor.recording import write_recording
from mjrotor.recording.convert import quat_wxyz_to_xyzw
from mjrotor.recording.events import flight_events
from mjrotor.recording.reader import blueprint_components, blueprint_views, read_recording
from mjrotor.recording.scene import path_samples, rotor_thrust, thrust_scale
from mjrotor.recording.series import crosscheck_errors, decade
from mjrotor.scenarios.flight import fly

RERUN = Path(sys.executable).with_name("rerun")
RUN_INFO = {"airframe": "x4", "scenario": "demo", "seed": 0}


def rerun_cli(*args: str, tmp: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, XDG_CONFIG_HOME=str(tmp / "cfg"), XDG_DATA_HOME=str(tmp / "data"), HOME=str(tmp))
    return subprocess.run([str(RERUN), *args], capture_output=True, text=True, env=env, timeout=60)


@pytest.fixture(scope="module")
def flight():
    af = load_airframe("x4")
    # 2.8 s of a shortened demo: hover, a max-thrust climb (rotors at w_max), the brake, the roll doublet
    result = fly(af, "demo", duration=2.8, params={"climb_duration": 0.1}, with_crosscheck=False)
    return af, result.trajectory, analytic_replay(af, result.trajectory)


@pytest.fixture(scope="module")
def recorded(flight, tmp_path_factory):
    af, traj, ref = flight
    path = tmp_path_factory.mktemp("rec") / "x4_demo.rrd"
    power = electrical_power_series(af, traj.omega)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("mjrotor.recording.blocks.BLOCK_ROWS", 1000)  # a few blocks for this short flight
        out = write_recording(
            path, af, traj, analytic=ref, electrical_power=power, run_info=RUN_INFO, summary_text="summary text"
        )
    return out, read_recording(out)


def test_file_written_atomically_and_alone(recorded):
    path, _ = recorded
    assert path.is_file() and path.stat().st_size > 0
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary file left beside it


def test_entity_paths_exist(recorded, flight):
    _, rec = recorded
    af, _, _ = flight
    expected = {
        E.WORLD, E.VEHICLE, E.VEHICLE_MESH, E.VEHICLE_MARKER, E.THRUST, E.PATH, E.POSITION, E.EULER, E.VELOCITY,
        E.VELOCITY_BODY, E.RATES, E.ROTOR_CMD, E.ROTOR_ACTUAL, E.FORCE, E.TORQUE, E.SHAFT_POWER,
        E.POSITION_ERROR, E.ATTITUDE_ERROR, E.EVENTS, E.DOC_AIRFRAME, E.DOC_CAS, E.DOC_RUN, E.DOC_SUMMARY,
    }  # fmt: skip
    if af.power is not None:
        expected.add(E.ELECTRICAL_POWER)
    missing = {"/" + e for e in expected} - rec.entities
    assert not missing


TEMPORAL = (
    E.VEHICLE, E.THRUST, E.POSITION, E.EULER, E.VELOCITY, E.VELOCITY_BODY, E.RATES, E.ROTOR_CMD,
    E.ROTOR_ACTUAL, E.FORCE, E.TORQUE, E.SHAFT_POWER, E.POSITION_ERROR, E.ATTITUDE_ERROR,
)  # fmt: skip


@pytest.mark.parametrize("entity", TEMPORAL)
def test_row_counts_equal_logged_steps(recorded, flight, entity):
    _, rec = recorded
    _, traj, _ = flight
    assert rec.n_rows(entity) == traj.n_samples == traj.meta["n_steps"] + 1
    sizes = [b.num_rows for b in rec.temporal["/" + entity]]
    assert len(sizes) == -(-traj.n_samples // 1000) and max(sizes) <= 1000  # sent in blocks of 1000 rows


@pytest.mark.parametrize(
    "entity, field",
    [
        (E.POSITION, "position"),
        (E.EULER, "euler"),
        (E.VELOCITY, "velocity"),
        (E.VELOCITY_BODY, "velocity_body"),
        (E.RATES, "omega_body"),
        (E.ROTOR_CMD, "omega_cmd"),
        (E.ROTOR_ACTUAL, "omega"),
        (E.FORCE, "force_body"),
        (E.TORQUE, "torque_body"),
    ],
)
def test_series_equal_trajectory_exactly(recorded, flight, entity, field):
    _, rec = recorded
    _, traj, _ = flight
    t, values = rec.scalars(entity)
    assert values.dtype == np.float64
    np.testing.assert_array_equal(values, getattr(traj, field))
    np.testing.assert_allclose(t, traj.time, rtol=0, atol=1e-9)  # the timeline is in ns


def test_flight_is_not_trivial(flight):
    """The fixture flies something worth checking: rotors leave hover and hit w_max."""
    af, traj, _ = flight
    assert np.any(traj.omega_cmd >= af.omega_max) and np.ptp(traj.position[:, 2]) > 0.1


def test_crosscheck_and_power_series(recorded, flight):
    _, rec = recorded
    af, traj, ref = flight
    pos_err, att_err = crosscheck_errors(traj, ref)
    # logged in units of the power of ten named in the series (the viewer's ticks read 0..9, not 0.000 000 000 005)
    for entity, err, unit in ((E.POSITION_ERROR, pos_err, "m"), (E.ATTITUDE_ERROR, att_err, "rad")):
        e = decade(err)
        assert -16 < e < -8  # ~1e-12: the two models agree
        assert rec.static["/" + entity]["SeriesLines:names"] == [f"{entity.rsplit('/', 1)[1].replace('_', ' ')} "
                                                                  f"[1e{e} {unit}]"]
        logged = rec.scalars(entity)[1][:, 0]
        assert 1.0 <= logged.max() < 10.0
        np.testing.assert_allclose(logged * 10.0**e, err, rtol=1e-15, atol=0)
    shaft = rec.scalars(E.SHAFT_POWER)[1][:, 0]
    np.testing.assert_allclose(shaft, np.sum(af.d * traj.omega**3, axis=1), rtol=1e-12)
    power = electrical_power_series(af, traj.omega)
    if power is not None:
        np.testing.assert_array_equal(rec.scalars(E.ELECTRICAL_POWER)[1][:, 0], power)
        assert np.all(power > shaft)  # losses and avionics


def test_pose_is_the_trajectory_in_rerun_quaternion_order(recorded, flight):
    _, rec = recorded
    _, traj, _ = flight
    _, quat = rec.column(E.VEHICLE, "Transform3D:quaternion")
    _, trans = rec.column(E.VEHICLE, "Transform3D:translation")
    quat = np.array([q[0] for q in quat])
    trans = np.array([p[0] for p in trans])
    np.testing.assert_allclose(trans, traj.position, rtol=1e-6, atol=1e-6)  # stored as float32
    np.testing.assert_allclose(quat, traj.quaternion[:, [1, 2, 3, 0]], atol=1e-7)
    assert np.any(np.abs(traj.quaternion[:, 1:]) > 1e-3)  # the vehicle did rotate: the order matters


def test_thrust_arrows_in_body_frame(recorded, flight):
    _, rec = recorded
    af, traj, _ = flight
    _, rows = rec.column(E.THRUST, "Arrows3D:vectors")
    vectors = np.array(rows)  # (T, N, 3)
    assert vectors.shape == (traj.n_samples, af.n_rotors, 3)
    expected = thrust_scale(af) * rotor_thrust(af, traj)[:, :, None] * af.axes[None]
    np.testing.assert_allclose(vectors, expected, rtol=1e-6, atol=1e-9)
    origins = np.array(rec.static["/" + E.THRUST]["Arrows3D:origins"])
    np.testing.assert_allclose(origins, af.positions, atol=1e-7)
    # at hover the arrows are half an arm long, by construction of the scale
    hover_len = np.linalg.norm(vectors[0], axis=1)
    np.testing.assert_allclose(hover_len, 0.5 * np.max(np.linalg.norm(af.positions[:, :2], axis=1)), rtol=1e-5)


def test_static_content(recorded, flight):
    _, rec = recorded
    af, traj, _ = flight
    static = rec.static
    assert static["/" + E.WORLD]["ViewCoordinates:xyz"]  # Z-up world
    mesh = static["/" + E.VEHICLE_MESH]
    n_vertices = len(mesh["Mesh3D:vertex_positions"])
    assert n_vertices > 100 and len(mesh["Mesh3D:vertex_colors"]) == n_vertices
    assert static["/" + E.DOC_AIRFRAME]["TextDocument:text"][0] == Path(af.source).read_text(encoding="utf-8")
    cas = static["/" + E.DOC_CAS]["TextDocument:text"][0]
    assert cas.startswith("**Γ_B of x4**: rank 4") and f"| {af.b[0]:.4g} |" in cas
    assert '"scenario": "demo"' in static["/" + E.DOC_RUN]["TextDocument:text"][0]


def test_only_the_sim_time_timeline(recorded):
    _, rec = recorded
    for entity, batches in rec.temporal.items():
        for b in batches:
            timelines = [f.name for f in b.schema if f.metadata and f.metadata.get(b"rerun:kind") == b"index"]
            assert timelines == [E.TIMELINE], entity  # no log_time / log_tick: reproducible


def test_events_logged(recorded, flight):
    _, rec = recorded
    af, traj, _ = flight
    t, texts = rec.column(E.EVENTS, "TextLog:text")
    texts = [x[0] for x in texts]
    assert texts[0].startswith("start") and texts[-1].startswith("end")
    assert sum("at ω_max" in x for x in texts) == af.n_rotors  # the climb saturates every rotor, once
    assert not any("change" in x and "times" in x for x in texts)  # events, not counters
    assert len(texts) == len(flight_events(af, traj))
    assert np.all(np.diff(t) >= 0)


def test_blueprint_opens_on_3d_beside_time_series(recorded):
    path, _ = recorded
    views = blueprint_views(path)
    classes = {v["class"] for v in views}
    assert {"3D", "TimeSeries", "TextLog", "TextDocument"} <= classes
    origins_3d = {v["origin"].strip("/") for v in views if v["class"] == "3D"}
    assert origins_3d == {E.WORLD, E.VEHICLE}  # the flight in the world, the vehicle in its body frame
    series = {v["origin"].strip("/") for v in views if v["class"] == "TimeSeries"}
    assert {E.POSITION, E.EULER, E.ROTOR_SPEED, E.CROSSCHECK, E.POWER} <= series


def test_rerun_rrd_verify_accepts_it(recorded, tmp_path):
    path, _ = recorded
    res = rerun_cli("rrd", "verify", str(path), tmp=tmp_path)
    assert res.returncode == 0, res.stderr


def test_same_run_same_data(flight, tmp_path):
    af, traj, _ = flight
    a = write_recording(tmp_path / "a.rrd", af, traj, run_info=RUN_INFO)
    b = write_recording(tmp_path / "b.rrd", af, traj, run_info=RUN_INFO)
    res = rerun_cli("rrd", "compare", str(a), str(b), tmp=tmp_path)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]


def test_interrupt_leaves_no_partial_file(flight, tmp_path, monkeypatch):
    af, traj, _ = flight
    target = tmp_path / "x4.rrd"
    target.write_bytes(b"previous recording")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("mjrotor.recording.writer.send_plots", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_recording(target, af, traj, run_info=RUN_INFO)
    assert target.read_bytes() == b"previous recording"  # the old file is untouched
    assert [p.name for p in tmp_path.iterdir()] == ["x4.rrd"]  # and no .part file is left


def test_quaternion_order_conversion():
    q = np.array([[0.5, 0.1, 0.2, 0.3], [1.0, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(quat_wxyz_to_xyzw(q), [[0.1, 0.2, 0.3, 0.5], [0.0, 0.0, 0.0, 1.0]])
    with pytest.raises(ValueError):
        quat_wxyz_to_xyzw(np.zeros((2, 3)))


def test_target_path_and_controller_document(flight, tmp_path):
    """Closed-loop extras: the target position series and path, the controller's description."""
    af, traj, _ = flight
    target = traj.position + np.array([0.1, -0.2, 0.3])
    path = write_recording(
        tmp_path / "t.rrd", af, traj, target_position=target, controller_text="gains pos 1/2", run_info=RUN_INFO
    )
    rec = read_recording(path)
    np.testing.assert_array_equal(rec.scalars(E.POSITION_TARGET)[1], target)
    dots = np.array(rec.static["/" + E.TARGET_PATH]["Points3D:positions"])  # the whole plan, dotted
    assert len(dots) > 100
    np.testing.assert_allclose(dots[0], target[0], atol=1e-6)
    np.testing.assert_allclose(dots[-1], target[-1], atol=1e-6)
    gaps = np.linalg.norm(np.diff(dots, axis=0), axis=1)
    # evenly spaced along the path (a chord across a turn is shorter than the arc it cuts)
    assert np.all(gaps <= 1.02 * np.median(gaps)) and np.percentile(gaps, 5) > 0.98 * np.median(gaps)
    # the target marker moves with time: where the reference is now
    t, now = rec.column(E.TARGET, "Points3D:positions")
    idx = path_samples(traj.n_samples)
    np.testing.assert_allclose(t, traj.time[idx], atol=1e-9)
    np.testing.assert_allclose(np.array([p[0] for p in now]), target[idx], atol=1e-6)
    assert rec.static["/" + E.DOC_CONTROLLER]["TextDocument:text"] == ["gains pos 1/2"]
    assert {"name": "controller", "class": "TextDocument", "origin": E.DOC_CONTROLLER} in blueprint_views(path)
    with pytest.raises(ValueError, match="target position"):
        write_recording(tmp_path / "bad.rrd", af, traj, target_position=target[:-1])
    assert not (tmp_path / "bad.rrd").exists()


def test_flown_path_grows_with_time(recorded, flight):
    """The path is one segment per row, ending at the time it is logged at, and the 3D view shows
    it from the start up to the time cursor: scrubbing back never shows the future."""
    path, rec = recorded
    _, traj, _ = flight
    idx = path_samples(traj.n_samples)
    t, strips = rec.column(E.PATH, "LineStrips3D:strips")
    segments = np.array([row[0] for row in strips])  # (S, 2, 3)
    assert segments.shape == (len(idx) - 1, 2, 3)
    np.testing.assert_allclose(t, traj.time[idx[1:]], atol=1e-9)
    np.testing.assert_allclose(segments[:, 0], traj.position[idx[:-1]], atol=1e-5)
    np.testing.assert_allclose(segments[:, 1], traj.position[idx[1:]], atol=1e-5)
    assert "LineStrips3D:strips" not in rec.static.get("/" + E.PATH, {})  # nothing drawn from t = 0 on
    overrides = [c for p, c in blueprint_components(path) if p.endswith("/overrides/" + E.PATH + "/visualizers")]
    # in the 3D view and in the view that follows the vehicle
    growing = {"VisibleTimeRanges:ranges": [{"timeline": E.TIMELINE, "range": {"start": None, "end": 0}}]}
    assert overrides == [growing] * 2


def test_path_samples_thin_evenly_and_keep_the_ends():
    assert path_samples(1).tolist() == [0] and path_samples(2).tolist() == [0, 1]
    idx = path_samples(14001, 1500)
    assert idx[0] == 0 and idx[-1] == 14000 and len(idx) - 1 <= 1500 and len(set(np.diff(idx[:-1]))) == 1
    assert path_samples(10, 1500).tolist() == list(range(10))


def test_plot_layout_in_the_blueprint(recorded):
    """Every plot has its y range; legends sit in a corner, or are off (rotor speeds: many series)."""
    path, _ = recorded
    views = {v["name"]: v for v in blueprint_views(path)}
    rotor_name = next(n for n in views if n.startswith("rotor speeds"))
    assert "thick actual, thin commanded, grey ω_max" in rotor_name  # no legend: the name is the key
    comps = dict(blueprint_components(path))
    ranges = [c["ScalarAxis:range"][0] for c in comps.values() if "ScalarAxis:range" in c]
    assert len(ranges) == sum(v["class"] == "TimeSeries" for v in views.values())
    assert all(lo < hi for lo, hi in ranges)
    legends = [c for c in comps.values() if "PlotLegend:visible" in c]
    assert any(c["PlotLegend:visible"] == [False] for c in legends)
    assert any(c["PlotLegend:visible"] == [True] and c.get("PlotLegend:corner") for c in legends)


def test_wind_series_and_arrow(flight, tmp_path):
    """A trajectory with a non-zero wind (E-frame, m/s) gets a wind plot and an arrow at the vehicle."""
    af, traj, _ = flight
    windy = copy.copy(traj)
    windy.wind = np.column_stack([2.0 + np.sin(traj.time), np.ones(traj.n_samples), np.zeros(traj.n_samples)])
    path = write_recording(tmp_path / "wind.rrd", af, windy, run_info=RUN_INFO)
    rec = read_recording(path)
    np.testing.assert_array_equal(rec.scalars(E.WIND)[1], windy.wind)
    t, vectors = rec.column(E.WIND_ARROW, "Arrows3D:vectors")
    _, origins = rec.column(E.WIND_ARROW, "Arrows3D:origins")
    idx = path_samples(traj.n_samples)
    vectors = np.array([v[0] for v in vectors])
    np.testing.assert_allclose(np.array([o[0] for o in origins]), traj.position[idx], atol=1e-5)
    direction = windy.wind[idx] / np.linalg.norm(windy.wind[idx], axis=1, keepdims=True)
    np.testing.assert_allclose(vectors / np.linalg.norm(vectors, axis=1, keepdims=True), direction, atol=1e-6)
    assert "wind (E)" in {v["name"].split(":")[0] for v in blueprint_views(path)}
    texts = [x[0] for x in rec.column(E.EVENTS, "TextLog:text")[1]]
    assert any(x.startswith("strongest wind: 3.") for x in texts)
    calm = read_recording(write_recording(tmp_path / "calm.rrd", af, traj, run_info=RUN_INFO))
    assert E.WIND not in {e.strip("/") for e in calm.entities} and E.WIND_ARROW not in calm.entities
