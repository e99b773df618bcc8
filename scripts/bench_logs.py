"""How long replay and identify take on a 60 s flight log at 100 Hz (targets: each under 10 s).

    python scripts/bench_logs.py [--repeat 3] [--keep DIR]

The log is mjrotor's own: x4 flies 60 s of waypoints (a figure-eight with yaw steps, repeated)
with an IMU at 100 Hz (``mjrotor run --log``; the flight itself is not timed). Timed, best of
``--repeat``, interleaved: ``mjrotor replay`` of the per-rotor log (6-DoF rollouts in MuJoCo,
restarted every 0.1 s over 0.1/0.5/1.0 s, the airframe and the nominal model: 2 x 600 rollouts
of 1 s), the same log with only its thrust (the translational replay) and ``mjrotor identify``
of each, the way a user runs them (in-process, so the timings exclude the interpreter's start).
The machine's load is printed beside the figures.
"""

from __future__ import annotations

import argparse
import copy
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from benchutil import load_average  # noqa: E402

from mjrotor.cli.main import main as mjrotor_main  # noqa: E402
from mjrotor.model.airframe import load_airframe  # noqa: E402

WAYPOINTS = "1,0.5,1.3,0;0,0,1,90;-1,-0.5,1.4,180;-1,0.5,1,90;0,0,1.3,0;1,-0.5,1,-90;0,0,1,0"
TARGET_S = 10.0


def make_logs(folder: Path) -> tuple[Path, Path, Path]:
    spec = copy.deepcopy(load_airframe("x4").spec)
    spec["name"] = "x4_imu100"
    spec["sensors"] = {"noise": False, "imu": {"rate": 100}}
    airframe = folder / "x4_imu100.yaml"
    airframe.write_text(yaml.safe_dump(spec, sort_keys=False))
    log = folder / "x4_60s_100hz.csv"
    points = ";".join([WAYPOINTS] * 6)
    code = mjrotor_main(["run", str(airframe), "--scenario", "track", "--param", f"waypoints={points}", "--param",
                         "speed=1.5", "--duration", "60", "--no-record", "--no-crosscheck", "--log", str(log)])
    assert code == 0, code
    lines = log.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    names = lines[header].split(",")
    keep = [i for i, n in enumerate(names) if not n.startswith(("omega_", "u_"))]
    thrust_only = folder / "x4_60s_100hz_thrust.csv"
    thrust_only.write_text("\n".join([*lines[:header], *(",".join(line.split(",")[i] for i in keep)
                                                         for line in lines[header:])]) + "\n")
    return airframe, log, thrust_only


def timed(argv: list[str]) -> float:
    start = time.perf_counter()
    code = mjrotor_main(argv)
    wall = time.perf_counter() - start
    assert code == 0, (argv, code)
    return wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--keep", type=Path, help="keep the logs in this folder")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        airframe, log, thrust_only = make_logs(folder)
        fitted = folder / "fitted.yaml"
        cases = {
            "replay, per-rotor (6-DoF)": ["replay", str(log), "--airframe", str(airframe), "--no-record", "--json"],
            "replay, thrust only": ["replay", str(thrust_only), "--airframe", str(airframe), "--no-record", "--json"],
            "identify, per-rotor": ["identify", str(log), "--airframe", str(airframe), "-o", str(fitted), "--json"],
            "identify, thrust only": ["identify", str(thrust_only), "--airframe", str(airframe), "-o", str(fitted),
                                      "--json"],
        }
        for argv in cases.values():  # once each before the clock: numba's cache, MuJoCo's first compile
            timed(argv)
        best = {name: float("inf") for name in cases}
        for _ in range(args.repeat):  # interleaved: A, B, C, D, A, B, ...
            for name, argv in cases.items():
                best[name] = min(best[name], timed(argv))
        print(f"\n60 s log at 100 Hz (6000 rows), restarts every 0.1 s; best of {args.repeat}, {load_average()}")
        for name, wall in best.items():
            status = "met" if wall < TARGET_S else f"above the target ({load_average()})"
            print(f"  {name:<28} {wall:6.2f} s  (target < {TARGET_S:g} s: {status})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
