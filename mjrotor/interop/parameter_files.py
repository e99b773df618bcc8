"""PX4 parameter sets: read a QGroundControl ``.params`` file or a ULog's initial parameters, write
a ``.params`` file or a PX4 airframe start-up file.

File formats only: what the ``CA_*`` parameters mean is :mod:`mjrotor.interop.px4`'s job.

QGroundControl parameter file (as QGroundControl's ``ParameterManager`` / ``ParameterFileTextIO``
writes it): ``#`` comment lines, the header ``# Vehicle-Id Component-Id Name Value Type``, then one
parameter a line with five tab-separated columns ``vehicle-id component-id NAME value type``, where
type is MAVLink's ``MAV_PARAM_TYPE`` (6 = int32, 9 = 32-bit float).

A ULog (PX4's log format) starts with the bytes ``ULog`` 01 12 35 and holds every parameter's value
at the start of logging; ``pyulog`` (the optional ``[px4]`` extra) reads it.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..util.errors import InputError
from ..util.safeio import FileRefused, check_regular_file, read_regular_file, read_regular_head
from .ulogfile import open_ulog

ULOG_MAGIC = b"ULog\x01\x12\x35"
MAX_PARAMETER_FILE_BYTES = 16 * 1024 * 1024  # a full PX4 dump is ~50 kB; refuse to slurp something huge
QGC_COLUMNS = "# Vehicle-Id Component-Id Name Value Type"
# MAVLink MAV_PARAM_TYPE
MAV_PARAM_TYPES = {
    1: "uint8", 2: "int8", 3: "uint16", 4: "int16", 5: "uint32", 6: "int32", 7: "uint64", 8: "int64",
    9: "real32", 10: "real64",
}  # fmt: skip
MAV_PARAM_TYPE_INT32, MAV_PARAM_TYPE_REAL32 = 6, 9
FLOAT_TYPES = frozenset({9, 10})
PARAM_NAME = re.compile(r"[A-Za-z0-9_]{1,16}\Z")  # MAVLink param ids are at most 16 characters


@dataclass(frozen=True)
class ParameterSet:
    """Parameter values by name, with where they came from (for messages and provenance comments)."""

    values: dict[str, float | int]
    source: str  # the file, or "<dict>"
    kind: str  # "QGroundControl parameter file", "ULog initial parameters", "mapping of parameters"
    lines: dict[str, int] = field(default_factory=dict)  # name -> 1-based line in a .params file
    info: dict[str, str] = field(default_factory=dict)  # e.g. PX4 version of a ULog

    def where(self, name: str | None = None) -> str:
        line = self.lines.get(name) if name else None
        return f"{self.source}:{line}" if line else self.source

    def error(self, name: str | None, message: str) -> InputError:
        """One line naming the file (and line), the parameter and what was expected."""
        return InputError(f"{self.where(name)}: {name + ': ' if name else ''}{message}")


def parameters_from_mapping(values: Mapping[str, Any], source: str = "<dict>") -> ParameterSet:
    """A ParameterSet from a mapping NAME -> number (ints and floats; bools and strings are refused)."""
    if not isinstance(values, Mapping):
        raise InputError(f"{source}: expected a mapping of PX4 parameter names to numbers, got {type(values).__name__}")
    out: dict[str, float | int] = {}
    for name, value in values.items():
        if not isinstance(name, str) or not PARAM_NAME.match(name):
            raise InputError(f"{source}: {name!r}: not a PX4 parameter name (letters, digits, _; at most 16)")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise InputError(f"{source}: {name}: expected a number, got {value!r}")
        number = int(value) if isinstance(value, (int, np.integer)) else float(value)
        if not math.isfinite(number):
            raise InputError(f"{source}: {name}: expected a finite number, got {value!r}")
        out[name] = number
    return ParameterSet(out, source, "mapping of parameters")


def read_parameters(path: str | os.PathLike) -> ParameterSet:
    """Read a QGroundControl ``.params`` file or a ULog (recognised by its first bytes)."""
    p = Path(path)
    source = str(path)
    try:
        check_regular_file(p)
    except FileRefused as exc:
        hint = "; expected a PX4 parameter file (.params) or a ULog (.ulg)" if "is a" in exc.reason else ""
        raise InputError(f"{source}: {exc.reason.removesuffix('; expected a regular file')}{hint}") from None
    head = read_regular_head(p, len(ULOG_MAGIC))
    if head == ULOG_MAGIC:
        return read_ulog_parameters(p)
    if p.suffix.lower() == ".ulg":
        raise InputError(f"{source}: not a ULog file (it does not start with the ULog header bytes)")
    raw = read_regular_file(p, MAX_PARAMETER_FILE_BYTES)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{source}: neither a text parameter file (.params) nor a ULog (.ulg)") from None
    return parse_qgc_parameters(text, source)


def parse_qgc_parameters(text: str, source: str = "<string>") -> ParameterSet:
    """Parse QGroundControl's ``vehicle-id component-id NAME value type`` lines (tabs; runs of
    spaces are accepted too, as some tools write them)."""
    values: dict[str, float | int] = {}
    lines: dict[str, int] = {}
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cols = raw.split("\t") if raw.count("\t") == 4 else line.split()
        cols = [c.strip() for c in cols]
        where = f"{source}:{lineno}"
        if len(cols) != 5:
            raise InputError(
                f"{where}: expected 5 tab-separated columns (vehicle-id component-id name value type), "
                f"got {len(cols)}: {line[:60]!r}"
            )
        vehicle, component, name, value_text, type_text = cols
        if not (vehicle.isdigit() and component.isdigit()):
            raise InputError(
                f"{where}: vehicle-id and component-id must be whole numbers, got {vehicle!r} {component!r}"
            )
        if not PARAM_NAME.match(name):
            raise InputError(f"{where}: {name!r} is not a parameter name (letters, digits, _; at most 16)")
        if not type_text.isdigit() or int(type_text) not in MAV_PARAM_TYPES:
            raise InputError(
                f"{where}: {name}: type {type_text!r} is not a MAV_PARAM_TYPE (1-10; 6 = int32, 9 = float)"
            )
        value = _parse_value(value_text, int(type_text), f"{where}: {name}")
        if name in values and values[name] != value:
            raise InputError(f"{where}: {name}: given again with another value (first on line {lines[name]})")
        values.setdefault(name, value)
        lines.setdefault(name, lineno)
    if not values:
        raise InputError(
            f"{source}: no parameter lines; expected QGroundControl's format, one parameter a line: "
            "vehicle-id<TAB>component-id<TAB>NAME<TAB>value<TAB>type"
        )
    return ParameterSet(values, source, "QGroundControl parameter file", lines)


def _parse_value(text: str, mav_type: int, where: str) -> float | int:
    try:
        number = float(text)
    except ValueError:
        raise InputError(f"{where}: value {text!r} is not a number") from None
    if not math.isfinite(number):
        raise InputError(f"{where}: value {text!r} is not a finite number")
    if mav_type in FLOAT_TYPES:
        return number
    if number != int(number):
        raise InputError(
            f"{where}: value {text!r} is not a whole number (type {mav_type} = {MAV_PARAM_TYPES[mav_type]})"
        )
    return int(number)


def read_ulog_parameters(path: str | os.PathLike) -> ParameterSet:
    """The initial parameters of a ULog (its definitions section only: the data is not read)."""
    source = str(path)
    ulog = open_ulog(path, header_only=True)
    values = {}
    for name, value in ulog.initial_parameters.items():
        if isinstance(value, (int, float)) and math.isfinite(value):
            values[str(name)] = value
    info = {}
    for key in ("sys_name", "ver_hw", "ver_sw", "ver_sw_release"):
        if key in ulog.msg_info_dict:
            info[key] = str(ulog.msg_info_dict[key])
    return ParameterSet(values, source, "ULog initial parameters", info=info)


# ---------------------------------------------------------------------------------------------
# writing


def display_path(source: str) -> str:
    """A file named relative to the current folder when it is inside it (comments stay short and
    free of the machine's absolute paths), else as given."""
    try:
        rel = os.path.relpath(source)
    except ValueError:  # another drive on Windows
        return source
    return source if rel.startswith("..") or not Path(source).exists() else rel


def format_value(value: float | int) -> str:
    """A parameter value as text: integers plainly; floats with the shortest digits that give the same
    double back, never in exponent notation (``param set`` and QGroundControl both read it)."""
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(int(value))
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"cannot write a non-finite parameter value {value!r}")
    if x == 0.0:
        return "0.0"
    return np.format_float_positional(x, unique=True, trim="0")


def qgc_parameter_file(
    parameters: Iterable[tuple[str, float | int]], comments: Iterable[str] = (), vehicle_id: int = 1
) -> str:
    """A QGroundControl parameter file: QGroundControl's header lines, ``comments`` as ``#`` lines,
    then ``vehicle-id component-id NAME value type`` rows (component 1, the autopilot)."""
    out = [f"# Onboard parameters for Vehicle {vehicle_id}", "#", "# Stack: PX4 Pro", "# Vehicle: Multi-Rotor"]
    out += [f"# {c}".rstrip() for c in comments]
    out += ["#", QGC_COLUMNS]
    for name, value in parameters:
        mav_type = MAV_PARAM_TYPE_INT32 if isinstance(value, int) else MAV_PARAM_TYPE_REAL32
        out.append("\t".join((str(vehicle_id), "1", name, format_value(value), str(mav_type))))
    return "\n".join(out) + "\n"


def px4_startup_file(
    parameters: Iterable[tuple[str, float | int]], *, name: str, airframe_type: str, comments: Iterable[str] = ()
) -> str:
    """A PX4 airframe start-up file (ROMFS/px4fmu_common/init.d/airframes/NNNN_name): shell,
    the multicopter defaults, then ``param set-default NAME value`` lines."""
    out = ["#!/bin/sh", "#", f"# @name {name}", "#", f"# @type {airframe_type}", "# @class Copter", "#"]
    out += [f"# {c}".rstrip() for c in comments]
    out += ["#", "", ". ${R}etc/init.d/rc.mc_defaults", ""]
    out += [f"param set-default {n} {format_value(v)}" for n, v in parameters]
    return "\n".join(out) + "\n"
