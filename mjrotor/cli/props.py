"""``mjrotor props``: the propeller database and thrust-stand fitting (also ``python -m mjrotor.props``).

    mjrotor props list                       # the database, with provenance
    mjrotor props show 5030_2
    mjrotor props fit FILE.csv [--prop NAME] [--diameter-in D] [--json] [--plot PNG]

``fit`` fits b (eq. 13) and, where the file has torque, shaft power or C_P, d (eq. 14) by least
squares through the origin, one fit per propeller of a ``prop`` column. ``--prop`` selects one
propeller of such a file, or names the data of a file without one; a database name also supplies
the diameter for C_T/C_P files and prints the database's b, d beside the fit. Bad input prints
one line naming the file, line and column, and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..propulsion.database import INCH, load_database
from ..propulsion.fitting import Fit, fit_series
from ..propulsion.standdata import read_stand_csv
from ..util.atomic import atomic_path
from ..util.errors import InputError
from ..util.jsonable import jsonable
from .args import bounded_number
from .exits import EPILOG, EXIT_OK, run_command


def _parser(prog: str = "python -m mjrotor.props") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description="Propeller database and fitting.", epilog=EPILOG)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the propeller database")
    show = sub.add_parser("show", help="one propeller's entry with its provenance")
    show.add_argument("name")
    fit = sub.add_parser("fit", help="fit b and d to thrust-stand data (CSV)")
    fit.add_argument("file", help="CSV with rpm (or omega_rad_s) and thrust_n/thrust_gf (or ct) columns")
    fit.add_argument("--prop", help="propeller to fit (of a prop column), or the name of the data")
    fit.add_argument("--diameter-in", type=bounded_number("a propeller diameter (inches)", 0.1, 1000.0),
                     help="propeller diameter (in) for ct/cp columns and C_T, C_P")
    fit.add_argument("--rho", type=bounded_number("an air density (kg/m^3)", 0.01, 100.0), default=1.225,
                     help="air density, kg/m^3 (default 1.225)")
    fit.add_argument("--json", action="store_true", help="print a JSON list of fits")
    fit.add_argument("--plot", metavar="PNG", help="write thrust against omega with the fit")
    return parser


def _fit(args: argparse.Namespace) -> int:
    db = load_database()
    entry = None
    if args.prop is not None:
        try:
            entry = db.get(args.prop)
        except KeyError:
            entry = None
    diameter = args.diameter_in * INCH if args.diameter_in else (entry.diameter if entry is not None else None)
    series = read_stand_csv(args.file, prop=args.prop, diameter=diameter, air_density=args.rho)
    fits = [fit_series(s) for s in series]
    if args.plot:
        plot_fits(series, fits, args.plot)
    if args.json:
        print(json.dumps(jsonable([f.to_dict() for f in fits]), indent=2, allow_nan=False))
        return EXIT_OK
    for f in fits:
        print(f.describe())
        if entry is not None and f.prop == args.prop:
            line = f"  database {entry.name}: b {entry.b:.5e} (fit / database {f.b / entry.b:.4f})"
            if f.d is not None:
                line += f", d {entry.d:.5e} (fit / database {f.d / entry.d:.4f})"
            print(line)
    if args.plot:
        print(f"wrote {args.plot}")
    return EXIT_OK


def plot_fits(series: list, fits: list[Fit], path: str) -> None:
    """Thrust against omega for each series, with its fitted b w^2; PNG written atomically."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # an optional extra, not one of mjrotor's own modules
        raise InputError("--plot needs matplotlib: pip install 'mjrotor[plot]'") from None
    fig, ax = plt.subplots(figsize=(8, 5), dpi=110)
    for s, f in zip(series, fits, strict=True):
        (pts,) = ax.plot(s.omega, s.thrust, "o", ms=3, alpha=0.6, label=f"{f.prop} ({f.n_points} points)")
        w = np.linspace(0.0, float(s.omega.max()), 200)
        ax.plot(w, f.b * w**2, "-", color=pts.get_color(), label=f"b = {f.b:.4e} N s$^2$, R$^2$ {f.r2:.4f}")
    ax.set_xlabel("rotor speed $\\omega$ (rad/s)")
    ax.set_ylabel("thrust (N)")
    ax.set_title(f"Thrust-stand fit T = b $\\omega^2$ (eq. 13): {Path(series[0].source).name}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2 if len(fits) > 3 else 1)
    fig.tight_layout()
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png")
    except OSError as exc:
        raise InputError(f"{path}: cannot write the plot: {exc.strerror}") from None
    finally:
        plt.close(fig)


def main(argv: Sequence[str] | None = None, prog: str = "python -m mjrotor.props") -> int:
    """The props command; returns the exit status."""
    return run_command(_parser(prog), argv, _command)


def _command(args: argparse.Namespace) -> int:
    if args.command == "list":
        for p in load_database().propellers.values():
            print(p.describe())
        return EXIT_OK
    if args.command == "show":
        try:
            p = load_database().get(args.name)
        except KeyError as exc:
            raise InputError(exc.args[0]) from None
        print(p.describe())
        print(f"  stands in for: {p.stands_in_for}\n  method: {p.method}\n  citation: {p.citation}")
        if p.notes:
            print(f"  notes: {p.notes}")
        return EXIT_OK
    return _fit(args)


if __name__ == "__main__":
    sys.exit(main())
