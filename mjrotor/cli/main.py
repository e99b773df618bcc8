"""``mjrotor``: one command, its sub-commands in one table.

    mjrotor run h6                  # fly, cross-check, summarise, record (python -m mjrotor.run)
    mjrotor analyze h6              # design analyses                     (python -m mjrotor.analyze)
    mjrotor props list              # the propeller database, fitting     (python -m mjrotor.props)
    mjrotor mjcf h6 -o h6.xml       # the MuJoCo model                    (python -m mjrotor.mjcf)
    mjrotor sweep SPEC.yaml         # grids of runs, resumable            (python -m mjrotor.sweep)
    mjrotor schema airframe         # the JSON Schema of an input format
    mjrotor replay LOG --airframe h6  # a flight log against the model      (docs/real-flights.md)
    mjrotor identify LOG --airframe B -o FIT.yaml  # an airframe fitted to a flight log
    mjrotor import px4 FILE.params  # a PX4 vehicle as an airframe; mjrotor export px4|ardupilot h6
    mjrotor policy show FILE.json   # a learned policy (data only); policy convert FILE.zip
    mjrotor sitl betaflight x4 --rc angle_hover   # Betaflight's SITL flies it, lock step
    mjrotor --version

A sub-command is one row of :data:`COMMANDS`: its name, the module whose ``main(argv, prog)`` runs
it, and one line of help. Its module is imported only when it runs, so ``mjrotor --help`` is quick.
Every sub-command exits 0 ok, 1 simulation failed, 2 bad input, 130 interrupted (:mod:`.exits`).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from .._version import __version__
from .exits import EPILOG, EXIT_BAD_INPUT, end_process, run_command


@dataclass(frozen=True)
class Command:
    name: str
    module: str  # a module of mjrotor.cli with ``main(argv, prog) -> int`` (or ``entry``)
    help: str
    entry: str = "main"


COMMANDS: tuple[Command, ...] = (
    Command("run", "run", "fly an airframe, cross-check it against the analytic model, summarise, record it"),
    Command("analyze", "analyze", "design analyses: hover, power, autonomy, thrust-to-weight, payload, agility"),
    Command("props", "props", "the propeller database, and fitting b and d to thrust-stand data"),
    Command("mjcf", "mjcf", "write an airframe's MJCF (actuator gear = CAS column, ctrl = omega^2)"),
    Command("sweep", "sweep", "grids of headless flights into a Parquet table (local or Ray); rerun to resume"),
    Command("schema", "schema", "the JSON Schema of an input format: airframe, sweep, propellers, reference, wind, "
            "flightlog, policy"),
    Command("replay", "replay", "replay a flight log (CSV or PX4 ULog) against an airframe's model and the nominal"),
    Command("identify", "identify", "fit an airframe to a flight log: thrust, drag, inertia, motors, standard errors"),
    Command("import", "interop", "a PX4 vehicle's geometry (.params or ULog) as an airframe YAML", "import_main"),
    Command("export", "interop", "an airframe's geometry for PX4 (.params, init) or ArduPilot (Lua)", "export_main"),
    Command("policy", "policy", "learned policies as data: show one; convert a stable-baselines3 zip (runs its code)"),
    Command("sitl", "sitl", "a flight controller's firmware in the loop: Betaflight 4.6 SITL flies an airframe"),
)


def build_parser() -> argparse.ArgumentParser:
    width = max(len(c.name) for c in COMMANDS)
    listing = "\n".join(f"  {c.name:<{width}}  {c.help}" for c in COMMANDS)
    parser = argparse.ArgumentParser(
        prog="mjrotor",
        description="A MuJoCo simulator for multirotors of any flat (or tilted) configuration.",
        epilog=f"commands:\n{listing}\n\n'mjrotor COMMAND --help' shows a command's options. {EPILOG}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"mjrotor {__version__}")
    parser.add_argument("command", choices=[c.name for c in COMMANDS], metavar="COMMAND", help="see below")
    parser.add_argument("args", nargs=argparse.REMAINDER, help="the command's own arguments")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """The ``mjrotor`` console script; returns the exit status (run as the command line's own
    process, without ``argv``, it ends the process: :func:`~mjrotor.cli.exits.end_process`)."""
    own = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    status = run_command(parser, argv, _dispatch)
    if own:
        end_process(status)
    return status


def _dispatch(args: argparse.Namespace) -> int:
    command = next(c for c in COMMANDS if c.name == args.command)
    module = importlib.import_module(f"{__package__}.{command.module}")
    return int(getattr(module, command.entry)(args.args, prog=f"mjrotor {command.name}"))


if __name__ == "__main__":
    sys.exit(main())
