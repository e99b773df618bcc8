"""The results of a sweep on disk: crash-safe parts, compaction to one table, CSV export.

Layout of ``--out DIR``::

    DIR/parts/part-*.parquet     one per finished task, each written to a temporary file and
                                 renamed into place (os.replace): complete or absent
    DIR/parts/unreadable/        parts found truncated, corrupted or foreign, set aside (once,
                                 with a warning); their runs are flown again
    DIR/recordings/RUN_ID.rrd    per-run recordings (--record), written the same way
    DIR/results.parquet          every run of the current sweep, one row each, in grid order
    DIR/results.csv              the same table as CSV
    DIR/.lock                    held while a sweep writes here (a second one is refused)

The parts are the truth: the runs already done are those with a row in some part, so a sweep
killed at any moment (SIGKILL included) resumes where it stopped. The table is rebuilt from
them (rows deduplicated by ``run_id``, limited to the current grid) and replaced atomically.
"""

from __future__ import annotations

import fcntl
import os
import sys
import uuid
from collections.abc import Iterable, Sequence
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pcsv
import pyarrow.parquet as pq

from ..util.atomic import atomic_path, clean_stale_temporaries
from ..util.errors import InputError
from .points import RunPoint

RESULTS = "results.parquet"
RESULTS_CSV = "results.csv"
PARTS = "parts"
UNREADABLE = "unreadable"  # parts/unreadable/: parts set aside (truncated, corrupted, foreign)
RECORDINGS = "recordings"
# column order of the table: run_id, inputs, then these groups, then anything else
GROUP_ORDER = ("analysis.", "metric.", "crosscheck.")
TAIL = ("status", "error", "sim_path", "sim_note", "recording", "recording_note")
TIMING_PREFIX = "time_"
# the inputs' order (field.* after battery, param.* after duration_s)
INPUT_ORDER = (
    "grid",
    "airframe",
    "layout",
    "n_rotors",
    "propeller",
    "propeller_bottom",
    "battery",
    "scenario",
    "duration_s",
    "seed",
    "integrator",
    "timestep_s",
)


class ResultStore:
    """Reads and writes one sweep's output folder; a context manager holding its lock."""

    def __init__(self, out: str | os.PathLike) -> None:
        self.out = Path(out)
        self.parts = self.out / PARTS
        self.recordings = self.out / RECORDINGS
        self._lock_fd: int | None = None

    def __enter__(self) -> ResultStore:
        self.parts.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.out / ".lock", os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(
                f"{self.out}: another sweep is writing to this folder; wait for it or use another --out"
            ) from None
        self._lock_fd = fd
        self._clean_temporaries()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._lock_fd is not None:
            fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            os.close(self._lock_fd)
            self._lock_fd = None

    def _clean_temporaries(self) -> None:
        """Remove the temporary files killed writers left (never a finished part, never a file that
        is not mjrotor's own temporary, never through a symbolic link: util.atomic.clean_stale_temporaries).
        The sweep's lock is held, so no other sweep writes here; a live writer's file stays locked."""
        for folder in (self.out, self.parts, self.recordings):
            clean_stale_temporaries(folder, stale_after_s=0.0)

    # -- parts --------------------------------------------------------------------------------
    def part_files(self) -> list[Path]:
        """Finished parts, oldest first (a rerun of a failed run supersedes the old row)."""
        if not self.parts.is_dir():
            return []
        return sorted(self.parts.glob("part-*.parquet"), key=lambda p: (p.stat().st_mtime_ns, p.name))

    def done(self, retry_failed: bool = False) -> set[str]:
        """run_ids that already have a row (with ``retry_failed``: only the successful ones)."""
        ids: set[str] = set()
        for part in self.part_files():
            table = self._read(part, columns=["run_id", "status"])
            if table is None:
                continue
            if retry_failed:
                table = table.filter(pc.equal(table["status"], "ok"))
            ids.update(table["run_id"].to_pylist())
        return ids

    def write_part(self, rows: Sequence[dict], recordings: dict[str, bytes] | None = None) -> Path:
        """Write one task's rows (and its recordings first, so a done run has its file)."""
        for run_id, data in (recordings or {}).items():
            _atomic_bytes(self.recordings / f"{run_id}.rrd", data)
        table = rows_to_table(rows)
        first = rows[0]["run_id"] if rows else "empty"
        target = self.parts / f"part-{first}-{len(rows)}-{uuid.uuid4().hex[:8]}.parquet"
        with atomic_path(target) as tmp:
            pq.write_table(table, tmp)
            _fsync(tmp)
        return target

    # -- the table ----------------------------------------------------------------------------
    def load_rows(self, run_ids: Iterable[str] | None = None) -> pa.Table | None:
        """Every row of every part (deduplicated by run_id, the newest kept), or None if none.
        With ``run_ids`` only those rows, and only the columns of the parts that have some (a
        part of another grid or another program adds no columns)."""
        wanted = None if run_ids is None else pa.array(list(run_ids), pa.string())
        tables = []
        for p in self.part_files():
            t = self._read(p)
            if t is not None and wanted is not None:
                t = t.filter(pc.is_in(t["run_id"], value_set=wanted))
            if t is not None and t.num_rows:
                tables.append(t)
        if not tables:
            return None
        table = _unify(tables)
        ids = table["run_id"].to_pylist()
        last = {rid: i for i, rid in enumerate(ids)}
        if len(last) != len(ids):
            table = table.take(pa.array(sorted(last.values()), pa.int64()))
        return table

    def compact(self, points: Sequence[RunPoint]) -> pa.Table:
        """Rebuild results.parquet and results.csv: the current grid's rows in grid order."""
        order = {p.run_id: p.index for p in points}
        table = self.load_rows(order)
        if table is None:
            table = pa.table({"run_id": pa.array([], pa.string())})
        table = table.filter(pc.is_in(table["run_id"], value_set=pa.array(list(order), pa.string())))
        index = pa.array([order[r] for r in table["run_id"].to_pylist()], pa.int64())
        table = table.append_column("__index", index).sort_by("__index").drop_columns(["__index"])
        table = table.select(column_order(table.column_names, points))
        with atomic_path(self.out / RESULTS) as tmp:
            pq.write_table(table, tmp)
            _fsync(tmp)
        with atomic_path(self.out / RESULTS_CSV) as tmp:
            pcsv.write_csv(table, tmp)
            _fsync(tmp)
        return table


    # -- parts that cannot be used --------------------------------------------------------------
    def _read(self, path: Path, columns: list[str] | None = None) -> pa.Table | None:
        """A part's table, or None when it is unreadable (truncated, corrupted) or not a result
        part (no string ``run_id`` and ``status`` columns): such a file is moved to
        ``parts/unreadable/`` with one warning, so its runs are flown again and the warning is
        not repeated by later invocations."""
        try:
            schema = pq.read_schema(path)
            for name in ("run_id", "status"):
                if schema.get_field_index(name) < 0 or schema.field(name).type != pa.string():
                    raise _Foreign(f"not a result part of a sweep (no text column {name!r})")
            return pq.read_table(path, columns=columns)
        except FileNotFoundError:  # set aside already (by this invocation)
            return None
        except (OSError, pa.ArrowException, _Foreign) as exc:
            self._set_aside(path, exc)
            return None

    def _set_aside(self, path: Path, exc: Exception) -> None:
        aside = self.parts / UNREADABLE
        aside.mkdir(exist_ok=True)
        os.replace(path, aside / path.name)
        reason = " ".join(str(exc).split())[:160]
        print(
            f"warning: result part {path} is unusable ({reason}); moved to {aside}/, its runs will be flown again",
            file=sys.stderr,
        )


class _Foreign(Exception):
    """A Parquet file in parts/ that is not one of a sweep's result parts."""


def rows_to_table(rows: Sequence[dict]) -> pa.Table:
    """A table from result rows that may lack some keys (missing -> null)."""
    names: list[str] = []
    seen: set[str] = set()
    for row in rows:
        for k in row:
            if k not in seen:
                seen.add(k)
                names.append(k)
    columns = {}
    for name in names:
        values = [row.get(name) for row in rows]
        kind = _type(values)
        if kind == pa.string():
            values = [None if v is None else str(v) for v in values]
        columns[name] = pa.array(values, type=kind)
    return pa.table(columns)


def _type(values: list) -> pa.DataType:
    """One Arrow type for a column's Python values: mixed numbers are floats, anything else text."""
    kinds = {type(v) for v in values if v is not None}
    if not kinds:
        return pa.null()
    if kinds == {bool}:
        return pa.bool_()
    if kinds == {int}:
        return pa.int64()
    if kinds <= {int, float}:
        return pa.float64()
    return pa.string()


def _unify(tables: list[pa.Table]) -> pa.Table:
    """Concatenate parts whose columns may differ: missing columns null, ints with floats as
    floats, a column that is text in one part and a number in another as text."""
    try:
        return pa.concat_tables(tables, promote_options="permissive")
    except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError):
        pass
    types: dict[str, set] = {}
    for t in tables:
        for field in t.schema:
            types.setdefault(field.name, set()).add(field.type)
    text = {n for n, ts in types.items() if pa.string() in ts and len(ts - {pa.string(), pa.null()}) > 0}
    fixed = []
    for t in tables:
        for n in text & set(t.column_names):
            i = t.column_names.index(n)
            t = t.set_column(i, n, pc.cast(t[n], pa.string()))
        fixed.append(t)
    return pa.concat_tables(fixed, promote_options="permissive")


def column_order(names: Iterable[str], points: Sequence[RunPoint]) -> list[str]:
    """run_id, the inputs in grid order, analysis/metric/cross-check groups (sorted), status and
    error, timings last: the same order whatever order the parts were written in."""
    names = list(names)
    present = set(names)
    seen: list[str] = []
    for p in points:
        for k in p.inputs:
            if k in present and k not in seen:
                seen.append(k)
    # keep each kind of input together (a later grid may add fields or parameters)
    rank = {k: i for i, k in enumerate(INPUT_ORDER)}

    def kind(name: str) -> int:
        for prefix, anchor in (("field.", "battery"), ("param.", "duration_s")):
            if name.startswith(prefix):
                return rank[anchor]
        return rank.get(name, len(rank))

    inputs = sorted(seen, key=lambda k: (kind(k), seen.index(k)))
    head = ["run_id"] if "run_id" in present else []
    used = set(head) | set(inputs)
    groups = []
    for prefix in GROUP_ORDER:
        group = sorted(n for n in names if n.startswith(prefix) and n not in used)
        groups.extend(group)
        used.update(group)
    tail = [n for n in TAIL if n in present and n not in used]
    used.update(tail)
    timings = sorted(n for n in names if n.startswith(TIMING_PREFIX) and n not in used)
    used.update(timings)
    rest = sorted(n for n in names if n not in used)
    return head + inputs + groups + rest + tail + timings


def _fsync(path: Path) -> None:
    with open(path, "rb") as fh:
        os.fsync(fh.fileno())


def _atomic_bytes(target: Path, data: bytes) -> None:
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())


def comparable(table: pa.Table) -> pa.Table:
    """The table without the timing columns (what equal runs must agree on bit for bit)."""
    return table.drop_columns([n for n in table.column_names if n.startswith(TIMING_PREFIX)])
