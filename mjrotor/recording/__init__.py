"""Rerun recordings of flights (``.rrd``): the 3D scene, time series, events, documents, blueprint.

    from mjrotor.recording import record_flight, write_recording
    record_flight("runs/h6_mission.rrd", mjrotor.fly(af, "mission"))          # a flown scenario
    write_recording("runs/h6_demo.rrd", airframe, trajectory, analytic=analytic_trajectory)  # any trajectory

Entity paths are in :mod:`mjrotor.recording.entities`; one module per part of the recording
(scene, series, events, documents, blueprint) and :mod:`.writer` to put them in a file.
"""

from __future__ import annotations

from ..util.libwarnings import quiet_rerun_logs

quiet_rerun_logs()  # before anything imports rerun

from .entities import TIMELINE  # noqa: E402
from .events import Event, flight_events  # noqa: E402
from .flight import record_flight  # noqa: E402
from .writer import APP_ID, recording_id_for, write_recording  # noqa: E402

__all__ = ["APP_ID", "TIMELINE", "Event", "flight_events", "record_flight", "recording_id_for", "write_recording"]
