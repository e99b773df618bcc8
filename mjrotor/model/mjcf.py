"""Airframe -> MJCF text, and the MuJoCo model built from it.

The model is built with ``mujoco.MjSpec`` (:mod:`mjrotor.model.spec`: one free body ``vehicle``
with an explicit inertial at the COG, one site and one ``general`` actuator per rotor with
``gear = "0 0 b 0 0 P_i d"`` so that ctrl = w_i^2 gives exactly CAS column i (eq. 16), the drawn
parts and the landing gear, all massless). The text is that spec written by the exact writer
(:mod:`mjrotor.model.xmlwriter`: floats with ``repr``), so the file holds the airframe's numbers
to the last bit; ``MjSpec.to_xml`` would round them to 6 significant digits.

    mjrotor mjcf h6 -o h6.xml            # the command line: mjrotor.cli.mjcf
    mjrotor mjcf h6 --ground -o h6.xml   # with a ground plane and contacts on
"""

from __future__ import annotations

import mujoco

from ..util.errors import AirframeError
from .airframe import Airframe
from .spec import (
    MAGIC,
    MJ_INTEGRATORS,
    MOTOR_DYNPRM,
    MOTOR_OFF,
    NUMERIC_NAME,
    ROOT_JOINT,
    VEHICLE_BODY,
    compile_spec,
    motor_dynprm,
    rotor_site_name,
    world_spec,
    world_spec_and_children,
)
from .xmlwriter import write_mjcf

__all__ = [
    "MAGIC",
    "MJ_INTEGRATORS",
    "MOTOR_DYNPRM",
    "MOTOR_OFF",
    "NUMERIC_NAME",
    "ROOT_JOINT",
    "VEHICLE_BODY",
    "build_model",
    "compile_mjcf",
    "motor_dynprm",
    "rotor_site_name",
    "to_mjcf",
]


def _ground_height(ground: bool | float | None) -> float | None:
    if ground is None or ground is False:
        return None
    return 0.0 if ground is True else float(ground)


def to_mjcf(
    airframe: Airframe,
    *,
    integrator: str | None = None,
    timestep: float | None = None,
    ground: bool | float | None = None,
    contacts: bool = True,
    engine: tuple[int, int] | None = None,
) -> str:
    """MJCF text of the airframe (settings default to the airframe's ``simulation`` block), exact.

    ``ground``: True (or a height, m) adds a ground plane with contacts on (``contacts=False``:
    drawn only); None or False: the vehicle alone, contacts off. A standalone model by default:
    the motor on w, which plain MuJoCo cannot express, is written as MuJoCo's first-order filter
    on w^2 with the mean of the spin-up and spin-down constants (a comment says so).
    ``engine=(numeric_size, nuserdata)`` writes the model mjrotor's engine runs instead (see
    :func:`mjrotor.model.spec.vehicle_spec`)."""
    spec, children = world_spec_and_children(
        airframe, ground=_ground_height(ground), contacts=contacts, integrator=integrator, timestep=timestep,
        engine=engine,
    )
    return write_mjcf(spec, children)


def build_model(
    airframe: Airframe,
    *,
    integrator: str | None = None,
    timestep: float | None = None,
    ground: bool | float | None = None,
    contacts: bool = True,
    engine: tuple[int, int] | None = None,
) -> mujoco.MjModel:
    """The compiled MuJoCo model of the airframe (see :func:`to_mjcf` for the settings), compiled
    from its MjSpec. The airframe schema makes every check MuJoCo's compiler makes first, with the
    field path; should the compiler still refuse the model, that is an AirframeError naming the file."""
    spec = world_spec(
        airframe, ground=_ground_height(ground), contacts=contacts, integrator=integrator, timestep=timestep,
        engine=engine,
    )
    return compile_spec(spec, airframe)


def compile_mjcf(text: str, airframe: Airframe) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_string(text)
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise AirframeError(f"MuJoCo's compiler refuses the model: {first[:300]}", source=airframe.source) from None
