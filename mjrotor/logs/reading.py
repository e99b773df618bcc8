"""Open a flight log of any format mjrotor reads: a PX4 ULog (recognised by its first bytes) or
the neutral CSV; its frames checked (:func:`.checks.check_frames`)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..interop.parameter_files import ULOG_MAGIC
from ..model.airframe import Airframe
from ..types.telemetry import FlightLog
from ..util.errors import InputError
from .checks import check_frames
from .csvread import read_csv_log


def read_log(path: str | os.PathLike, *, every: int = 1, start: float | None = None,
             end: float | None = None) -> FlightLog:
    """The FlightLog of ``path``; ``every``, ``start`` and ``end`` keep a part of it (rows of a
    ULog are those of its IMU)."""
    source = str(path)
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror or exc}") from None
    if stat.S_ISDIR(mode):
        raise InputError(f"{source}: a directory; expected a flight log (.csv or a PX4 .ulg)")
    if not stat.S_ISREG(mode):  # a FIFO, a device: opening or reading it could block or never end
        raise InputError(f"{source}: not a regular file; expected a flight log (.csv or a PX4 .ulg)")
    try:
        with open(p, "rb") as fh:
            head = fh.read(len(ULOG_MAGIC))
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror or exc}") from None
    if head == ULOG_MAGIC:
        from .ulogread import read_ulog_log

        log = read_ulog_log(p)
        if start is not None or end is not None:
            log = log.between(start, end)
        if every > 1:
            log = log.rows(slice(None, None, every))
        if log.n_samples < 2:
            raise InputError(f"{source}: fewer than two samples within the time asked for (--start/--end)")
    elif p.suffix.lower() == ".ulg":
        raise InputError(f"{source}: not a ULog file (it does not start with the ULog header bytes)")
    else:
        log = read_csv_log(p, every=every, start=start, end=end)
    check_frames(log)
    return log


def airframe_for_log(log: FlightLog, airframe: Airframe) -> tuple[Airframe, str | None]:
    """``airframe`` with the rotor geometry of a PX4 log's CA_ROTOR* parameters (positions, axes,
    spins, b = CT / omega_max^2, d = |KM| b; mass, inertia, omega_max and the rest from
    ``airframe``: :func:`mjrotor.interop.px4.from_px4`), and a note saying so; unchanged (and
    None) for a log without them."""
    params = log.meta.get("px4_parameters")
    if params is None or "CA_ROTOR_COUNT" not in params.values:
        return airframe, None
    from ..interop.px4 import from_px4

    merged = from_px4(params, base=airframe, name=f"{airframe.name}_px4")
    note = (f"the rotor geometry is the log's (CA_ROTOR* parameters: {merged.n_rotors} rotors, b = CT / omega_max^2 "
            f"with omega_max {float(merged.omega_max[0]):g} rad/s from {airframe.name}); mass and inertia from "
            f"{airframe.name}")
    return merged, note
