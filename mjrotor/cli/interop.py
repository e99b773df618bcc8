"""``mjrotor import px4`` and ``mjrotor export px4|ardupilot``: autopilot parameters in and out.

    mjrotor import px4 vehicle.params -o vehicle.yaml --omega-max 1100 --mass 1.5 --inertia 0.03 0.03 0.05
    mjrotor import px4 flight.ulg -o vehicle.yaml --with base.yaml       # mass, inertia, omega_max from base.yaml
    mjrotor export px4 h6 -o h6.params                                    # QGroundControl parameter file
    mjrotor export px4 h6 --format init -o 6100_mjrotor_h6                # PX4 airframe start-up file
    mjrotor export ardupilot h6 -o h6.lua                                 # ArduPilot scripted frame

Without ``-o`` the file goes to stdout. Exit status: 0 ok; 2 bad input (one line on stderr says
what: the file, the parameter or field, what was expected); 130 interrupted. Files are written
atomically.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from ..util.errors import InputError
from .exits import EPILOG, EXIT_OK, run_command


def _positive(flag: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not value > 0 or value == float("inf"):
            raise argparse.ArgumentTypeError(f"{flag} expects a positive number, got {text!r}")
        return value

    return parse


def import_parser(prog: str = "mjrotor import") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=prog, description="Bring an autopilot's vehicle geometry into an mjrotor airframe YAML.", epilog=EPILOG
    )
    sub = p.add_subparsers(dest="autopilot", required=True, metavar="px4")
    px4 = sub.add_parser(
        "px4",
        help="PX4's control-allocation parameters (CA_*) from a QGroundControl .params file or a ULog",
        description="Import a PX4 multicopter (CA_AIRFRAME 0): CA_ROTOR_COUNT and each rotor's CA_ROTORn_PX/PY/PZ, "
        "AX/AY/AZ, CT, KM. FRD becomes FLU, the spin comes from the sign of KM (> 0 CCW), b = CT / omega_max^2, "
        "d = |KM| b. PX4's parameters hold no mass, inertia nor omega_max: give them, or --with an airframe YAML.",
    )
    px4.add_argument("file", help="QGroundControl parameter file (.params) or PX4 log (.ulg; needs mjrotor[px4])")
    px4.add_argument("-o", "--output", help="airframe YAML to write (default: stdout)")
    px4.add_argument("--omega-max", type=_positive("--omega-max"), help="rotor speed at PX4's full command, rad/s")
    px4.add_argument("--mass", type=_positive("--mass"), help="vehicle mass, kg")
    px4.add_argument(
        "--inertia",
        type=_positive("--inertia"),
        nargs=3,
        metavar=("IXX", "IYY", "IZZ"),
        help="principal inertia, kg m^2",
    )
    px4.add_argument(
        "--with",
        dest="base",
        metavar="BASE.yaml",
        help="airframe YAML (or shipped name) for what PX4 lacks: mass, inertia, propulsion.omega_max, and its "
        "motor_time_constant, rotor_inertia, power, battery, simulation, drag",
    )
    px4.add_argument("--name", help="airframe name (default: the base's, else the file's stem)")
    return p


def export_parser(prog: str = "mjrotor export") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description="Write an mjrotor airframe's geometry for an autopilot.",
                                epilog=EPILOG)
    sub = p.add_subparsers(dest="autopilot", required=True, metavar="{px4,ardupilot}")
    px4 = sub.add_parser(
        "px4",
        help="PX4 CA_* parameters: QGroundControl .params file, or a PX4 airframe start-up file",
        description="CA_AIRFRAME 0, CA_ROTOR_COUNT and every rotor's CA_ROTORn_PX/PY/PZ/AX/AY/AZ/CT/KM (FRD).",
    )
    px4.add_argument("airframe", help="shipped airframe name or path to a YAML file")
    px4.add_argument("-o", "--output", help="file to write (default: stdout)")
    px4.add_argument(
        "--format",
        choices=("params", "init"),
        default="params",
        help="params: QGroundControl parameter file (default); init: PX4 airframe file of 'param set-default' lines",
    )
    px4.add_argument("--vehicle-id", type=int, default=1, help="MAVLink system id in the .params rows (default: 1)")
    ap = sub.add_parser(
        "ardupilot",
        help="ArduPilot Lua scripted frame (MotorsMatrix), and the built-in FRAME_CLASS/TYPE where there is one",
        description="MotorsMatrix:add_motor_raw(motor, roll, pitch, yaw, order) lines with ArduPilot's normalised "
        "factors, then MotorsMatrix:init(n). Runs with FRAME_CLASS 15.",
    )
    ap.add_argument("airframe", help="shipped airframe name or path to a YAML file")
    ap.add_argument("-o", "--output", help="Lua file to write (default: stdout)")
    return p


def _write(text: str, output: str | None) -> None:
    if output is None or output == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    from ..util.atomic import atomic_write_text

    path = Path(output)
    if path.is_dir():
        raise InputError(f"{output}: is a directory; give a file name")
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise InputError(f"{output}: cannot write: {exc.strerror or exc}") from None


def _reporting(action: Callable[[argparse.Namespace], str]) -> Callable[[argparse.Namespace], int]:
    """The action, then its one-line report on stderr when a file was written."""

    def body(args: argparse.Namespace) -> int:
        message = action(args)
        if message and args.output not in (None, "-"):
            print(message, file=sys.stderr)
        return EXIT_OK

    return body


def _import(args: argparse.Namespace) -> str:
    from ..interop.px4 import CLI_OPTION_NAMES, airframe_yaml, prepare_import
    from ..model.airframe import parse_airframe_text
    from ..model.cas import cas_matrix, matrix_rank

    imp = prepare_import(
        args.file,
        omega_max=args.omega_max,
        mass=args.mass,
        inertia=args.inertia,
        base=args.base,
        name=args.name,
        names=CLI_OPTION_NAMES,
    )
    text = airframe_yaml(imp)
    af = parse_airframe_text(text, source=args.output or "<stdout>", default_name=imp.data["name"])
    _write(text, args.output)
    layout = f", layout {imp.layout[0]}" if imp.layout else ""
    return (
        f"wrote {args.output}: airframe {af.name}, {af.n_rotors} rotors from {imp.params.kind} of {args.file}"
        f"{layout}; Gamma_B rank {matrix_rank(cas_matrix(af))}"
    )


def _export(args: argparse.Namespace) -> str:
    from ..model.airframe import load_airframe

    af = load_airframe(args.airframe)
    if args.autopilot == "px4":
        from ..interop.px4 import to_px4_init, to_px4_params

        if args.format == "init":
            text = to_px4_init(af)
        else:
            if not 1 <= args.vehicle_id <= 255:
                raise InputError(f"--vehicle-id: expected a MAVLink system id 1-255, got {args.vehicle_id}")
            text = to_px4_params(af, vehicle_id=args.vehicle_id)
        _write(text, args.output)
        return f"wrote {args.output}: PX4 CA_* parameters of {af.name} ({af.n_rotors} rotors, {args.format} format)"
    from ..interop.ardupilot import builtin_frame, to_ardupilot_lua

    text = to_ardupilot_lua(af)
    _write(text, args.output)
    match = builtin_frame(af)
    hint = ""
    if match is not None and match.same_factors:
        hint = f"; ArduPilot has it built in: FRAME_CLASS {match.frame_class}, FRAME_TYPE {match.frame_type}"
    return f"wrote {args.output}: ArduPilot scripted frame of {af.name} ({af.n_rotors} motors, FRAME_CLASS 15){hint}"


def import_main(argv: Sequence[str] | None = None, prog: str = "mjrotor import") -> int:
    """``mjrotor import px4 FILE [-o airframe.yaml] [--omega-max W] [--mass M] [--inertia I I I] [--with BASE]``."""
    return run_command(import_parser(prog), argv, _reporting(_import), interrupted="interrupted; nothing was written")


def export_main(argv: Sequence[str] | None = None, prog: str = "mjrotor export") -> int:
    """``mjrotor export px4 AIRFRAME [-o FILE.params] [--format params|init]`` and
    ``mjrotor export ardupilot AIRFRAME [-o FILE.lua]``."""
    return run_command(export_parser(prog), argv, _reporting(_export), interrupted="interrupted; nothing was written")
