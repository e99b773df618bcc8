"""Run a sweep: expand and validate, skip the runs already done, execute, write, summarise.

Everything that can be wrong with the input (the sweep file, an airframe, a propeller, a field
path, an empty grid, a missing executor) is found before the first run starts.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

from ..util.atomic import atomic_write_text
from ..util.errors import InputError, OutputError
from ..util.jsonable import jsonable
from ..util.outdir import describe_os_error, writable_folder
from .environment import fingerprint
from .plan import DEFAULT_BATCH_SIZE, plan_tasks
from .points import RunPoint, run_id_for
from .report import SweepReport, summary_text
from .results import ResultStore
from .spec import SweepSpec, expand, load_sweep
from .worker import RECORD_MODES, STATUS_OK, Task, TaskResult

COMPACT_EVERY_S = 60.0  # rebuild results.parquet at most this often during a long sweep
EXECUTORS = ("local", "ray")
DEFAULT_OUT = "sweeps_out"  # the default output folder's parent (git-ignored)


def make_executor(kind: str, jobs: int | None, address: str | None):
    if kind == "local":
        if address:
            raise InputError("--address applies to the Ray executor (--executor ray)")
        from .local import LocalExecutor

        return LocalExecutor(jobs)
    if kind == "ray":
        from .ray_executor import RayExecutor

        return RayExecutor(jobs, address)
    raise InputError(f"unknown executor {kind!r}; expected one of {', '.join(EXECUTORS)}")


def run_sweep(
    spec_path: str | Path,
    out: str | Path | None = None,
    *,
    jobs: int | None = None,
    executor: str = "local",
    address: str | None = None,
    record: str = "none",
    retry_failed: bool = False,
    batch: bool = True,
    batch_size: int = DEFAULT_BATCH_SIZE,
    progress: bool = True,
    plot: bool = True,
) -> SweepReport:
    """Run (or resume) the sweep of ``spec_path`` into ``out``; see :mod:`mjrotor.sweep`."""
    if record not in RECORD_MODES:
        raise InputError(f"unknown --record {record!r}; expected one of {', '.join(RECORD_MODES)}")
    if batch_size < 1:
        raise InputError(f"--batch-size must be >= 1, got {batch_size}")
    from .local import default_jobs

    if jobs is not None and jobs < 1:
        raise InputError(f"--jobs must be >= 1, got {jobs}")
    jobs = jobs or default_jobs()
    runner = make_executor(executor, jobs, address)
    if hasattr(runner, "warm"):
        runner.warm()  # workers start while the grid is validated
    try:
        return _run(runner, spec_path, out, jobs, record, retry_failed, batch, batch_size, progress, plot)
    finally:
        if hasattr(runner, "close"):
            runner.close()


def _run(runner, spec_path, out, jobs, record, retry_failed, batch, batch_size, progress, plot) -> SweepReport:
    spec = load_sweep(spec_path)
    points = with_engine(expand(spec), batch)
    out = writable_folder(Path(out) if out is not None else Path(DEFAULT_OUT) / spec.name)
    try:
        return _run_in(runner, spec, points, out, jobs, record, retry_failed, batch, batch_size, progress, plot)
    except OSError as exc:  # the disk filled, the folder went away: what finished is in parts/
        raise OutputError(
            f"--out {out}: cannot write: {describe_os_error(exc)}; the runs that finished are kept "
            "(the same command resumes)"
        ) from None


def with_engine(points: list[RunPoint], batch: bool) -> list[RunPoint]:
    """The points as this invocation flies them. ``--no-batch`` flies a batchable point on its own,
    which changes its numbers in the last digits (up to ~1e-13), so it gets its own run id: a
    resume with the other flag flies it again rather than mixing the two in one table."""
    if batch:
        return points
    return [
        dataclasses.replace(p, run_id=run_id_for({"run_id": p.run_id, "engine": "single (--no-batch)"}))
        if p.backend != "single" and p.batch_key is not None
        else p
        for p in points
    ]


def _run_in(runner, spec, points, out, jobs, record, retry_failed, batch, batch_size, progress, plot) -> SweepReport:
    with ResultStore(out) as store:
        done = store.done(retry_failed)
        todo = [p for p in points if p.run_id not in done]
        report = SweepReport(spec, out, points, skipped=len(points) - len(todo), executor=runner.describe())
        _write_manifest(store, spec, points)
        tasks = plan_tasks(
            todo, jobs=jobs, batch=batch, batch_size=batch_size, record=record, fingerprint=fingerprint()
        )
        start = time.perf_counter()
        bar = _progress(len(todo), progress, spec.name)
        last_compact = [time.perf_counter()]

        def on_result(task: Task, result: TaskResult) -> None:
            store.write_part(result.rows, result.recordings)
            failed = sum(1 for r in result.rows if r.get("status") != STATUS_OK)
            report.ran += len(result.rows)
            report.failed_now += failed
            if bar is not None:
                bar.update(len(result.rows))
                if report.failed_now:
                    bar.set_postfix(failed=report.failed_now, refresh=False)
            if time.perf_counter() - last_compact[0] > COMPACT_EVERY_S:
                store.compact(points)
                last_compact[0] = time.perf_counter()

        try:
            runner.run(tasks, on_result)
        except KeyboardInterrupt:
            report.interrupted = True
        finally:
            if bar is not None:
                bar.close()
            report.wall_s = time.perf_counter() - start
            report.table = store.compact(points)
        if plot and report.table.num_rows:
            try:
                import matplotlib  # noqa: F401
            except ImportError:
                plot = False
                report.notes.append("no plot: matplotlib is not installed (pip install 'mjrotor[plot]')")
        if plot and report.table.num_rows:
            from .plot import plot_results

            try:
                report.plot = plot_results(report.table, out / "summary.png", title=spec.name)
            except Exception as exc:  # noqa: BLE001 - a plot problem must not lose the results
                report.notes.append(f"no plot: {type(exc).__name__}: {exc}")
        atomic_write_text(out / "summary.txt", summary_text(report) + "\n")
    return report


def _progress(total: int, enabled: bool, name: str):
    if not enabled or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc=name, file=sys.stderr, dynamic_ncols=True, smoothing=0.1)


def _write_manifest(store: ResultStore, spec: SweepSpec, points: list[RunPoint]) -> None:
    """sweep.json: the sweep's name, source, software fingerprint and every run's id and inputs."""
    import json

    doc = {
        "name": spec.name,
        "description": spec.description,
        "source": spec.source,
        "fingerprint": fingerprint(),
        "runs": [{"run_id": p.run_id, **p.inputs} for p in points],
    }
    atomic_write_text(store.out / "sweep.json", json.dumps(jsonable(doc), indent=1, allow_nan=False) + "\n")
