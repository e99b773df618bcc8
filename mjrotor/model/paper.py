"""Which force model a flight uses: the full one (aerodynamics on) or the paper's idealised one.

* ``full`` (the default): every term the airframe has coefficients for - rotor drag, induced
  inflow, translational lift, blade flapping (``propulsion.k_d``, ``k_z``, ``k_h``, ``k_flap``),
  body drag (``drag``) and, over a ground, ground effect - so that wind and drag act.
* ``paper``: the rigid body, thrust and drag torque of Kotarski et al. (eqs. 1-20) with the
  motor, gyroscopic and reaction torques of the airframe; no rotor aerodynamics, no body drag,
  no ground effect: the air does not act on the vehicle (a wind is refused).

:func:`with_model` gives the airframe a flight of that model flies (the paper's: its
aerodynamic coefficients zeroed, ``model = "paper"``, which the engines also read for ground
effect), so that every engine, the analytic model and the sweeps follow one switch.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..util.errors import InputError
from .airframe import Airframe, BodyDrag

MODELS = {
    "full": "full aerodynamics (rotor drag, induced inflow, body drag, ground effect: what the airframe gives)",
    "paper": "the paper's idealised model (no rotor aerodynamics, body drag or ground effect: the air does not act)",
}
DEFAULT_MODEL = "full"
ROTOR_AERO = ("k_d", "k_z", "k_h", "k_flap")


def check_model(name: str) -> str:
    """``name`` if it is a model (:data:`MODELS`), else InputError naming them."""
    if name not in MODELS:
        raise InputError(f"unknown model {name!r}; expected one of {', '.join(MODELS)} (full: aerodynamics on, "
                         "paper: the paper's idealised model)")
    return name


def paper_model(airframe: Airframe) -> Airframe:
    """The airframe as the paper models it: rotor aerodynamics and body drag zeroed, no ground effect."""
    rotors = tuple(
        replace(r, propulsion=replace(r.propulsion, k_d=0.0, k_z=0.0, k_h=0.0, k_flap=0.0)) for r in airframe.rotors
    )
    return replace(airframe, rotors=rotors, drag=BodyDrag(), model="paper")


def with_model(airframe: Airframe, model: str) -> Airframe:
    """The airframe a flight of ``model`` flies (``full``: itself; ``paper``: :func:`paper_model`)."""
    check_model(model)
    if model == "paper":
        return airframe if airframe.model == "paper" else paper_model(airframe)
    if airframe.model == "paper":
        raise InputError(f"{airframe.name} was made for the paper's model; load it again for the full model")
    return airframe


def has_aerodynamics(airframe: Airframe) -> bool:
    """Whether any term of the airframe depends on its airspeed (so that a wind acts on it)."""
    rotor = any(getattr(r.propulsion, k) for r in airframe.rotors for k in ROTOR_AERO)
    return rotor or airframe.drag.active


def model_summary(airframe: Airframe) -> dict[str, object]:
    """The model in force for a flight of ``airframe``: its name, in words, and what acts."""
    name = airframe.model
    out: dict[str, object] = {"name": name, "description": MODELS[name]}
    if name == "full":
        props = [r.propulsion for r in airframe.rotors]
        out["rotor_aero"] = {k: float(np.mean([getattr(p, k) for p in props])) for k in ROTOR_AERO}
        out["body_drag"] = {"c_D": airframe.drag.quadratic.tolist(), "linear": airframe.drag.linear.tolist()}
        out["air_acts"] = has_aerodynamics(airframe)
    else:
        out["air_acts"] = False
    return out


def wind_problem(airframe: Airframe) -> str | None:
    """Why a wind would not act on ``airframe`` (None when it would)."""
    if airframe.model == "paper":
        return ("the paper's model (--model paper) has no aerodynamics: the wind would not act; fly the full "
                "model (the default) for a flight in wind")
    if not has_aerodynamics(airframe):
        return (f"{airframe.source} has no aerodynamic coefficients (propulsion k_d, k_z; drag c_Dx, c_Dy, c_Dz), so "
                "the wind would not act on it; add them (`mjrotor analyze AIRFRAME --aero` prints estimates from "
                "its propeller and frame, docs/physics.md) or fly a shipped airframe")
    return None


def check_wind(airframes: list[Airframe] | tuple[Airframe, ...], wind: object | None) -> None:
    """InputError when ``wind`` is given and would not act on one of ``airframes`` (a flight never
    claims a wind that does nothing)."""
    if wind is None:
        return
    for airframe in airframes:
        why = wind_problem(airframe)
        if why is not None:
            raise InputError(f"a wind is given, but {why}")
