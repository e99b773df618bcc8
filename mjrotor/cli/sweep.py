"""``mjrotor sweep SPEC.yaml [--jobs N] [--executor local|ray] ...`` (also ``python -m mjrotor.sweep``).

Exit status: 0 every run ok; 1 the sweep finished but some runs failed (they are in the table
with their messages); 2 bad input (one line on stderr, nothing run); 130 interrupted (what
finished is kept; the same command resumes).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from ..sweep.plan import DEFAULT_BATCH_SIZE
from ..sweep.worker import RECORD_MODES
from .exits import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, run_command

EPILOG = "Exit status: 0 every run ok, 1 some runs failed (see the table), 2 bad input, 130 interrupted."


def _parser(prog: str = "python -m mjrotor.sweep") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog,
        epilog=EPILOG,
        description="Run a grid of headless flights (airframes x propellers x batteries x fields x scenarios "
        "x seeds) into a Parquet table; rerunning the same command resumes.",
    )
    p.add_argument("spec", help="sweep file (YAML), e.g. scripts/sweeps/paper.yaml")
    p.add_argument("--jobs", "-j", type=int, default=None, help="parallel workers (default: every core)")
    p.add_argument("--executor", choices=("local", "ray"), default="local", help="process pool or a Ray cluster")
    p.add_argument("--address", default=None, help="Ray cluster address for ray.init (default: start a local one)")
    p.add_argument("--out", "-o", default=None, help="output folder (default: sweeps_out/<sweep name>)")
    p.add_argument("--record", choices=RECORD_MODES, default="none", help="write per-run .rrd recordings")
    p.add_argument("--retry-failed", action="store_true", help="run the failed runs of an earlier invocation again")
    p.add_argument("--no-batch", action="store_true", help="fly every point on its own (no mujoco.rollout/batch)")
    p.add_argument("--batch-size", type=int, default=DEFAULT_BATCH_SIZE, help="most points flown in one batch")
    p.add_argument("--no-plot", action="store_true", help="skip summary.png")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    p.add_argument("--dry-run", action="store_true", help="validate and list the runs, run nothing")
    return p


def main(argv: Sequence[str] | None = None, prog: str = "python -m mjrotor.sweep") -> int:
    """The sweep command; returns the exit status."""
    return run_command(_parser(prog), argv, _sweep)


def _sweep(args: argparse.Namespace) -> int:
    if args.dry_run:
        return _dry_run(args.spec)
    from ..sweep.driver import run_sweep
    from ..sweep.report import summary_text

    report = run_sweep(
        args.spec,
        args.out,
        jobs=args.jobs,
        executor=args.executor,
        address=args.address,
        record=args.record,
        retry_failed=args.retry_failed,
        batch=not args.no_batch,
        batch_size=args.batch_size,
        progress=not args.quiet,
        plot=not args.no_plot,
    )
    print(summary_text(report))
    if report.interrupted:
        return EXIT_INTERRUPTED
    return EXIT_FAILED if report.n_failed else EXIT_OK


def _dry_run(spec_path: str) -> int:
    from ..sweep.spec import expand, load_sweep

    spec = load_sweep(spec_path)
    points = expand(spec)
    for p in points:
        inputs = " ".join(f"{k}={v}" for k, v in p.inputs.items() if v is not None and not k.startswith("param."))
        print(f"{p.run_id}  {p.backend:<7}  {inputs}")
    print(f"{len(points)} runs in {len(spec.grids)} grid(s); nothing run (--dry-run)")
    return EXIT_OK
