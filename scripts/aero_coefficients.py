"""Write (or check) the estimated aerodynamic coefficients of airframe files.

    python scripts/aero_coefficients.py airframes/*.yaml --check   # each file's k_d, k_z, c_D against the estimate
    python scripts/aero_coefficients.py my_frame.yaml --write       # put them in (a file without them)

The estimate is :func:`mjrotor.model.aerodynamics.estimate_aero` (blade-element momentum theory from
the propeller's C_T, C_P, pitch and diameter; the drawn frame's projected areas x C_D 1.1), printed
to three significant digits, the digits a file keeps. ``--check`` exits 1 when a file's numbers
differ from the estimate at those digits (the shipped airframes are checked by the tests the same way).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mjrotor.model.aerodynamics import estimate_aero  # noqa: E402
from mjrotor.model.airframe import load_airframe  # noqa: E402

DIGITS = 3


def rounded(x: float) -> float:
    return float(f"{x:.{DIGITS}g}")


def expected(path: Path) -> dict[str, float]:
    est = estimate_aero(load_airframe(path, allow_infeasible=True))
    rotor = est.rotors[0]
    return {"k_d": rounded(rotor.k_d), "k_z": rounded(rotor.k_z), "c_Dx": rounded(est.c_d[0]),
            "c_Dy": rounded(est.c_d[1]), "c_Dz": rounded(est.c_d[2])}


def differences(path: Path) -> list[str]:
    af = load_airframe(path, allow_infeasible=True)
    want = expected(path)
    have = {"k_d": af.rotors[0].propulsion.k_d, "k_z": af.rotors[0].propulsion.k_z,
            "c_Dx": float(af.drag.quadratic[0]), "c_Dy": float(af.drag.quadratic[1]),
            "c_Dz": float(af.drag.quadratic[2])}
    return [f"{k} {have[k]:.{DIGITS}g} (estimate {want[k]:.{DIGITS}g})" for k in want if rounded(have[k]) != want[k]]


def write(path: Path) -> None:
    """Insert the coefficients after the propulsion section's last line and a drag section before
    ``power:`` (or at the end); refuses a file that has any of them already."""
    lines = path.read_text(encoding="utf-8").splitlines()
    if any(line.lstrip().startswith(("k_d:", "k_z:", "drag:")) for line in lines):
        raise SystemExit(f"{path}: has aerodynamic coefficients already; edit them by hand or --check them")
    want = expected(path)
    af = load_airframe(path, allow_infeasible=True)
    est = estimate_aero(af)
    prop = af.rotors[0].propulsion.propeller
    start = next(i for i, line in enumerate(lines) if line.startswith("propulsion:"))
    end = start + 1
    while end < len(lines) and (lines[end].startswith(" ") or not lines[end].strip()):
        end += 1
    def line(text: str, comment: str) -> str:
        return text.ljust(28) + "# " + comment

    rotor = [
        line(f"  k_d: {want['k_d']:.{DIGITS}g}", f"N/(m/s)/(rad/s): rotor drag (H-force), rigid-blade BEMT of the "
             f"{prop}"),
        line(f"  k_z: {want['k_z']:.{DIGITS}g}", f"N/(m/s)/(rad/s): induced inflow, the {prop}'s BEMT gust response"),
    ]
    drag = [
        line("drag:", "parasitic drag of the frame as drawn: 1/2 rho C_D A, C_D 1.1 (Hoerner)"),
        line(f"  c_Dx: {want['c_Dx']:.{DIGITS}g}", f"N/(m/s)^2; A {est.areas[0] * 1e4:.3g} cm^2 seen from the front"),
        line(f"  c_Dy: {want['c_Dy']:.{DIGITS}g}", f"A {est.areas[1] * 1e4:.3g} cm^2 from the side"),
        line(f"  c_Dz: {want['c_Dz']:.{DIGITS}g}", f"A {est.areas[2] * 1e4:.3g} cm^2 from above"),
    ]
    out = [*lines[:end], *rotor, *drag, *lines[end:]]
    header = next(i for i, line in enumerate(out) if not line.startswith("#")) if out[0].startswith("#") else 0
    note = ["# Aerodynamics (k_d, k_z, drag): estimated, not measured (mjrotor.model.aerodynamics, docs/physics.md):",
            "#   rotor drag and induced inflow by blade-element momentum theory from the propeller's C_T, C_P, pitch",
            "#   and diameter; body drag from the drawn frame's projected areas x C_D 1.1. "
            f"`mjrotor analyze {path.stem} --aero`."]
    out = [*out[:header], *note, *out[header:]]
    path.write_text("\n".join(out) + "\n", encoding="utf-8")
    left = differences(path)
    if left:
        raise SystemExit(f"{path}: written, but it reads back differently: {', '.join(left)}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("files", nargs="+", type=Path)
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="compare each file's coefficients with the estimate")
    mode.add_argument("--write", action="store_true", help="insert the estimate into files that lack it")
    args = parser.parse_args(argv)
    bad = 0
    for path in args.files:
        if args.write:
            write(path)
            print(f"{path}: written")
            continue
        diff = differences(path)
        bad += bool(diff)
        print(f"{path}: {'ok' if not diff else 'differs: ' + ', '.join(diff)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
