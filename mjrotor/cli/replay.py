"""``mjrotor replay LOG --airframe A``: how well does a model predict a logged flight?

    mjrotor replay flight.csv --airframe h6                   # summary; recording runs/flight_replay.rrd
    mjrotor replay flight.ulg --airframe base.yaml --json     # a PX4 log: the geometry from its CA_ROTOR* parameters
    mjrotor replay flight.csv --airframe fitted.yaml --horizons 0.1,0.5,1,2 --no-record

The logged actuation drives the model: per-rotor speeds or commands give 6-DoF rollouts in
MuJoCo, a thrust-only log the translational dynamics with the logged attitude. Rollouts restart
from the logged state every ``--restart-every`` s; the airframe's model and the nominal model
(b w^2 thrust and d w^2 drag torque only) are reported side by side (mjrotor.logs.replay).
Exit status: 0 ok; 1 a rollout diverged; 2 bad input (one line on stderr); 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from ..util.errors import InputError
from .args import positive_int, positive_seconds
from .exits import EPILOG, EXIT_OK, run_command

DEFAULT_OUT = "runs"


def _horizons(text: str) -> list[float]:
    out = []
    for part in text.split(","):
        try:
            value = float(part)
        except ValueError:
            value = float("nan")
        if not (value > 0 and value < 3600):
            raise argparse.ArgumentTypeError(f"--horizons takes positive seconds separated by commas, got {text!r}")
        out.append(value)
    return out


def add_log_arguments(p: argparse.ArgumentParser) -> None:
    """The log's own flags, shared with ``mjrotor identify``."""
    p.add_argument("--start", type=float, metavar="S", help="use the log from t = S s on")
    p.add_argument("--end", type=float, metavar="S", help="use the log up to t = S s")
    p.add_argument("--every", type=positive_int("--every"), default=1, metavar="K",
                   help="keep every K-th row of the log (a long log in bounded memory)")
    p.add_argument("--actuation", choices=("rotor_speed", "rotor_command", "thrust"),
                   help="which logged actuation drives the model (default: rotor speeds, else commands, else thrust)")
    p.add_argument("--geometry", choices=("log", "airframe"), default="log",
                   help="a PX4 log's rotor geometry (its CA_ROTOR* parameters, the default) or the airframe's")


def build_parser(prog: str = "mjrotor replay") -> argparse.ArgumentParser:
    from ..logs.replay import DEFAULT_HORIZONS, DEFAULT_RESTART_EVERY

    p = argparse.ArgumentParser(prog=prog, description="Replay a flight log (neutral CSV or PX4 ULog) against an "
                                "airframe's model and the nominal model; report the one-step residuals and the "
                                "rollout errors, and record both flights side by side.", epilog=EPILOG)
    p.add_argument("log", help="flight log: the neutral CSV (mjrotor schema flightlog) or a PX4 .ulg")
    p.add_argument("--airframe", required=True, help="shipped airframe name or YAML path (e.g. mjrotor identify's)")
    p.add_argument("--nominal", metavar="AIRFRAME",
                   help="the nominal model's airframe (default: a fitted airframe's base, else --airframe)")
    p.add_argument("--horizons", type=_horizons, default=list(DEFAULT_HORIZONS), metavar="H1,H2,...",
                   help="rollout horizons in s (default: 0.1,0.5,1.0)")
    p.add_argument("--restart-every", type=positive_seconds("--restart-every"), default=DEFAULT_RESTART_EVERY,
                   metavar="S", help="restart a rollout from the logged state every S s (default: 0.1)")
    p.add_argument("--dt", type=positive_seconds("--dt"), help="physics step of the 6-DoF rollouts (default: the "
                   "airframe's, up to 5 ms for a log sampled more slowly)")
    add_log_arguments(p)
    p.add_argument("--out", default=DEFAULT_OUT, help=f"folder for the recording (default: {DEFAULT_OUT}/)")
    p.add_argument("--name", help="recording file name without .rrd (default: <log>_replay)")
    p.add_argument("--no-record", action="store_true", help="write no recording")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the summary")
    return p


def main(argv: Sequence[str] | None = None, prog: str = "mjrotor replay") -> int:
    parser = build_parser(prog)
    return run_command(parser, argv, _replay, interrupted="interrupted; no recording was written")


def file_stem(name: str | None, default: str, suffix: str) -> str:
    """``--name`` (its suffix dropped) or ``default``: a file name without a folder."""
    stem = default if name is None else name
    if stem.endswith(suffix):
        stem = stem[: -len(suffix)]
    if not stem or stem in (".", "..") or "/" in stem or "\0" in stem or len(stem.encode()) > 200:
        raise InputError(f"--name {name!r}: give a file name without a folder (use --out for the folder)")
    return stem


def load_log_and_airframe(args: argparse.Namespace, flag: str = "--airframe"):
    from ..logs.reading import airframe_for_log, read_log
    from ..model.airframe import load_airframe

    log = read_log(args.log, every=args.every, start=args.start, end=args.end)
    given = load_airframe(args.airframe)
    airframe, notes = given, []
    if args.geometry == "log" and given.identified is None:  # a fitted airframe has the log's geometry already
        airframe, note = airframe_for_log(log, given)
        if note:
            notes.append(note)
    return log, airframe, given, notes


def _replay(args: argparse.Namespace) -> int:
    from ..logs.reading import airframe_for_log
    from ..logs.replay import ReplayOptions, format_replay, nominal_base, replay
    from ..model.airframe import load_airframe
    from ..util.jsonable import jsonable
    from ..util.outdir import writable_folder
    from ..util.progress import progress_bar

    log, airframe, given, notes = load_log_and_airframe(args)
    nominal = load_airframe(args.nominal) if args.nominal else nominal_base(given)
    if args.geometry == "log" and nominal.identified is None:
        nominal, _ = airframe_for_log(log, nominal)
    out_path = None
    if not args.no_record:
        stem = file_stem(args.name, f"{Path(args.log).stem}_replay", ".rrd")
        out_path = writable_folder(Path(args.out)) / f"{stem}.rrd"
    options = ReplayOptions(horizons=args.horizons, restart_every=args.restart_every, timestep=args.dt,
                            actuation=args.actuation)
    with progress_bar("rollouts", unit="step", unit_scale=True) as bar:
        result = replay(log, airframe, options, nominal=nominal, progress=bar)
    result.notes[:0] = notes
    data = result.as_dict()
    text = format_replay(data)
    if out_path is not None:
        from ..logs.view import write_replay_recording

        write_replay_recording(out_path, result, text)
        data["recording"] = str(out_path)
        text += f"\nrecording: {out_path}"
    else:
        data["recording"] = None
    print(json.dumps(jsonable(data), allow_nan=False) if args.json else text)
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())

