"""``mjrotor run AIRFRAME`` (or ``python -m mjrotor.run``): fly an airframe's default flight, print a
summary, record it.

    mjrotor run h6                      # the default scenario, recorded to runs/h6_<scenario>.rrd
    mjrotor run airframes/x4.yaml --scenario climb_max --duration 1
    mjrotor run h6 --json --no-record   # one JSON object on stdout
    mjrotor run --list                  # airframes and scenarios

Exit status: 0 ok; 2 bad input (the message says what); 1 the simulation failed (diverged);
130 interrupted (no recording is left under its final name). User errors never print a
traceback. With ``--json``, stdout holds exactly one JSON object (or nothing, on an error);
everything else goes to stderr.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shlex
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..util.errors import InputError, MjrotorError
from ..util.outdir import describe_os_error
from .args import positive_int, positive_seconds
from .exits import EPILOG, EXIT_FAILED, EXIT_OK, end_process, print_error, run_command

if TYPE_CHECKING:
    from .job import RunOptions


def _param(text: str) -> tuple[str, str]:
    """KEY=VALUE; the value stays text here and takes the type of the parameter's default later."""
    key, sep, raw = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"--param takes KEY=VALUE, got {text!r}")
    return key.strip(), raw



def _vehicle_count(text: str) -> int | str:
    """A whole number N >= 1, or a vehicles file (``.yaml``/``.yml``: mjrotor.world.vehicles)."""
    if text.lower().endswith((".yaml", ".yml")):
        return text
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--vehicles takes a whole number >= 1 or a vehicles file (.yaml), got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"--vehicles takes a whole number >= 1, got {text!r}")
    return n


def build_parser(prog: str = "python -m mjrotor.run") -> argparse.ArgumentParser:
    from ..model.airframe import INTEGRATORS
    from .job import DEFAULT_OUT

    p = argparse.ArgumentParser(
        prog=prog,
        description="Fly an airframe in MuJoCo, cross-check it against the analytic model, print a summary "
        "and write a Rerun recording.",
        epilog=EPILOG,
    )
    p.add_argument("airframe", nargs="?", help="shipped airframe name (see --list) or path to a YAML file")
    p.add_argument("--scenario", help="scenario to fly (default: the closed-loop mission; see --list)")
    p.add_argument("--duration", type=positive_seconds("--duration"), help="seconds (default: the scenario's)")
    p.add_argument("--dt", type=positive_seconds("--dt"), help="physics timestep in s (default: the airframe's)")
    p.add_argument("--integrator", choices=INTEGRATORS, help="MuJoCo integrator (default: the airframe's)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"folder for the recording (default: {DEFAULT_OUT}/)")
    p.add_argument("--name", help="recording file name without .rrd (default: <airframe>_<scenario>, then the scene, "
                   "the vehicles, the estimator, the camera and the model when they are not the default's)")
    p.add_argument("--no-crosscheck", action="store_true", help="skip the analytic-model cross-check")
    p.add_argument("--crosscheck-seconds", type=positive_seconds("--crosscheck-seconds"), metavar="S",
                   help="cross-check the first S s of flight (default: all of it, up to 120 s)")
    p.add_argument("--record-every", type=positive_int("--record-every"), metavar="K",
                   help="keep every K-th physics step (default: every step up to 100,000 steps, then the "
                   "fewest that keep 100,000 samples; the metrics are over every step either way)")
    p.add_argument("--no-record", action="store_true", help="write no recording")
    p.add_argument("--seed", type=int, default=0, help="seed of every random generator (default: 0)")
    p.add_argument(
        "--wind",
        action="append",
        default=[],
        metavar="WX,WY,WZ|dryden:LEVEL",
        help="the air's velocity, m/s E-frame (repeatable, added up): a constant 3,0,0, or Dryden turbulence "
        "dryden:light|moderate|severe[,mean_x,mean_y,mean_z] (seeded by --seed)",
    )
    p.add_argument(
        "--param",
        action="append",
        type=_param,
        default=[],
        metavar="KEY=VALUE",
        help="scenario parameter (repeatable); --list shows each scenario's parameters",
    )
    p.add_argument("--scene", metavar="NAME|FILE.xml",
                   help="fly inside a scene: a shipped one (room, field) or any MJCF world; contacts on, collisions "
                   "reported as events (docs/scenes.md)")
    p.add_argument("--spawn", metavar="X,Y,Z[,YAW_DEG]|SITE",
                   help="where the scenario's origin goes in the scene: a pose in m and degrees, or a site of the "
                   "scene (default: the scene's site 'spawn', else the origin); a negative x needs --spawn=-2,0,0")
    p.add_argument("--vehicles", type=_vehicle_count, default=1, metavar="N|FILE.yaml",
                   help="N vehicles in one world, a formation on a grid around the spawn, each with its own controller "
                   "(default: 1); or a vehicles file: an airframe and a spawn pose each (docs/scenes.md)")
    p.add_argument("--policy", type=Path, metavar="FILE",
                   help="fly a learned policy (FILE.json and its FILE.safetensors, from scripts/train_hover.py or "
                   "'mjrotor policy convert') in its environment from a random start (--seed) and record the episode")
    p.add_argument("--estimator", choices=("truth", "ekf", "complementary"), default="truth",
                   help="what the controller flies on: the true state (default), the error-state EKF or the "
                   "complementary filter on the sensors' samples (docs/sensors.md)")
    p.add_argument("--sensors", metavar="SET",
                   help="sensor set for an airframe without a 'sensors:' section: mocap (IMU + motion capture, the "
                   "default with --estimator) or gps (IMU, GPS, barometer, magnetometer); replaces the airframe's own")
    p.add_argument("--camera", action="store_true",
                   help="fit the default onboard camera (160 x 120 colour and depth at 10 Hz, looking forward) to an "
                   "airframe without a 'camera:' section; its frames go into the recording")
    p.add_argument("--model", choices=("full", "paper"), default="full",
                   help="the force model: full (default: rotor drag, induced inflow, body drag, ground effect as the "
                   "airframe gives them) or paper (the paper's idealised model: the air does not act)")
    p.add_argument("--allow-infeasible", action="store_true",
                   help="fly an airframe that cannot hover or hold its yaw (refused otherwise); every output says so")
    p.add_argument("--log", type=Path, metavar="FILE.csv",
                   help="also write the flight as a flight log (the neutral CSV of mjrotor replay and identify: "
                   "state, IMU with the airframe's sensor noise, rotor speeds and commands, thrust; "
                   "docs/real-flights.md)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout instead of the summary")
    p.add_argument("--list", action="store_true", help="list airframes and scenarios, one line each")
    return p


# ---------------------------------------------------------------------------------------------
# --list


def listing() -> dict[str, list[dict[str, Any]]]:
    """Shipped airframes, registered scenarios and shipped scenes, with one line of description each."""
    from ..model.airframe import load_airframe, shipped_airframes
    from ..scenarios.registry import default_scenario_name, get_scenario, scenario_names

    airframes = []
    for name, path in shipped_airframes().items():
        try:
            af = load_airframe(path)
            airframes.append({"name": name, "rotors": af.n_rotors, "mass_kg": af.mass, "description": af.description})
        except MjrotorError as exc:
            airframes.append({"name": name, "error": str(exc)})
    default = default_scenario_name()
    scenarios = []
    for name in scenario_names():
        sc = get_scenario(name)
        scenarios.append(
            {
                "name": name,
                "duration_s": sc.duration,
                "closed_loop": sc.closed_loop,
                "default": name == default,
                "description": sc.description,
                "params": sc.defaults,
            }
        )
    from ..world.scene import load_scene, shipped_scenes, site_names

    scenes = []
    for name, path in shipped_scenes().items():
        try:
            spec, _ = load_scene(path)
            bodies = [b.name for b in spec.bodies if b.name and b.name != "world"]
            scenes.append({"name": name, "sites": site_names(spec), "bodies": bodies, "path": str(path)})
        except MjrotorError as exc:
            scenes.append({"name": name, "error": str(exc)})
    return {"airframes": airframes, "scenarios": scenarios, "scenes": scenes}


def format_listing(data: dict[str, list[dict[str, Any]]]) -> str:
    """One line per airframe, scenario and scene, in columns as wide as their longest entry."""
    lines = ["airframes:"]
    airframes = data["airframes"]
    name_w = max((len(a["name"]) for a in airframes), default=0)
    for a in airframes:
        if "error" in a:
            lines.append(f"  {a['name']:<{name_w}}  (invalid: {a['error']})")
        else:
            lines.append(
                f"  {a['name']:<{name_w}}  {a['rotors']:>2} rotors  {a['mass_kg']:.3f} kg  {a['description']}"
            )
    lines.append("scenarios:")
    scenarios = data["scenarios"]
    name_w = max((len(s["name"]) for s in scenarios), default=0)
    durations = [f"{s['duration_s']:g} s" for s in scenarios]
    dur_w = max((len(d) for d in durations), default=0)
    for s, dur in zip(scenarios, durations, strict=True):
        mark = " (default)" if s["default"] else ""
        params = ", ".join(f"{k}={v}" for k, v in s["params"].items())
        lines.append(
            f"  {s['name']:<{name_w}}  {dur:>{dur_w}}  {s['description']}{mark}" + (f"  [{params}]" if params else "")
        )
    scenes = data.get("scenes", [])
    if scenes:
        lines.append("scenes (--scene NAME, --spawn SITE; docs/scenes.md):")
        name_w = max(len(s["name"]) for s in scenes)
        for sc in scenes:
            if "error" in sc:
                lines.append(f"  {sc['name']:<{name_w}}  (invalid: {sc['error']})")
            else:
                lines.append(f"  {sc['name']:<{name_w}}  sites: {', '.join(sc['sites'])}; "
                             f"bodies: {', '.join(sc['bodies'])}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# main


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Send everything written to stdout - Python's and the C libraries' - to stderr."""
    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, io.UnsupportedOperation):
        fd = None
    if fd is None:
        with contextlib.redirect_stdout(sys.stderr):
            yield
        return
    saved = os.dup(fd)
    try:
        os.dup2(sys.stderr.fileno(), fd)
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)


def options_from(args: argparse.Namespace, argv: Sequence[str], prog: str = "python -m mjrotor.run") -> RunOptions:
    from ..scenarios.registry import default_scenario_name
    from .job import RunOptions

    params = dict(args.param)
    return RunOptions(
        airframe=args.airframe,
        scenario=args.scenario or default_scenario_name(),
        duration=args.duration,
        timestep=args.dt,
        integrator=args.integrator,
        out=Path(args.out),
        name=args.name,
        crosscheck=not args.no_crosscheck,
        record=not args.no_record,
        seed=args.seed,
        wind=tuple(args.wind),
        estimator=args.estimator,
        sensors=args.sensors,
        camera=args.camera,
        params=params,
        scene=args.scene,
        spawn=args.spawn,
        vehicles=args.vehicles,
        command=f"{prog} " + " ".join(shlex.quote(a) for a in argv),
        record_every=args.record_every,
        crosscheck_seconds=args.crosscheck_seconds,
        model=args.model,
        allow_infeasible=args.allow_infeasible,
        log=args.log,
    )


def main(argv: Sequence[str] | None = None, prog: str = "python -m mjrotor.run") -> int:
    """The run command (``mjrotor run``, ``python -m mjrotor.run``); returns the exit status (run as
    the command line's own process, without ``argv``, it ends the process: :func:`end_process`)."""
    own = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    status = run_command(
        parser, argv, lambda args: _run(parser, args, argv, prog), interrupted="interrupted; no recording was written"
    )
    if own:
        end_process(status)
    return status


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace, argv: Sequence[str], prog: str) -> int:
    quiet = contextlib.nullcontext() if not args.json else stdout_to_stderr()
    data: dict[str, Any]
    try:
        with quiet:
            if args.list:
                data = listing()
                text = None if args.json else format_listing(data)
            else:
                if not args.airframe:
                    raise InputError("give an airframe: a shipped name (mjrotor run h6) or a YAML path; mjrotor run "
                                     "--list shows them, --help the options")
                from .job import execute, open_command

                if isinstance(args.vehicles, int):
                    from ..world.vehicles import check_vehicle_count

                    check_vehicle_count(args.vehicles)  # before anything is loaded: 100,000 is refused at once
                if args.policy is not None:
                    if args.log is not None:
                        raise InputError("--log with --policy: a flight log is written of a scenario's flight")
                    from ..envs.playback import format_result

                    data = _fly_policy(args)
                    text = None if args.json else format_result(data)
                else:
                    data = execute(options_from(args, argv, prog))
                    text = None
                if not args.json and text is None:
                    from ..performance.figures import format_summary

                    cmd = None if data["recording"] is None else open_command(Path(data["recording"]))
                    text = format_summary(data, cmd)
    except OSError as exc:  # e.g. the disk filled while writing the recording
        print_error(f"cannot write: {describe_os_error(exc)}; no recording was kept")
        exit_now_if_the_writer_is_stuck(EXIT_FAILED)
        return EXIT_FAILED
    if args.json:
        print(json.dumps(data, allow_nan=False))
    else:
        print(text)
    return EXIT_OK


def exit_now_if_the_writer_is_stuck(code: int) -> None:
    """End the process at once when a failed recording left Rerun's writer thread blocked (it
    would otherwise keep the interpreter from exiting: a full disk must never hang a run)."""
    from ..recording.writer import writer_stuck

    if writer_stuck():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def _fly_policy(args: argparse.Namespace) -> dict[str, Any]:
    """``--policy FILE``: the recording's name and folder checked as a run's are (``--name``: a file
    name within ``--out``), the temporaries of killed runs cleaned, the free disk checked."""
    from ..envs.playback import fly_policy
    from ..model.airframe import load_airframe
    from .job import RunOptions, check_writable_dir, clean_stale_temporaries, recording_name

    airframe = load_airframe(args.airframe)
    record = None
    if not args.no_record:
        name = args.name
        if name is None:  # a default name per airframe and policy file
            name = f"{airframe.name}_policy_{Path(args.policy).stem}"
        name = recording_name(RunOptions(airframe=args.airframe, scenario="policy", name=name), airframe, "policy")
        folder = check_writable_dir(Path(args.out))
        record = folder / f"{name}.rrd"
        stale = clean_stale_temporaries(folder)
        if stale:
            print(f"mjrotor: removed {len(stale)} temporary file(s) that killed runs left in {folder}", file=sys.stderr)
    return fly_policy(args.policy, args.airframe, seed=args.seed, record=record)


if __name__ == "__main__":
    sys.exit(main())
