"""Reading thrust-stand CSV files: columns by name, units converted to SI, every cell checked.

A file has a header row. Recognised columns (case-insensitive; other columns are ignored):

* rotor speed: ``rpm`` | ``omega`` / ``omega_rad_s`` / ``rad_s`` (rad/s)       - required
* thrust: ``thrust_n`` / ``thrust`` (N) | ``thrust_gf`` / ``thrust_g`` (gram-force) |
  ``thrust_kgf`` / ``thrust_kg``; or ``ct`` (static C_T) with a known diameter  - required
* optional: ``torque_nm`` / ``torque`` (N m), ``shaft_power_w`` / ``mech_power_w`` (W), ``cp``
  (static C_P), ``voltage_v`` / ``voltage`` (V), ``current_a`` / ``current`` (A),
  ``elec_power_w`` / ``electrical_power_w`` (W), ``prop`` / ``propeller`` (one fit per propeller).

Bad input raises :class:`~mjrotor.util.errors.InputError` naming the file, the line and the column.
An empty cell in an optional column leaves that quantity out for that row.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..util.errors import InputError
from ..util.safeio import FileRefused, read_regular_file
from .powertrain import GRAM_FORCE

TWO_PI = 2.0 * math.pi
SPEED_COLUMNS = {"rpm": TWO_PI / 60.0, "omega": 1.0, "omega_rad_s": 1.0, "rad_s": 1.0, "omega_rads": 1.0}
THRUST_COLUMNS = {
    "thrust_n": 1.0,
    "thrust": 1.0,
    "thrust_gf": GRAM_FORCE,
    "thrust_g": GRAM_FORCE,
    "thrust_kgf": 1000.0 * GRAM_FORCE,
    "thrust_kg": 1000.0 * GRAM_FORCE,
}
TORQUE_COLUMNS = {"torque_nm": 1.0, "torque_n_m": 1.0, "torque": 1.0}
SHAFT_POWER_COLUMNS = {"shaft_power_w": 1.0, "mech_power_w": 1.0, "mechanical_power_w": 1.0}
VOLTAGE_COLUMNS = {"voltage_v": 1.0, "voltage": 1.0}
CURRENT_COLUMNS = {"current_a": 1.0, "current": 1.0}
ELEC_POWER_COLUMNS = {"elec_power_w": 1.0, "electrical_power_w": 1.0}
CT_COLUMNS = {"ct": 1.0}
CP_COLUMNS = {"cp": 1.0}
PROP_COLUMNS = ("prop", "propeller")


@dataclass(frozen=True)
class StandSeries:
    """Thrust-stand points of one propeller, SI units; NaN where a row lacks an optional value."""

    prop: str
    source: str
    lines: np.ndarray  # 1-based file line of each point
    omega: np.ndarray  # rad/s
    thrust: np.ndarray  # N
    torque: np.ndarray | None = None  # N m
    shaft_power: np.ndarray | None = None  # W (from a shaft-power column, torque x omega, or C_P)
    shaft_power_from: str | None = None  # "torque" | "shaft power" | "C_P"
    elec_power: np.ndarray | None = None  # W (column, or voltage x current)
    diameter: float | None = None  # m, when known (C_T columns, or given)
    air_density: float = 1.225

    @property
    def n_points(self) -> int:
        return int(self.omega.size)


def _norm(name: str) -> str:
    return re.sub(r"[^0-9a-z.]+", "_", name.strip().lower()).strip("_")


def _find(header: list[str], table: dict[str, float]) -> tuple[int, str, float] | None:
    norm = [_norm(h) for h in header]
    for key, scale in table.items():
        if key in norm:
            i = norm.index(key)
            return i, header[i].strip(), scale
    return None


def _expected(table: dict[str, float] | tuple[str, ...]) -> str:
    return ", ".join(table)


class _Reader:
    def __init__(self, source: str, header: list[str], rows: list[tuple[int, list[str]]]) -> None:
        self.source = source
        self.header = header
        self.rows = rows

    def error(self, line: int | None, column: str | None, message: str, row: int | None = None) -> InputError:
        where = self.source + (f":{line}:" if line else ":")
        if row is not None:
            where += f" data row {row},"
        col = f" column {column!r}:" if column else ""
        return InputError(f"{where}{col} {message}")

    def column(self, found: tuple[int, str, float], *, required: bool, nonnegative: bool = False) -> np.ndarray:
        i, name, scale = found
        out = np.empty(len(self.rows))
        for k, (line, cells) in enumerate(self.rows):
            text = cells[i].strip()
            if not text:
                if required:
                    raise self.error(line, name, "empty cell; expected a number", k + 1)
                out[k] = np.nan
                continue
            try:
                value = float(text)
            except ValueError:
                raise self.error(line, name, f"{text!r} is not a number", k + 1) from None
            if not math.isfinite(value):
                raise self.error(line, name, f"{text!r} is not a finite number", k + 1)
            if nonnegative and value < 0:
                raise self.error(line, name, f"negative value {text} (expected a rotor speed >= 0)", k + 1)
            if nonnegative and value != 0 and not MIN_SPEED <= value * scale <= MAX_SPEED:
                raise self.error(line, name, f"rotor speed {text} is outside [{MIN_SPEED:g}, {MAX_SPEED:g}] rad/s "
                                 "(or 0)", k + 1)
            if abs(value) > MAX_VALUE:
                raise self.error(line, name, f"{text} is beyond +-{MAX_VALUE:g} (expected a measurement)", k + 1)
            out[k] = value * scale
        return out


MIN_SPEED, MAX_SPEED = 1e-2, 1e5  # rad/s a measured rotor speed lies in (0 allowed): 0.1 rpm to ~955,000 rpm
MAX_VALUE = 1e9  # any other measurement (N, N m, W, V, A)
MAX_CSV_BYTES = 16 * 1024 * 1024  # 16 MiB: a thrust-stand log of 100,000 rows is ~5 MB
MAX_CSV_ROWS = 200_000  # data rows; a stand sweep has hundreds to a few thousand


def _read_rows(path: Path) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """Header and data rows (with their lines); at most MAX_CSV_BYTES are read and MAX_CSV_ROWS
    rows accepted, so a huge file or a device is refused, not read whole."""
    try:
        raw = read_regular_file(path, MAX_CSV_BYTES)
    except FileRefused as exc:
        raise InputError(f"{path}: {exc.reason.replace('expected a regular file', 'expected a CSV file')}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text (UTF-8) CSV file") from None
    header: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []
    try:
        reader = csv.reader(io.StringIO(text, newline=""))
        for cells in reader:
            line = reader.line_num
            if not cells or all(not c.strip() for c in cells):
                continue
            if header is None:
                header = cells
                continue
            if len(cells) != len(header):
                raise InputError(f"{path}:{line}: expected {len(header)} fields as in the header, got {len(cells)}")
            if len(rows) >= MAX_CSV_ROWS:
                raise InputError(f"{path}:{line}: refused: more than {MAX_CSV_ROWS:,} data rows")
            rows.append((line, cells))
    except csv.Error as exc:
        raise InputError(f"{path}: not a valid CSV file ({exc})") from None
    if header is None:
        raise InputError(f"{path}: empty file; expected a header row and data rows")
    if not rows:
        raise InputError(f"{path}: no data rows after the header")
    return header, rows


def read_stand_csv(
    path: str | os.PathLike,
    *,
    prop: str | None = None,
    diameter: float | None = None,
    air_density: float = 1.225,
) -> list[StandSeries]:
    """Thrust-stand series of a CSV file, one per propeller (``prop`` column) or one in all.

    ``prop`` selects one propeller of a file with a ``prop`` column, or names the series of a
    file without one. ``diameter`` (m) turns ``ct``/``cp`` columns into thrust and power.
    """
    path = Path(path)
    source = str(path)
    header, rows = _read_rows(path)
    r = _Reader(source, header, rows)
    found_cols = ", ".join(h.strip() for h in header)
    speed_col = _find(header, SPEED_COLUMNS)
    if speed_col is None:
        want = _expected(SPEED_COLUMNS)
        raise r.error(None, None, f"no rotor-speed column; expected one of {want} (found: {found_cols})")
    thrust_col = _find(header, THRUST_COLUMNS)
    ct_col = _find(header, CT_COLUMNS)
    if thrust_col is None and (ct_col is None or diameter is None):
        hint = " (a ct column needs the diameter: --diameter-in, or --prop naming a database propeller)"
        want = _expected(THRUST_COLUMNS) + (hint if ct_col else "")
        raise r.error(None, None, f"no thrust column; expected one of {want} (found: {found_cols})")

    omega = r.column(speed_col, required=True, nonnegative=True)
    n = omega / TWO_PI  # rev/s
    if thrust_col is not None:
        thrust = r.column(thrust_col, required=True)
    else:
        assert ct_col is not None and diameter is not None
        thrust = r.column(ct_col, required=True) * air_density * n**2 * diameter**4  # T = C_T rho n^2 D^4
    torque = shaft = None
    shaft_from = None
    if (c := _find(header, TORQUE_COLUMNS)) is not None:
        torque = r.column(c, required=False)
        shaft, shaft_from = torque * omega, "torque"
    elif (c := _find(header, SHAFT_POWER_COLUMNS)) is not None:
        shaft, shaft_from = r.column(c, required=False), "shaft power"
    elif (c := _find(header, CP_COLUMNS)) is not None and diameter is not None:
        shaft, shaft_from = r.column(c, required=False) * air_density * n**3 * diameter**5, "C_P"  # P = C_P rho n^3 D^5
    elec = None
    if (c := _find(header, ELEC_POWER_COLUMNS)) is not None:
        elec = r.column(c, required=False)
    else:
        v, i = _find(header, VOLTAGE_COLUMNS), _find(header, CURRENT_COLUMNS)
        if v is not None and i is not None:
            elec = r.column(v, required=False) * r.column(i, required=False)

    norm = [_norm(h) for h in header]
    prop_idx = next((norm.index(p) for p in PROP_COLUMNS if p in norm), None)
    lines = np.array([line for line, _ in rows])
    if prop_idx is None:
        labels = np.array([prop or path.stem] * len(rows), dtype=object)
        names = [prop or path.stem]
    else:
        labels = np.array([cells[prop_idx].strip() for _, cells in rows], dtype=object)
        for (line, _), lab in zip(rows, labels, strict=True):
            if not lab:
                raise r.error(line, header[prop_idx].strip(), "empty propeller name")
        names = list(dict.fromkeys(labels))
        if prop is not None:
            if prop not in names:
                raise r.error(None, None, f"no rows for propeller {prop!r}; propellers in the file: {', '.join(names)}")
            names = [prop]
    out = []
    for name in names:
        sel = labels == name
        series = StandSeries(
            prop=str(name),
            source=source,
            lines=lines[sel],
            omega=omega[sel],
            thrust=thrust[sel],
            torque=None if torque is None else torque[sel],
            shaft_power=None if shaft is None else shaft[sel],
            shaft_power_from=shaft_from,
            elec_power=None if elec is None else elec[sel],
            diameter=diameter,
            air_density=air_density,
        )
        if np.count_nonzero(series.omega > 0) < 2:
            raise r.error(None, None, f"propeller {name!r}: needs at least 2 points with a non-zero speed to fit")
        out.append(series)
    return out
