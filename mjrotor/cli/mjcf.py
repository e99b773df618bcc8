"""``mjrotor mjcf``: write an airframe's MJCF (also ``python -m mjrotor.mjcf``).

    mjrotor mjcf h6 -o h6.xml          # then: python -m mujoco.viewer --mjcf=h6.xml
    mjrotor mjcf airframes/x4.yaml     # to stdout
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..model.airframe import load_airframe
from ..model.mjcf import compile_mjcf, to_mjcf
from ..util.atomic import atomic_write_text
from ..util.errors import InputError
from .exits import EPILOG, EXIT_OK, run_command


def build_parser(prog: str = "python -m mjrotor.mjcf") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description="Write an airframe's MJCF.", epilog=EPILOG)
    parser.add_argument("airframe", help="shipped airframe name (h6) or path to a YAML file")
    parser.add_argument("-o", "--output", help="output file (default: stdout)")
    parser.add_argument(
        "--ground",
        action="store_true",
        help="add a ground plane at z = 0, contacts on (the vehicle stands on its landing gear)",
    )
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "python -m mjrotor.mjcf") -> int:
    """The mjcf command; returns the exit status."""
    return run_command(build_parser(prog), argv, _write)


def _write(args: argparse.Namespace) -> int:
    airframe = load_airframe(args.airframe)
    text = to_mjcf(airframe, ground=True if args.ground else None)
    compile_mjcf(text, airframe)  # it must compile
    if not args.output:
        sys.stdout.write(text)
        return EXIT_OK
    try:
        atomic_write_text(args.output, text)
    except OSError as exc:
        raise InputError(f"cannot write {args.output}: {exc.strerror}") from None
    print(
        f"wrote {args.output} ({airframe.n_rotors} rotors); "
        f"view it with: python -m mujoco.viewer --mjcf={args.output}"
    )
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
