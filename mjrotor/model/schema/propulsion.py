"""Airframe sections ``propulsion`` / ``propulsion_bottom`` / ``rotors[i].propulsion`` and ``coax``."""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import Field, model_validator

from ...propulsion.coax import COAX_MODELS
from ...util.validation import Choice, Num, SpecModel, bad
from .common import PropellerName
from .limits import MAX_B, MAX_D, MAX_OMEGA

# b, d, omega_max have no default: a propulsion section (or the one it inherits from) gives them
REQUIRED = ("b", "d", "omega_max")


class PropulsionSpec(SpecModel):
    """Per-rotor propulsion constants (eqs. 13-14): T = b w^2, Q = d w^2.

    A rotor's own ``propulsion`` and ``propulsion_bottom`` inherit every field they do not give
    from ``propulsion``; a named ``propeller`` supplies b and d from the propeller database
    (explicit b, d in the same section override it)."""

    what: ClassVar[str] = "a mapping with b, d, omega_max (and optionally motor_time_constant, rotor_inertia)"

    propeller: PropellerName | None = Field(
        None, description="Name in the propeller database (assets/propellers.yaml)."
    )
    b: Annotated[float, Num(positive=True, unit="N s^2, thrust = b w^2", maximum=MAX_B)] | None = Field(
        None, description="Thrust coefficient, N s^2 (thrust = b omega^2, eq. 13)."
    )
    d: Annotated[float, Num(nonnegative=True, unit="N m s^2, drag torque = d w^2", maximum=MAX_D)] | None = Field(
        None, description="Drag-torque coefficient, N m s^2 (torque = d omega^2, eq. 14)."
    )
    omega_max: Annotated[float, Num(positive=True, unit="rad/s", maximum=MAX_OMEGA)] | None = Field(
        None, description="Largest rotor speed, rad/s (the actuator's ctrlrange is [0, omega_max^2])."
    )
    motor_time_constant: Annotated[float, Num(nonnegative=True, unit="s", maximum=10.0)] = Field(
        0.0, description="First-order lag of omega^2, s (0: none)."
    )
    rotor_inertia: Annotated[float, Num(nonnegative=True, unit="kg m^2", maximum=1e3)] = Field(
        0.0, description="J_TP of propeller + motor bell about the spin axis, kg m^2 (gyroscopic torque)."
    )


class CoaxSection(SpecModel):
    """Wake penalty on the lower rotor of each coaxial pair (mjrotor.propulsion.coax): its b and d
    are multiplied by thrust_factor and torque_factor. Without this section a coaxial airframe has
    no penalty (the geometric PX4 Gamma_B); a section without a model is momentum theory."""

    what: ClassVar[str] = "a mapping with model or thrust_factor/torque_factor"

    model: Annotated[str, Choice(tuple(COAX_MODELS), noun="coax model")] | None = Field(
        None, description="Named wake model (mjrotor.propulsion.coax): " + ", ".join(COAX_MODELS)
    )
    thrust_factor: Annotated[
        float,
        Num(
            positive=True,
            unit="lower-rotor b multiplier, <= 1",
            maximum=1.0,
            bounds="a factor in (0, 1] (the wake cannot add thrust)",
        ),
    ] | None = Field(None, description="Lower-rotor b multiplier in (0, 1] (overrides the model's).")
    torque_factor: Annotated[
        float, Num(positive=True, unit="lower-rotor d multiplier, <= 2", maximum=2.0, bounds="a factor in (0, 2]")
    ] | None = Field(None, description="Lower-rotor d multiplier in (0, 2] (overrides the model's).")

    @model_validator(mode="after")
    def _known(self) -> CoaxSection:
        if self.model is not None and self.model not in COAX_MODELS:  # pragma: no cover - Choice checks it
            raise bad(f"unknown coax model {self.model!r}", "model")
        return self
