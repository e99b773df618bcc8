"""What a sweep reports: :class:`SweepReport`, and the text a person reads at the end of it
(also written to ``summary.txt``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pyarrow as pa

from .._version import __version__
from ..model.paper import MODELS
from .points import RunPoint
from .spec import SweepSpec
from .tables import format_pivot, pivot, rows_of
from .worker import STATUS_OK


@dataclass
class SweepReport:
    spec: SweepSpec
    out: Path
    points: list[RunPoint]
    skipped: int  # done before this invocation
    ran: int = 0
    failed_now: int = 0
    wall_s: float = 0.0
    executor: str = ""
    table: pa.Table | None = None
    interrupted: bool = False
    plot: Path | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def n_failed(self) -> int:
        if self.table is None or "status" not in self.table.column_names:
            return 0
        return sum(1 for s in self.table["status"].to_pylist() if s != STATUS_OK)

    @property
    def complete(self) -> bool:
        return self.table is not None and self.table.num_rows == len(self.points)


MAX_FAILED_LISTED = 10
# pivots shown when their column is in the table: (title, column, scenario or None, digits)
PIVOTS = (
    ("hover autonomy, min (analysis.autonomy_min)", "analysis.autonomy_min", None, 2),
    ("thrust-to-weight (analysis.thrust_to_weight)", "analysis.thrust_to_weight", None, 2),
    (
        "simulated climb height after the max-thrust climb, m (metric.climb_height_m)",
        "metric.climb_height_m",
        "climb_max",
        3,
    ),
)


def summary_text(report: SweepReport) -> str:
    table = report.table
    n = len(report.points)
    rows = rows_of(table) if table is not None else []
    failed = [r for r in rows if r.get("status") != STATUS_OK]
    lines = [
        f"sweep {report.spec.name}: {n} runs in the grid, {len(rows)} in the table "
        f"({len(rows) - len(failed)} ok, {len(failed)} failed)",
        f"model: {MODELS[report.spec.model]} [model: {report.spec.model}]; mjrotor {__version__}"
        + ("; airframes that cannot hover flown anyway (allow_infeasible)" if report.spec.allow_infeasible else ""),
    ]
    rate = report.ran / report.wall_s if report.wall_s > 0 and report.ran else 0.0
    lines.append(
        f"this invocation: ran {report.ran} ({report.failed_now} failed), {report.skipped} already done, "
        f"{report.wall_s:.1f} s, {rate:.2f} runs/s on {report.executor}"
    )
    if report.interrupted:
        lines.append(f"interrupted: {n - len(rows)} runs left; run the same command again to resume")
    lines.append(f"results: {report.out / 'results.parquet'}, {report.out / 'results.csv'}")
    if report.plot is not None:
        lines.append(f"plot: {report.plot}")
    lines.extend(report.notes)
    for title, column, scenario, digits in PIVOTS:
        p = pivot(rows, column, scenario)
        if p is not None:
            lines += ["", title + ":", format_pivot(p, digits)]
    if failed:
        lines += ["", f"failed runs ({len(failed)}):"]
        for r in failed[:MAX_FAILED_LISTED]:
            what = " ".join(str(r.get(k)) for k in ("airframe", "propeller", "scenario") if r.get(k) is not None)
            lines.append(f"  {r['run_id']} {what}: {r.get('error')}")
        if len(failed) > MAX_FAILED_LISTED:
            lines.append(f"  ... and {len(failed) - MAX_FAILED_LISTED} more (status = failed in the table)")
    return "\n".join(lines)
