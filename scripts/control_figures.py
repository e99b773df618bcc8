"""The closed-loop figures of docs/control.md, for every shipped airframe (one controller, no tuning).

    python scripts/control_figures.py            # a Markdown table, every shipped airframe (~1 min)
    python scripts/control_figures.py h6 x4      # only these
"""

from __future__ import annotations

import argparse
import sys

import mjrotor
from mjrotor.model.airframe import shipped_airframes
from mjrotor.scenarios.flight import fly
from mjrotor.util.errors import MjrotorError
from mjrotor.util.suggest import suggest


def row(name: str) -> list[str]:
    af = mjrotor.load_airframe(name)
    hover = fly(af, "hover_hold", with_crosscheck=False).metrics
    step = fly(af, "step_xyz", with_crosscheck=False).metrics
    fig = fly(af, "figure8", with_crosscheck=False).metrics
    try:
        fail = fly(af, "motor_failure", with_crosscheck=False).metrics
        failure = f"{100 * fail['max_position_error_m']:.1f} cm, yaw drift {fail['yaw_drift_deg']:.0f} deg"
        if fail["final_position_error_m"] > 0.5:
            failure = f"lost: {fail['final_position_error_m']:.0f} m off at the end"
    except MjrotorError as exc:
        failure = "refused: " + str(exc).split(": ", 1)[1].split(" (")[0]
    return [
        name,
        f"{100 * hover['max_position_error_m']:.1f} cm",
        f"{step['overshoot_pct']:.1f} %",
        f"{step['rise_time_s']:.2f} / {step['settling_time_s']:.2f} s",
        f"{1000 * fig['rmse_position_m']:.1f} mm",
        failure,
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Closed-loop figures (hover_hold, step_xyz, figure8, motor_failure) of shipped airframes, "
        "as the Markdown table of docs/control.md."
    )
    parser.add_argument("airframes", nargs="*", help="shipped airframe names (default: all of them)")
    args = parser.parse_args(argv)
    names = args.airframes or list(shipped_airframes())
    unknown = [n for n in names if n not in shipped_airframes()]
    if unknown:
        known = shipped_airframes()
        hint = suggest(unknown[0], known)
        parser.error(f"unknown airframe {unknown[0]!r}{hint}; known airframes: {', '.join(known)}")
    head = ["airframe", "hover_hold max error", "step_xyz overshoot", "rise / 2 % settling", "figure8 RMSE",
            "motor_failure (last rotor, 50 ms detection)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for name in names:
        print("| " + " | ".join(row(name)) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
