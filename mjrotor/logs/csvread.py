"""Read a neutral flight-log CSV (:mod:`.columns`) into a :class:`~mjrotor.types.telemetry.FlightLog`.

The file is read in blocks of :data:`BLOCK_BYTES` and only the rows kept (every ``every``-th data
row, within ``start``..``end``) are parsed, so memory is bounded by the rows kept and one block,
never by the file: a log that would keep more than ``MJROTOR_MAX_LOG_ROWS`` rows (default
:data:`MAX_ROWS`) is refused, with the numbers, before it is read when its size says so, else as
soon as it reaches the limit. Every problem is one line naming the file, the line, the column
and what was expected: an unknown or repeated column, a group not complete, a field that is not
a number, NaN or infinite values, time that does not increase, a quaternion that is not of unit
norm, a value out of its range. A file is data: its text is parsed as numbers and nothing else.
"""

from __future__ import annotations

import io
import os
import stat
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from ..types.telemetry import FlightLog
from ..util.envlimit import env_limit
from ..util.errors import InputError
from ..util.suggest import suggest
from ..util.yamlio import excerpt
from .columns import GROUP_OF, GROUPS, MAX_ROTOR_COLUMNS, ROTOR_COLUMN, rotor_columns

BLOCK_BYTES = 4 * 1024**2
MAX_LINE_BYTES = 64 * 1024  # a row (or the header) longer than this is not a flight log
MAX_ROWS = 2_000_000  # rows kept in memory (18 columns: ~290 MB); MJROTOR_MAX_LOG_ROWS raises it
QUATERNION_NORM_TOLERANCE = 1e-3  # |‖q‖ - 1| beyond this: not a unit quaternion (mixed frames, a scaled column)
COMMAND_TOLERANCE = 1e-9  # u slightly outside [0, 1] by rounding is accepted


@dataclass(frozen=True)
class Layout:
    """Where each series' columns sit in a row."""

    names: tuple[str, ...]
    series: dict[str, list[int]]  # FlightLog field -> column indices
    n_rotors: int | None


def parse_header(text: str, source: str, line: int) -> Layout:
    names = tuple(n.strip() for n in text.split(","))
    where = f"{source}:{line}"
    known = [c for g in GROUPS for c in g.columns] + ["omega_0", "u_0"]
    seen: dict[str, int] = {}
    for i, n in enumerate(names):
        if not n:
            raise InputError(f"{where}: column {i + 1} has no name; expected a header line of column names "
                             "(t, x, y, z, qw, ...)")
        if n in seen:
            raise InputError(f"{where}: column {excerpt(n)!r} appears twice (columns {seen[n] + 1} and {i + 1})")
        seen[n] = i
        m = ROTOR_COLUMN.match(n)
        if m is None and not any(n in g.columns for g in GROUPS):
            raise InputError(f"{where}: unknown column {excerpt(n)!r}{suggest(n, known)}; expected the neutral "
                             "flight-log columns (mjrotor schema flightlog)")
        if m is not None and int(m.group(2)) >= MAX_ROTOR_COLUMNS:
            raise InputError(f"{where}: column {n!r}: at most {MAX_ROTOR_COLUMNS} rotors (0 to "
                             f"{MAX_ROTOR_COLUMNS - 1})")
    if "t" not in seen:
        raise InputError(f"{where}: no column 't'; expected the time in s (the header's columns: "
                         f"{excerpt(', '.join(names), 120)})")
    series: dict[str, list[int]] = {}
    n_rotors: int | None = None
    for g in GROUPS:
        if g.prefix is None:
            have = [c for c in g.columns if c in seen]
            if have and len(have) != len(g.columns):
                missing = [c for c in g.columns if c not in seen]
                raise InputError(f"{where}: column(s) {', '.join(missing)} missing; {g.series} needs all of "
                                 f"{', '.join(g.columns)} ({g.meaning})")
            if have:
                series[g.series] = [seen[c] for c in g.columns]
            continue
        numbers = sorted(int(ROTOR_COLUMN.match(n).group(2)) for n in seen  # type: ignore[union-attr]
                         if ROTOR_COLUMN.match(n) and n.startswith(g.prefix))
        if not numbers:
            continue
        if numbers != list(range(len(numbers))):
            gap = next(i for i in range(len(numbers) + 1) if i not in numbers)
            raise InputError(f"{where}: column {g.prefix}{gap} missing; per-rotor columns are numbered from 0 "
                             f"without gaps ({g.prefix}0 .. {g.prefix}{numbers[-1]})")
        if n_rotors is not None and n_rotors != len(numbers):
            raise InputError(f"{where}: {len(numbers)} {g.prefix}i columns but {n_rotors} omega_i columns; "
                             "expected one of each per rotor")
        n_rotors = len(numbers)
        series[g.series] = [seen[c] for c in rotor_columns(g.prefix, n_rotors)]
    return Layout(names, series, n_rotors)


def _lines(stream: BinaryIO, source: str) -> Iterator[tuple[int, list[bytes]]]:
    """(number of the first line, the block's complete lines), block by block."""
    carry = b""
    line_no = 1
    while True:
        chunk = stream.read(BLOCK_BYTES)
        if not chunk:
            break
        if b"\0" in chunk:
            raise InputError(f"{source}: holds NUL bytes; expected a text file (comma-separated numbers)")
        data = carry + chunk
        parts = data.split(b"\n")
        carry = parts.pop()
        if len(carry) > MAX_LINE_BYTES:
            raise InputError(f"{source}:{line_no + len(parts)}: a line longer than {MAX_LINE_BYTES // 1024} KiB; "
                             "expected rows of comma-separated numbers")
        if parts:
            yield line_no, parts
            line_no += len(parts)
    if carry:
        yield line_no, [carry]


def _decode(raw: bytes, source: str, line: int) -> str:
    try:
        return raw.decode("utf-8").strip()
    except UnicodeDecodeError:
        raise InputError(f"{source}:{line}: not UTF-8 text; expected comma-separated numbers") from None


def _bad_row(text: str, layout: Layout, source: str, line: int) -> InputError | None:
    """The one-line error of a row that does not parse (None: it parses)."""
    fields = text.split(",")
    if len(fields) != len(layout.names):
        return InputError(f"{source}:{line}: {len(fields)} fields; the header has {len(layout.names)} columns")
    for name, value in zip(layout.names, fields, strict=True):
        try:
            float(value)
        except ValueError:
            return InputError(f"{source}:{line}: column {name!r}: expected a number, got {excerpt(value.strip())!r}")
    return None


def _parse(texts: list[str], numbers: list[int], layout: Layout, source: str) -> np.ndarray:
    width = len(layout.names)
    try:
        values = np.loadtxt(texts, delimiter=",", dtype=float, ndmin=2, comments=None)
    except ValueError:
        values = None
    if values is None or values.shape != (len(texts), width):
        for text, line in zip(texts, numbers, strict=True):
            err = _bad_row(text, layout, source, line)
            if err is not None:
                raise err
        raise InputError(f"{source}:{numbers[0]}: rows that do not parse as {width} numbers")  # pragma: no cover
    return values


def _check_values(values: np.ndarray, numbers: np.ndarray, layout: Layout, source: str) -> None:
    bad = ~np.isfinite(values)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise InputError(f"{source}:{numbers[r]}: column {layout.names[c]!r} is {float(values[r, c])!r}; expected a "
                         "finite number (a log may have gaps in time, not rows without values)")
    for name, cols in layout.series.items():
        g = GROUP_OF[name]
        block = values[:, cols]
        tol = COMMAND_TOLERANCE if name == "rotor_command" else 0.0
        if name == "quaternion":
            norm = np.linalg.norm(block, axis=1)
            off = np.abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE
            if off.any():
                r = int(np.argmax(off))
                raise InputError(f"{source}:{numbers[r]}: the quaternion (qw, qx, qy, qz) has norm {norm[r]:.6g}; "
                                 "expected a unit quaternion (w first, body FLU -> world): mixed frames or a "
                                 "scaled column")
            continue
        for limit, below in ((g.minimum, True), (g.maximum, False)):
            if limit is None:
                continue
            off = block < limit - tol if below else block > limit + tol
            if off.any():
                r, c = np.argwhere(off)[0]
                rng = f"{g.minimum:g} to {g.maximum:g}" if g.maximum is not None else f">= {g.minimum:g}"
                raise InputError(f"{source}:{numbers[r]}: column {layout.names[cols[c]]!r} is {block[r, c]:g}; "
                                 f"expected {rng} ({g.unit}, {g.meaning})")


def _no_comment(lines: list[bytes]) -> bool:
    """No line of ``lines`` is blank or a comment (checked on the joined bytes, at C speed)."""
    joined = b"\n".join(lines)
    return b"#" not in joined and b"\n\n" not in joined and bool(lines[0].strip()) and bool(lines[-1].strip()) \
        and b"\n\r\n" not in joined


def _open(path: str | os.PathLike) -> tuple[BinaryIO, int]:
    source = str(path)
    try:
        st = os.stat(source)
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise InputError(f"{source}: {kind}; expected a flight-log CSV file")
    try:
        return open(source, "rb"), st.st_size
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror or exc}") from None


def read_csv_log(
    path: str | os.PathLike | BinaryIO,
    *,
    every: int = 1,
    start: float | None = None,
    end: float | None = None,
    source: str | None = None,
) -> FlightLog:
    """The FlightLog of a neutral CSV: a path, or a binary stream (``source`` names it in errors).
    ``every``: keep every k-th data row; ``start``/``end``: keep the rows with start <= t <= end."""
    if not (isinstance(every, int) and every >= 1):
        raise InputError(f"every must be a whole number >= 1, got {every!r}")
    max_rows = env_limit("MJROTOR_MAX_LOG_ROWS", MAX_ROWS)
    if isinstance(path, (str, os.PathLike)):
        stream, size = _open(path)
        name = source or str(path)
    else:
        stream, size, name = path, -1, source or getattr(path, "name", "<stream>")
    with stream:
        return _read(stream, size, name, every, start, end, max_rows)


def _too_many(source: str, rows: float, max_rows: int, estimated: bool) -> InputError:
    what = f"about {rows:,.0f} rows to keep, more than the {max_rows:,}" if estimated else \
        f"more rows to keep than the {max_rows:,}"
    return InputError(f"{source}: {what} a log may hold in memory (MJROTOR_MAX_LOG_ROWS); read a part "
                      "(--start/--end) or every k-th row (--every K)")


def _read(stream: BinaryIO, size: int, source: str, every: int, start: float | None, end: float | None,
          max_rows: int) -> FlightLog:
    layout: Layout | None = None
    comments: list[str] = []
    blocks: list[np.ndarray] = []
    kept = 0
    data_rows = 0  # data rows seen (kept or skipped by `every`)
    last_t = -np.inf
    header_bytes = 0
    for first, raw_lines in _lines(stream, source):
        texts: list[str] = []
        numbers: list[int] = []
        k0 = 0
        while layout is None and k0 < len(raw_lines):  # comments and the header
            raw = raw_lines[k0]
            header_bytes += len(raw) + 1
            text = _decode(raw, source, first + k0)
            k0 += 1
            if not text or text.startswith("#"):
                if text.startswith("#") and len(comments) < 100:
                    comments.append(text[1:].strip())
                continue
            layout = parse_header(text, source, first + k0 - 1)
        body = raw_lines[k0:] if k0 else raw_lines
        if body and _no_comment(body):  # the common case, at C speed: a block of data rows only
            offset = (-data_rows) % every
            idx = range(offset, len(body), every)
            texts = [_decode(body[i], source, first + k0 + i) for i in idx]
            numbers = [first + k0 + i for i in idx]
            data_rows += len(body)
        else:
            for k, raw in enumerate(body):
                stripped = raw.strip()
                if not stripped or stripped.startswith(b"#"):
                    continue
                if data_rows % every == 0:
                    texts.append(_decode(raw, source, first + k0 + k))
                    numbers.append(first + k0 + k)
                data_rows += 1
        if layout is not None and size > 0 and not blocks and texts and start is None and end is None:
            block_bytes = sum(len(raw) + 1 for raw in raw_lines[-len(texts) * every:])
            per_row = max(1.0, block_bytes / max(1, min(len(raw_lines), len(texts) * every)))
            estimate = (size - header_bytes) / per_row / every
            if estimate > 1.2 * max_rows:
                raise _too_many(source, estimate, max_rows, True)
        if not texts:
            continue
        assert layout is not None
        values = _parse(texts, numbers, layout, source)
        lines_arr = np.asarray(numbers)
        _check_values(values, lines_arr, layout, source)
        t = values[:, layout.series.get("time", [layout.names.index("t")])[0]]
        steps = np.diff(np.concatenate([[last_t], t]))
        if np.any(steps <= 0):
            r = int(np.argmax(steps <= 0))
            before = last_t if r == 0 else t[r - 1]
            raise InputError(f"{source}:{numbers[r]}: t = {t[r]:.9g} s does not come after the row before's "
                             f"{before:.9g} s; expected strictly increasing time")
        last_t = float(t[-1])
        keep = np.ones(len(t), dtype=bool)
        if start is not None:
            keep &= t >= start
        if end is not None:
            keep &= t <= end
        if not keep.all():
            values = values[keep]
        if values.shape[0]:
            kept += values.shape[0]
            if kept > max_rows:
                raise _too_many(source, kept, max_rows, False)
            blocks.append(values)
        if end is not None and last_t > end:
            break
    if layout is None:
        raise InputError(f"{source}: no header line; expected a line of column names (t, x, y, z, qw, ...) and "
                         "rows of numbers")
    if not blocks:
        what = "no rows" if data_rows == 0 else "no rows within the time asked for (--start/--end)"
        raise InputError(f"{source}: {what}; expected at least two rows of numbers")
    table = blocks[0] if len(blocks) == 1 else np.concatenate(blocks)
    blocks.clear()
    if table.shape[0] < 2:
        raise InputError(f"{source}: one row; expected at least two rows of numbers")
    return _log_of(table, layout, source, comments, every)


def _log_of(table: np.ndarray, layout: Layout, source: str, comments: list[str], every: int) -> FlightLog:
    out: dict[str, np.ndarray | None] = {}
    t_col = layout.names.index("t")
    for name, cols in layout.series.items():
        if name == "time":
            continue
        block = np.ascontiguousarray(table[:, cols])
        out[name] = block[:, 0].copy() if len(cols) == 1 and GROUP_OF[name].prefix is None else block
    q = out.get("quaternion")
    if q is not None:
        out["quaternion"] = q / np.linalg.norm(q, axis=1, keepdims=True)
    meta = {"format": "csv", "columns": list(layout.names), "every": every}
    if comments:
        meta["comments"] = comments
    return FlightLog(time=np.ascontiguousarray(table[:, t_col]), source=source, meta=meta, **out)  # type: ignore[arg-type]


def read_csv_text(text: str, source: str = "<string>") -> FlightLog:
    """A FlightLog from CSV text (tests and small examples)."""
    return read_csv_log(io.BytesIO(text.encode("utf-8")), source=source)


def is_csv(path: str | os.PathLike) -> bool:
    return Path(path).suffix.lower() in (".csv", ".txt")
