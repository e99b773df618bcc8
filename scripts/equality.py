"""Equality of the simulation before and after a change: the same flights on a baseline commit and
on the working tree, compared array by array.

    python scripts/equality.py [--baseline COMMIT] [--keep DIR]

The baseline is checked out into a temporary directory (``git worktree add --detach``, removed
afterwards); the flights run there in a subprocess with the baseline's own code, then in a
subprocess with the working tree's code, both on the baseline's airframe files (so that a later
change of a shipped airframe's numbers does not count as a difference). Each side saves its
arrays (npz); the table gives, per flight, max |delta position| (m), max |delta quaternion|, max
|delta omega^B| (rad/s) over every sample, and whether every array (time, position, quaternion,
velocity, omega^B, rotor speeds and commands; a sweep point's metrics) is bit-identical.

The flights: every shipped airframe on the open-loop scenarios hover, climb_max, step_roll,
torque_step_yaw and gust; closed loop on h6 (and h6_aero, which feels the air): mission, figure8,
hover_hold in a 5 m/s wind with Dryden turbulence, motor_failure, takeoff_land on the ground; a
BatchSimulator batch of three x4 with every term of the force model on, in wind; the points of a
small sweep (open and closed loop). ``--keep DIR`` keeps both npz files there.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEFAULT_BASELINE = "9631489"  # main before the compiled force model
OPEN_LOOP = ("hover", "climb_max", "step_roll", "torque_step_yaw", "gust")
CLOSED_LOOP = ("mission", "figure8", "hover_hold", "motor_failure", "takeoff_land")
WIND = "dryden:moderate,5,0,0"  # --wind 5,0,0 with Dryden turbulence
ARRAYS = ("time", "position", "quaternion", "velocity", "omega_body", "omega", "omega_cmd")
SWEEP = """airframes: [{x4}, {h6}]
scenarios: [{{name: gust, duration: 1.0}}, {{name: step_xyz, duration: 2.0}}]
"""


# --- the flights (run with whichever mjrotor is first on the path) ------------------------------------
def fly_everything(airframes: Path) -> dict[str, np.ndarray]:
    import mjrotor
    from mjrotor.physics.engine import BatchSimulator
    from mjrotor.physics.wind import Dryden, Wind, parse_wind_argument
    from mjrotor.scenarios.flight import fly
    from mjrotor.sweep.spec import expand, load_sweep
    from mjrotor.sweep.worker import Task, run_task
    from mjrotor.types.state import VehicleState

    out: dict[str, np.ndarray] = {}

    def keep(name: str, traj) -> None:
        for key in ARRAYS:
            out[f"{name}/{key}"] = np.asarray(getattr(traj, key))
        print(f"  {name}", file=sys.stderr, flush=True)

    files = sorted(airframes.glob("*.yaml"))
    for path in files:
        af = mjrotor.load_airframe(str(path))
        for scenario in OPEN_LOOP:
            keep(f"{path.stem} {scenario}", fly(af, scenario, with_crosscheck=False).trajectory)
    for name in ("h6", "h6_aero"):  # h6_aero: where the baseline ships it (later h6 has the aerodynamics)
        if not (airframes / f"{name}.yaml").exists():
            continue
        af = mjrotor.load_airframe(str(airframes / f"{name}.yaml"))
        for scenario in CLOSED_LOOP:
            # the wind only where it acts: on an airframe without aerodynamic coefficients the baseline's
            # wind did nothing, and a later mjrotor refuses such a wind rather than fly it silently
            wind = parse_wind_argument(WIND, seed=0) if scenario == "hover_hold" and name == "h6_aero" else None
            label = f"{name} {scenario}" + (" wind 5,0,0 + Dryden" if wind is not None else "")
            keep(label, fly(af, scenario, with_crosscheck=False, wind=wind).trajectory)

    # a batch of three x4 with every term of the force model on, per-step commands, in wind
    spec = copy.deepcopy(mjrotor.load_airframe(str(airframes / "x4.yaml")).spec)
    spec["propulsion"].update(k_d=2e-5, k_z=1.5e-5, k_h=2e-3, k_flap=1e-6, rotor_inertia=5e-6,
                              motor_time_constant_up=0.025, motor_time_constant_down=0.04)
    spec["drag"] = {"linear": [0.05, 0.05, 0.08], "angular": [1e-4, 1e-4, 2e-4], "c_Dx": 0.02, "c_Dy": 0.02,
                    "c_Dz": 0.04}
    af = mjrotor.parse_airframe(spec, source="<x4, every term on>")
    rng = np.random.default_rng(7)
    hover = mjrotor.hover_allocation(af).omega2
    B, n = 3, 1000
    commands = hover * rng.uniform(0.97, 1.03, size=(B, n, af.n_rotors))
    init = VehicleState(np.array([[0.0, 0.0, 0.4], [1.0, 0.0, 1.0], [0.0, 2.0, 2.0]]), np.tile([1.0, 0, 0, 0], (B, 1)),
                        rng.normal(scale=0.5, size=(B, 3)), rng.normal(scale=0.5, size=(B, 3)), np.tile(hover, (B, 1)))
    wind = Wind(mean=[2.0, -1.0, 0.0], turbulence=Dryden("light", altitude=5.0, seed=3))
    batch = BatchSimulator(af, B, ground=0.0).run(commands, n * 0.001, init, wind=wind)
    for i in range(B):
        keep(f"batch of 3 x4, vehicle {i}", batch.vehicle(i))

    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "sweep.yaml"
        sweep.write_text(SWEEP.format(x4=airframes / "x4.yaml", h6=airframes / "h6.yaml"))
        for point in expand(load_sweep(sweep)):
            row = run_task(Task((point,), point.backend)).rows[0]
            metrics = sorted((k, v) for k, v in row.items() if k.startswith("metric.") and isinstance(v, float))
            out[f"sweep {point.run_id}/metrics"] = np.array([v for _, v in metrics])
            out[f"sweep {point.run_id}/names"] = np.array(json.dumps([k for k, _ in metrics]))
            print(f"  sweep {point.run_id}", file=sys.stderr, flush=True)
    return out


# --- the comparison ---------------------------------------------------------------------------------------
def run_side(code: Path, airframes: Path, npz: Path) -> None:
    """Fly everything with the mjrotor in ``code`` (a subprocess whose path starts there)."""
    env = {**os.environ, "PYTHONPATH": str(code)}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--fly", str(npz), "--airframes", str(airframes)]
    subprocess.run(cmd, cwd=code, env=env, check=True)


def flights(data) -> list[str]:
    return sorted({key.rsplit("/", 1)[0] for key in data.files}, key=list(dict.fromkeys(
        key.rsplit("/", 1)[0] for key in data.files)).index)


def max_abs(a: np.ndarray, b: np.ndarray) -> float:
    if a.shape != b.shape:
        return float("inf")
    return float(np.max(np.abs(a - b), initial=0.0))


def compare(before, after) -> list[tuple[str, float, float, float, bool]]:
    rows = []
    for flight in flights(before):
        keys = [k for k in before.files if k.rsplit("/", 1)[0] == flight]
        same = all(k in after.files and before[k].shape == after[k].shape and np.array_equal(before[k], after[k])
                   for k in keys)
        if f"{flight}/metrics" in before.files:  # the baseline's metrics, each equal in the tree (which may add more)
            names_before = json.loads(str(before[f"{flight}/names"]))
            names_after = json.loads(str(after[f"{flight}/names"])) if f"{flight}/names" in after.files else []
            value_after = dict(zip(names_after, after[f"{flight}/metrics"] if names_after else [], strict=True))
            missing = [n for n in names_before if n not in value_after]
            b = before[f"{flight}/metrics"]
            a = np.array([value_after.get(n, np.nan) for n in names_before])
            d = float("inf") if missing else max_abs(b, a)
            rows.append((flight, d, float("nan"), float("nan"), not missing and np.array_equal(a, b)))
            continue
        rows.append((flight, max_abs(before[f"{flight}/position"], after[f"{flight}/position"]),
                     max_abs(before[f"{flight}/quaternion"], after[f"{flight}/quaternion"]),
                     max_abs(before[f"{flight}/omega_body"], after[f"{flight}/omega_body"]), same))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=DEFAULT_BASELINE,
                    help=f"the commit to compare with (default {DEFAULT_BASELINE})")
    ap.add_argument("--keep", type=Path, help="keep both sides' npz files in this folder")
    ap.add_argument("--fly", type=Path, help=argparse.SUPPRESS)  # one side: fly everything, save the arrays here
    ap.add_argument("--airframes", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.fly is not None:
        import mjrotor

        print(f"flying with {Path(mjrotor.__file__).parent}", file=sys.stderr, flush=True)
        np.savez(args.fly, **fly_everything(args.airframes))
        return 0

    commit = subprocess.run(["git", "rev-parse", "--short", args.baseline], cwd=REPO, capture_output=True, text=True,
                            check=True).stdout.strip()
    tree = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True,
                          check=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO, capture_output=True,
                           text=True, check=True).stdout.strip()
    tmp = Path(tempfile.mkdtemp(prefix="mjrotor-equality-"))
    baseline = tmp / "baseline"
    try:
        subprocess.run(["git", "worktree", "add", "--detach", str(baseline), commit], cwd=REPO, check=True,
                       capture_output=True)
        airframes = baseline / "airframes"
        before, after = tmp / f"baseline_{commit}.npz", tmp / f"tree_{tree}.npz"
        print(f"baseline {commit}:", file=sys.stderr, flush=True)
        run_side(baseline, airframes, before)
        print(f"working tree {tree}{' (with uncommitted changes)' if dirty else ''}:", file=sys.stderr, flush=True)
        run_side(REPO, airframes, after)
        rows = compare(np.load(before), np.load(after))
        if args.keep is not None:
            args.keep.mkdir(parents=True, exist_ok=True)
            shutil.copy(before, args.keep)
            shutil.copy(after, args.keep)
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(baseline)], cwd=REPO, capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)

    print(f"baseline {commit} against the working tree {tree}{' + uncommitted changes' if dirty else ''}, "
          f"on the baseline's airframe files")
    print("| flight | max abs d position (m) | max abs d quaternion | max abs d omega^B (rad/s) | bit-identical |")
    print("|---|---|---|---|---|")
    for flight, dp, dq, dw, same in rows:
        if np.isnan(dq):
            print(f"| {flight} (metrics) | {dp:.3g} (metric) | | | {'yes' if same else 'no'} |")
        else:
            print(f"| {flight} | {dp:.3g} | {dq:.3g} | {dw:.3g} | {'yes' if same else 'no'} |")
    identical = sum(r[4] for r in rows)
    print(f"{identical} of {len(rows)} flights bit-identical; largest |d position| {max(r[1] for r in rows):.3g} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
