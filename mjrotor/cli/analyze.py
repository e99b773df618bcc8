"""``mjrotor analyze``: design analyses of an airframe (hover, power, autonomy, T/W, payload, agility).

    mjrotor analyze h6                                  # or: python -m mjrotor.analyze h6
    mjrotor analyze x4 --prop 5040_2 --json
    mjrotor analyze y6 --prop 5030_2 --prop-bottom 5040_2 --coax momentum
    mjrotor analyze x4 --simulate       # also fly the hover until the battery ends it
    mjrotor analyze my.yaml --aero      # rotor drag, induced inflow, body drag estimated, as YAML to paste

``--prop`` puts that propeller on every rotor (``--prop-bottom`` on the bottom rotors of coaxial
pairs); ``--coax`` picks the wake model of coaxial pairs. Bad input prints one line, exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from ..model.airframe import load_airframe
from ..performance.design import DEFAULT_MIN_THRUST_TO_WEIGHT, analyze, with_coax, with_propeller
from ..propulsion.coax import COAX_MODELS
from ..util.errors import InputError
from ..util.jsonable import jsonable
from ..util.progress import progress_bar
from .args import positive_number
from .exits import EPILOG, EXIT_OK, run_command


def build_parser(prog: str = "python -m mjrotor.analyze") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=(__doc__ or "").splitlines()[0], epilog=EPILOG)
    parser.add_argument("airframe", help="shipped airframe name (h6) or path to a YAML file")
    parser.add_argument("--prop", help="propeller (database name) for every rotor, e.g. 5040_2")
    parser.add_argument("--prop-bottom", help="propeller for the bottom rotors of coaxial pairs")
    parser.add_argument("--coax", choices=sorted(COAX_MODELS), help="wake model of coaxial pairs")
    parser.add_argument(
        "--min-tw",
        type=positive_number,
        default=DEFAULT_MIN_THRUST_TO_WEIGHT,
        help=f"minimum thrust-to-weight for the payload figure (default {DEFAULT_MIN_THRUST_TO_WEIGHT:g})",
    )
    parser.add_argument("--aero", action="store_true",
                        help="print the aerodynamic coefficients (k_d, k_z, c_D) estimated from the airframe's "
                        "propeller and frame, as lines to paste into it (docs/physics.md)")
    parser.add_argument("--allow-infeasible", action="store_true",
                        help="analyse an airframe that cannot hover or hold its yaw (refused otherwise)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument(
        "--simulate",
        action="store_true",
        help="also fly the hover in MuJoCo until the battery ends it, and compare with the analytic autonomy",
    )
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "python -m mjrotor.analyze") -> int:
    """The analyze command; returns the exit status."""
    return run_command(build_parser(prog), argv, _analyze)


def _analyze(args: argparse.Namespace) -> int:
    af = load_airframe(args.airframe, allow_infeasible=args.allow_infeasible)
    if args.aero:
        from ..model.aerodynamics import estimate_aero

        est = estimate_aero(af)
        if args.json:
            print(json.dumps(jsonable({"k_d": [r.k_d for r in est.rotors], "k_z": [r.k_z for r in est.rotors],
                                       "c_D": est.c_d, "areas_m2": est.areas}), allow_nan=False))
        else:
            print("\n".join(est.yaml_lines()))
        return EXIT_OK
    if args.prop or args.prop_bottom:
        top = args.prop or next(
            (r.propulsion.propeller for r in af.rotors if r.level != "bottom" and r.propulsion.propeller), None
        )
        if top is None:
            raise InputError("--prop-bottom needs --prop: this airframe names no propeller")
        af = with_propeller(af, top, args.prop_bottom)
    if args.coax:
        af = with_coax(af, args.coax)
    try:
        result = analyze(af, args.min_tw)
    except ValueError as exc:  # hover needs a negative w^2 on some rotor: the airframe cannot be analysed
        raise InputError(str(exc)) from None
    endurance = None
    if args.simulate:
        from ..performance.endurance import simulate_hover_endurance

        if not result.hover.feasible:
            raise InputError(f"--simulate: {af.name} cannot hover (its rotors cannot lift its weight)")
        with progress_bar("simulated hover", unit="s") as report:
            endurance = simulate_hover_endurance(af, progress=report)
    if args.json:
        out = result.to_dict()
        if endurance is not None:
            out["simulated_autonomy_s"] = endurance.time
            out["simulated_autonomy_end"] = endurance.reason
            out["simulated_vs_analytic"] = endurance.relative_difference
        print(json.dumps(jsonable(out), indent=2, allow_nan=False))
    else:
        print(result.describe())
        if endurance is not None:
            print(
                f"simulated hover (MuJoCo, battery every 0.1 s): {endurance.time / 60:.2f} min, ended by "
                f"{endurance.reason}; {100 * endurance.relative_difference:+.2f} % against the analytic "
                f"{endurance.analytic.time / 60:.2f} min ({endurance.physics_steps} physics steps)"
            )
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
