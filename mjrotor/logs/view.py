"""The Rerun recording of a replay: the logged flight and the simulated one side by side.

* 3D (world frame, z up): the logged path (grey, growing up to the time cursor) and the logged
  vehicle's pose; at each restart, the rollout that starts there, the model's (blue) and the
  nominal model's (orange), each drawn for its whole horizon;
* time series: the specific-force residual against the IMU (x, y, z; model and nominal), the
  angular-acceleration residual (per-rotor logs), and each restart's rollout position (and
  attitude) error at every horizon, stamped at the restart;
* the log's own events (arming, mode changes, messages) and the replay's summary.

Written atomically (a temporary file renamed into place).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..recording.blocks import row_blocks, send_scalars
from ..recording.entities import TIMELINE
from ..recording.scene import ui_radius
from ..util.atomic import atomic_path
from ..util.rotations import rotation_angle_between
from .replay import ReplayResult, horizon_key
from .resample import interpolate, interpolate_quaternions

APP_ID = "mjrotor-replay"
LOGGED_PATH, LOGGED_VEHICLE = "world/logged/path", "world/logged/vehicle"
ROLLOUT = {"model": "world/model/rollout", "nominal": "world/nominal/rollout"}
COLORS = {"logged": (120, 120, 120), "model": (40, 110, 230), "nominal": (240, 140, 20)}
SPECIFIC_FORCE, ANGULAR, POSITION_ERR, ATTITUDE_ERR = (
    "timeseries/specific_force_residual", "timeseries/angular_acceleration_residual",
    "timeseries/rollout_position_error", "timeseries/rollout_attitude_error",
)
EVENTS, SUMMARY = "events", "docs/summary"


def _series_style(rec: rr.RecordingStream, entity: str, name: str, color: tuple[int, int, int]) -> None:
    rec.log(entity, rr.SeriesLines(colors=[color], names=[name], widths=[1.5]), static=True)


def write_replay_recording(path: str | Path, result: ReplayResult, summary: str) -> Path:
    """Write the recording of ``result`` to ``path`` (an ``.rrd``)."""
    path = Path(path)
    log = result.log
    assert log.position is not None
    blueprint = rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Spatial3DView(origin="world", name="logged (grey) vs model (blue) and nominal (orange)"),
                         rrb.TextLogView(origin=EVENTS, name="events"), row_shares=[3, 1]),
            rrb.Vertical(
                rrb.TimeSeriesView(origin=SPECIFIC_FORCE, name="specific force residual vs the IMU (m/s^2)"),
                rrb.TimeSeriesView(origin=POSITION_ERR, name="rollout position error at each horizon (m)"),
                *([rrb.TimeSeriesView(origin=ATTITUDE_ERR, name="rollout attitude error (deg)")]
                  if result.model.rollouts.quaternion is not None else []),
                rrb.TextDocumentView(origin=SUMMARY, name="summary"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )
    with atomic_path(path) as tmp:
        rec = rr.RecordingStream(APP_ID, send_properties=False)
        try:
            rec.set_log_time_enabled(False)
            rec.save(tmp, default_blueprint=blueprint)
            rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            rec.log(SUMMARY, rr.TextDocument("```\n" + summary + "\n```\n", media_type=rr.MediaType.MARKDOWN),
                    static=True)
            _log_paths(rec, result)
            _log_residuals(rec, result)
            _log_errors(rec, result)
            _log_events(rec, result)
            rec.flush(timeout_sec=300.0)
        finally:
            rec.disconnect()
    return path


def _log_paths(rec: rr.RecordingStream, result: ReplayResult) -> None:
    log = result.log
    assert log.position is not None
    t, p = log.time, log.position
    rec.log(LOGGED_PATH, rr.LineStrips3D.from_fields(colors=[COLORS["logged"]], radii=[ui_radius(1.0)]),
            static=True)
    segments = np.stack([p[:-1], p[1:]], axis=1)
    for rows in row_blocks(len(segments)):
        rec.send_columns(LOGGED_PATH, indexes=[rr.TimeColumn(TIMELINE, duration=t[1:][rows])],
                         columns=rr.LineStrips3D.columns(strips=segments[rows]))
    rec.log(LOGGED_VEHICLE, rr.Points3D([[0.0, 0.0, 0.0]], colors=[COLORS["logged"]],
                                        radii=[ui_radius(6.0)]), static=True)
    q = log.quaternion if log.quaternion is not None else np.tile([1.0, 0.0, 0.0, 0.0], (len(t), 1))
    for rows in row_blocks(len(t)):
        rec.send_columns(LOGGED_VEHICLE, indexes=[rr.TimeColumn(TIMELINE, duration=t[rows])],
                         columns=rr.Transform3D.columns(translation=p[rows], quaternion=q[rows][:, [1, 2, 3, 0]]))
    for which, model in (("model", result.model), ("nominal", result.nominal)):
        r = model.rollouts
        rec.log(ROLLOUT[which], rr.LineStrips3D.from_fields(colors=[COLORS[which]], radii=[ui_radius(1.5)]),
                static=True)
        for rows in row_blocks(len(r.start)):
            rec.send_columns(ROLLOUT[which], indexes=[rr.TimeColumn(TIMELINE, duration=r.start[rows])],
                             columns=rr.LineStrips3D.columns(strips=r.position[rows]))


def _log_residuals(rec: rr.RecordingStream, result: ReplayResult) -> None:
    log = result.log
    if log.accel is None:
        return
    for which, model in (("model", result.model), ("nominal", result.nominal)):
        if model.prediction is None:
            continue
        e = model.prediction.specific_force - log.accel
        for i, axis in enumerate("xyz"):
            entity = f"{SPECIFIC_FORCE}/{which}/{axis}"
            _series_style(rec, entity, f"{which} {axis}", COLORS[which])
            send_scalars(rec, entity, log.time, e[:, i])
        if model.prediction.angular_acceleration is not None and result.measured_alpha is not None:
            entity = f"{ANGULAR}/{which}"
            _series_style(rec, entity, which, COLORS[which])
            err = np.linalg.norm(model.prediction.angular_acceleration - result.measured_alpha, axis=1)
            send_scalars(rec, entity, log.time, err)


def _log_errors(rec: rr.RecordingStream, result: ReplayResult) -> None:
    log = result.log
    assert log.position is not None
    for which, model in (("model", result.model), ("nominal", result.nominal)):
        r = model.rollouts
        for h in result.horizons:
            k = r.at(h)
            ok = r.valid[:, k]
            if not ok.any():
                continue
            start = r.start[ok]
            logged = interpolate(log.time, log.position, start + h)
            err = np.linalg.norm(r.position[ok, k] - logged, axis=1)
            entity = f"{POSITION_ERR}/{which}/{horizon_key(h)}"
            _series_style(rec, entity, f"{which} after {h:g} s", COLORS[which])
            send_scalars(rec, entity, start, err)
            if r.quaternion is not None and log.quaternion is not None:
                q = interpolate_quaternions(log.time, log.quaternion, start + h)
                ang = np.degrees(rotation_angle_between(r.quaternion[ok, k], q))
                entity = f"{ATTITUDE_ERR}/{which}/{horizon_key(h)}"
                _series_style(rec, entity, f"{which} after {h:g} s", COLORS[which])
                send_scalars(rec, entity, start, ang)


def _log_events(rec: rr.RecordingStream, result: ReplayResult) -> None:
    events = result.log.events
    if not events:
        return
    rec.send_columns(
        EVENTS,
        indexes=[rr.TimeColumn(TIMELINE, duration=np.array([e.time for e in events]))],
        columns=rr.TextLog.columns(text=[e.text for e in events], level=[e.level.upper() for e in events]),
    )
