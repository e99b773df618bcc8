"""``mjrotor identify LOG --airframe BASE -o FITTED.yaml``: fit what a flight log can tell.

    mjrotor identify flight.csv --airframe base.yaml -o fitted.yaml     # fit on the first 70 %, validate on the rest
    mjrotor identify flight.csv --airframe base.yaml -o fitted.yaml --validate other.csv --json
    mjrotor replay flight.csv --airframe fitted.yaml --start 63.7       # then the rollouts on the validation part

BASE needs no more than the mass, the layout and a nominal thrust coefficient; the written
airframe is BASE with the fitted values, its ``identified`` section naming the log and the base,
and a comment with the residuals and every value's standard error (mjrotor.logs.identify).
Exit status: 0 ok; 2 bad input (one line on stderr); 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from ..util.errors import InputError
from .args import bounded_number, positive_number
from .exits import EPILOG, EXIT_OK, run_command
from .replay import add_log_arguments, load_log_and_airframe


def build_parser(prog: str = "mjrotor identify") -> argparse.ArgumentParser:
    from ..logs.identify import DEFAULT_CUTOFF_HZ, DEFAULT_SPLIT

    p = argparse.ArgumentParser(prog=prog, description="Identify a vehicle from a flight log by least squares: the "
                                "thrust and drag-torque coefficients, rotor and body drag, the inertia's diagonal, "
                                "the motor constants, each with a standard error, and what the log cannot tell.",
                                epilog=EPILOG)
    p.add_argument("log", help="flight log: the neutral CSV (mjrotor schema flightlog) or a PX4 .ulg")
    p.add_argument("--airframe", required=True, metavar="BASE", help="the base airframe (shipped name or YAML path)")
    p.add_argument("-o", "--output", help="the fitted airframe YAML to write (default: print it after the summary)")
    p.add_argument("--validate", metavar="LOG", help="a second log to validate on (then all of LOG is fitted)")
    p.add_argument("--split", type=bounded_number("a fraction", 0.05, 0.95), default=DEFAULT_SPLIT, metavar="F",
                   help="fit on the first F of the log's time, validate on the rest (default: 0.7)")
    p.add_argument("--cutoff", type=positive_number, default=DEFAULT_CUTOFF_HZ, metavar="HZ",
                   help="the fit's zero-phase low-pass, Hz (vibration; default: 5)")
    p.add_argument("--max-delay", type=positive_number, metavar="S",
                   help="search the actuation's delay over +-S s (default: 5 log steps)")
    p.add_argument("--name", help="the fitted airframe's name (default: the output file's stem)")
    add_log_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the summary")
    return p


def main(argv: Sequence[str] | None = None, prog: str = "mjrotor identify") -> int:
    return run_command(build_parser(prog), argv, _identify, interrupted="interrupted; nothing was written")


def _base_ref(base: str, output: Path | None) -> str:
    """How the fitted file names its base: a shipped name as it is, a path relative to the output's folder."""
    p = Path(base)
    if p.suffix.lower() not in (".yaml", ".yml") and os.sep not in base:
        return base
    if output is None:
        return str(p)
    try:
        return os.path.relpath(p.resolve(), output.resolve().parent)
    except ValueError:
        return str(p.resolve())


def _identify(args: argparse.Namespace) -> int:
    from ..logs.identify import IdentifyOptions, format_identification, identify
    from ..logs.reading import read_log
    from ..util.atomic import atomic_write_text
    from ..util.jsonable import jsonable
    from ..util.outdir import writable_folder
    from ..util.progress import progress_bar

    output = Path(args.output) if args.output else None
    if output is not None:
        if output.suffix.lower() not in (".yaml", ".yml"):
            raise InputError(f"-o {output}: expected a file name ending in .yaml (the fitted airframe)")
        writable_folder(output.parent)
    log, base, _, notes = load_log_and_airframe(args)
    validate = read_log(args.validate, every=args.every) if args.validate else None
    options = IdentifyOptions(split=args.split, validate=validate, cutoff=args.cutoff, max_delay=args.max_delay,
                              actuation=args.actuation)
    name = args.name or (output.stem if output is not None else None)
    with progress_bar("delay search", unit="fit") as bar:
        result = identify(log, base, options, name=name, base_ref=_base_ref(args.airframe, output),
                          log_name=Path(args.log).name, progress=bar)
    result.notes[:0] = notes
    data = result.as_dict()
    if output is not None:
        atomic_write_text(output, result.yaml_text)
        data["output"] = str(output)
    if args.json:
        print(json.dumps(jsonable(data), allow_nan=False))
        return EXIT_OK
    print(format_identification(data))
    if output is not None:
        print(f"wrote {output}; replay it: mjrotor replay {args.log} --airframe {output}")
    else:
        print("\n" + result.yaml_text, end="")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
