"""Write one flight to an ``.rrd`` file, atomically.

The recording reads a :class:`~mjrotor.types.trajectory.Trajectory` and the
:class:`~mjrotor.model.airframe.Airframe`; it never touches MuJoCo. The file is written to a temporary
file beside the target and renamed into place once Rerun has closed it, so an interrupt or a
failure leaves no partial ``.rrd`` under the final name. Wall-clock time is not logged and the
recording id is derived from the run parameters, so the same run gives the same data.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import threading
import uuid
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import rerun as rr

from ..model.airframe import Airframe
from ..types.trajectory import Trajectory
from ..util.atomic import atomic_path
from ..util.jsonable import jsonable
from . import entities as E
from .blueprint import make_blueprint
from .documents import log_documents
from .entities import EVENTS, TIMELINE
from .events import Event, flight_events, tracking_events, wind_events
from .onboard import camera_views, estimate_plots, has_camera, send_camera, sensor_plots
from .scene import arm_length, log_scene
from .series import flight_plots, send_plots
from .world import WorldRecording, collision_log_events, followed_vehicles, log_world_recording, other_path_entities

APP_ID = "mjrotor"
FLUSH_TIMEOUT_S = 300.0  # a write that has not finished by then has failed (never a hang)
DISCONNECT_TIMEOUT_S = 10.0  # closing a recording whose write failed
FULL_DISK_BYTES = 1024**2  # less free than this after a failed write: the disk is full
RECORDING_NAMESPACE = uuid.UUID("6a1c5e0e-5f4b-4c1e-9d2b-6d6a726f746f")  # fixed: ids are reproducible


def recording_id_for(run_info: dict) -> str:
    """A UUID derived from the run parameters: the same run always gets the same id."""
    text = json.dumps(jsonable(run_info), sort_keys=True, default=str, allow_nan=False)
    return str(uuid.uuid5(RECORDING_NAMESPACE, hashlib.sha256(text.encode()).hexdigest()))


def send_events(rec: rr.RecordingStream, events: Iterable[Event]) -> None:
    events = sorted(events, key=lambda e: e.time)
    if not events:
        return
    rec.send_columns(
        EVENTS,
        indexes=[rr.TimeColumn(TIMELINE, duration=np.array([e.time for e in events]))],
        columns=rr.TextLog.columns(text=[e.text for e in events], level=[e.level for e in events]),
    )


def write_recording(
    path: str | Path,
    airframe: Airframe,
    traj: Trajectory,
    *,
    analytic: Trajectory | None = None,
    electrical_power: np.ndarray | None = None,
    target_position: np.ndarray | None = None,
    controller_text: str | None = None,
    run_info: dict | None = None,
    summary_text: str | None = None,
    events: Iterable[Event] = (),
    recording_id: str | None = None,
    world: WorldRecording | None = None,
) -> Path:
    """Write the flight to ``path`` (an ``.rrd``) and return it.

    ``analytic`` is the analytic model's trajectory on the same commands (the cross-check
    error series come from it); ``electrical_power`` a (T,) series in W when known;
    ``target_position`` (T, 3) the position a controller was asked to follow and
    ``controller_text`` its description (closed-loop flights); ``events`` are added to those
    derived from the trajectory (e.g. :func:`.events.reference_events`, :func:`.events.failure_events`).
    A trajectory with a non-zero ``wind`` (T, 3) gets a wind series and an arrow at the vehicle.
    ``world`` adds a scene's geometry, the other vehicles of the world and the collisions
    (:mod:`.world`).
    """
    path = Path(path)
    if traj.n_samples == 0:
        raise ValueError("cannot record an empty trajectory")
    for what, arr, shape in (
        ("electrical power", electrical_power, (traj.n_samples,)),
        ("target position", target_position, (traj.n_samples, 3)),
    ):
        if arr is not None and np.shape(arr) != shape:
            raise ValueError(f"{what} has shape {np.shape(arr)}, expected {shape}")
    run_info = dict(run_info or {})
    rid = recording_id or recording_id_for(run_info)
    main, tabs = flight_plots(
        airframe, traj, analytic=analytic, electrical_power=electrical_power, target_position=target_position
    )
    tabs = [*tabs, *estimate_plots(traj), *sensor_plots(traj)]
    camera = has_camera(traj)
    lo, hi = traj.position.min(axis=0), traj.position.max(axis=0)
    extra = world.bounds() if world is not None else None
    if extra is not None:
        lo, hi = np.minimum(lo, extra[0]), np.maximum(hi, extra[1])
    blueprint = make_blueprint(
        main,
        tabs,
        arm=arm_length(airframe),
        controller=bool(controller_text),
        flight_bounds=(tuple(lo.tolist()), tuple(hi.tolist())),
        growing_paths=other_path_entities(world) if world is not None else (),
        camera_views=camera_views(traj) if camera else (),
        follow=[(E.VEHICLE, airframe.name, tuple(float(x) for x in traj.position[0])),
                *(followed_vehicles(world) if world is not None else [])],
    )
    with atomic_path(path) as tmp:
        rec = rr.RecordingStream(APP_ID, recording_id=rid, send_properties=False)
        try:
            rec.set_log_time_enabled(False)
            rec.save(tmp, default_blueprint=blueprint)
            log_documents(rec, airframe, run_info, summary_text, controller_text)
            log_scene(rec, airframe, traj, target_position)
            if world is not None:
                log_world_recording(rec, world)
                events = [*events, *collision_log_events(world.collisions)]
            send_plots(rec, traj.time, [*main, *tabs])
            if camera:
                send_camera(rec, traj, TIMELINE)
            derived = [*flight_events(airframe, traj), *wind_events(traj)]
            if target_position is not None:
                derived += tracking_events(traj, np.asarray(target_position, dtype=float))
            send_events(rec, [*derived, *events])
            rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            rec.disconnect()  # closes the file and writes its footer
        except RuntimeError as exc:  # Rerun's file-writer stopped (the disk filled) or is stuck (flush timed out)
            _close_or_abandon(rec)
            raise _write_failure(tmp, exc) from None
        except BaseException:
            _close_or_abandon(rec)  # also on an interrupt: the temporary file is closed, then removed
            raise
        _default_permissions(tmp)
    return path


_STUCK: list[threading.Thread] = []


def writer_stuck() -> bool:
    """True when a failed recording left Rerun's file-writer thread blocked (a full disk can): the
    process would then wait for it at exit, so a command ends with ``os._exit`` instead."""
    return any(t.is_alive() for t in _STUCK)


def _close_or_abandon(rec: rr.RecordingStream) -> None:
    """Disconnect ``rec``, waiting at most DISCONNECT_TIMEOUT_S (a blocked writer never returns)."""
    closer = threading.Thread(target=rec.disconnect, name="mjrotor-rrd-close", daemon=True)
    closer.start()
    closer.join(DISCONNECT_TIMEOUT_S)
    if closer.is_alive():
        _STUCK.append(closer)


def _write_failure(tmp: Path, exc: RuntimeError) -> OSError:
    """The OSError a failed Rerun write stands for (ENOSPC when the disk is full)."""
    try:
        free = shutil.disk_usage(tmp.parent).free
    except OSError:
        free = None
    if free is not None and free < FULL_DISK_BYTES:
        return OSError(errno.ENOSPC, f"{os.strerror(errno.ENOSPC)} (Rerun: {exc})", str(tmp.parent))
    return OSError(errno.EIO, f"Rerun could not write the recording ({exc})", str(tmp.parent))


def _default_permissions(path: Path) -> None:
    """Give the file the mode a plain ``open`` would (mkstemp makes it private, 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)
