"""The real Blackbird flight: identify on one part, validate on the other, against the targets.

    python scripts/blackbird.py PATH/blackbird_clover_5ms_train.csv [--split 0.7] [--out runs/blackbird]

The log (91 s of the MIT Blackbird quadrotor at 100 Hz, thrust only; its README gives the columns
and frames) is an evaluation input: this script takes its path, the repository holds no copy.
The base is scripts/flightlogs/blackbird_base.yaml (mass 0.915 kg, quad X, C_T 2.03e-8 N/rpm^2).

It runs ``mjrotor identify LOG --airframe BASE -o FITTED.yaml --split F`` (the fit on the first F
of the log's time), then ``mjrotor replay LOG --airframe FITTED.yaml --start T`` on the rest
(the validation part: the fitted model against the nominal base, thrust as logged, no drag), and
prints the figures against the targets: the fitted model's horizontal specific-force residual at
most a quarter of the nominal's, its z residual below the nominal's, its 1.0 s rollout median
position error at most a third of the nominal's. Exit 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from benchutil import load_average  # noqa: E402

from mjrotor.cli.main import main as mjrotor_main  # noqa: E402

BASE = ROOT / "scripts" / "flightlogs" / "blackbird_base.yaml"


def run_json(argv: list[str]) -> dict:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = mjrotor_main([*argv, "--json"])
    if code != 0:
        raise SystemExit(code)
    return json.loads(out.getvalue())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path, help="blackbird_clover_5ms_train.csv (the neutral flight-log CSV)")
    ap.add_argument("--split", type=float, default=0.7, help="fit on this first fraction of the log (default 0.7)")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "blackbird", help="folder for the fitted airframe")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    fitted = args.out / "blackbird_fitted.yaml"
    t0 = time.perf_counter()
    whole = run_json(["replay", str(args.log), "--airframe", str(BASE), "--no-record"])
    ident = run_json(["identify", str(args.log), "--airframe", str(BASE), "-o", str(fitted), "--split",
                      str(args.split)])
    t_identify = time.perf_counter() - t0
    start = ident["split"]["validation_s"][0]
    val = run_json(["replay", str(args.log), "--airframe", str(fitted), "--start", repr(start), "--out",
                    str(args.out), "--name", "blackbird_validation_replay"])
    wall = time.perf_counter() - t0
    sf, sfn = val["specific_force_rmse_m_s2"], val["nominal"]["specific_force_rmse_m_s2"]
    ro = val["rollout_position_error_m"]["1.0"]["median"]
    ron = val["nominal"]["rollout_position_error_m"]["1.0"]["median"]
    a, b = ident["split"]["training_s"]
    print(f"log: {args.log} ({whole['samples']} samples, {whole['duration_s']:.1f} s)")
    whole_sf = whole["specific_force_rmse_m_s2"]
    print(f"nominal model over the whole log: specific-force residual horizontal {whole_sf['horizontal']:.3f}, "
          f"z {whole_sf['z']:.3f} m/s^2")
    print(f"split: fitted on t = {a:.2f} to {b:.2f} s (the first {args.split:g}), validated on t = {start:.2f} to "
          f"{whole['duration_s']:.2f} s")
    print(f"actuation delay found: {ident['delay_s'] * 1e3:.3g} ms")
    for name, v in ident["values"].items():
        if v["status"] == "fitted":
            print(f"  {name:<13} {v['value']:.6g} +- {v['standard_error']:.2g} {v['unit']}")
    print("validation (fitted / nominal):")
    rows = [
        ("specific-force residual, horizontal (m/s^2)", sf["horizontal"], sfn["horizontal"], 0.25, "<="),
        ("specific-force residual, z (m/s^2)", sf["z"], sfn["z"], 1.0, "<"),
        ("1.0 s rollout median position error (m)", ro, ron, 1.0 / 3.0, "<="),
    ]
    missed = 0
    for label, f, n, ratio, op in rows:
        met = f <= ratio * n if op == "<=" else f < ratio * n
        missed += not met
        target = "below the nominal's" if ratio == 1.0 else f"<= {ratio:.3g} x the nominal's"
        print(f"  {label:<46} {f:.4f} / {n:.4f}  ratio {f / n:.3f}  (target {target}: {'met' if met else 'MISSED'})")
    for h in ("0.1", "0.5"):
        print(f"  rollout median position error after {h} s (m)      "
              f"{val['rollout_position_error_m'][h]['median']:.4f} / "
              f"{val['nominal']['rollout_position_error_m'][h]['median']:.4f}")
    print(f"fitted airframe: {fitted}; recording: {val['recording']}")
    print(f"identify {t_identify:.1f} s (with the whole-log replay), all {wall:.1f} s; {load_average()}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
