"""Airframe sections ``propulsion`` / ``propulsion_bottom`` / ``rotors[i].propulsion`` and ``coax``."""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import Field, model_validator

from ...propulsion.coax import COAX_MODELS
from ...util.validation import Choice, Num, SpecModel, bad
from .common import PropellerName
from .limits import MAX_B, MAX_D, MAX_LENGTH, MAX_OMEGA

# b, d, omega_max have no default: a propulsion section (or the one it inherits from) gives them
REQUIRED = ("b", "d", "omega_max")
MOTOR_MODELS = ("omega", "omega2")
# every field a rotor's section inherits from the section above it
INHERITED = (
    "b", "d", "omega_max", "motor_model", "motor_time_constant", "motor_time_constant_up",
    "motor_time_constant_down", "omega_min", "slew_rate", "rotor_inertia", "radius", "k_d", "k_z", "k_h", "k_flap",
)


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
    motor_model: Annotated[str, Choice(MOTOR_MODELS, noun="motor model")] = Field(
        "omega",
        description="omega: first-order lag of omega (spin-up and spin-down constants, idle speed, slew limit) with "
        "the reaction torque of accelerating the rotor; omega2: the paper's first-order lag of omega^2.",
    )
    motor_time_constant: Annotated[float, Num(nonnegative=True, unit="s", maximum=10.0)] = Field(
        0.0, description="First-order motor lag, s (0: none); both ways unless the up/down constants are given."
    )
    motor_time_constant_up: Annotated[float, Num(positive=True, unit="s", maximum=10.0)] | None = Field(
        None, description="Spin-up time constant, s (motor_model omega; default: motor_time_constant)."
    )
    motor_time_constant_down: Annotated[float, Num(positive=True, unit="s", maximum=10.0)] | None = Field(
        None, description="Spin-down time constant, s (motor_model omega; default: motor_time_constant)."
    )
    omega_min: Annotated[float, Num(nonnegative=True, unit="rad/s, idle speed", maximum=MAX_OMEGA)] = Field(
        0.0, description="Idle speed of an armed motor, rad/s (a command of 0 stops the motor)."
    )
    slew_rate: Annotated[float, Num(nonnegative=True, unit="rad/s^2 (0: no limit)", maximum=1e9)] = Field(
        0.0, description="Largest |d omega/dt| of the motor, rad/s^2 (0: no limit; motor_model omega)."
    )
    rotor_inertia: Annotated[float, Num(nonnegative=True, unit="kg m^2", maximum=1e3)] = Field(
        0.0, description="J_TP of propeller + motor bell about the spin axis, kg m^2 (gyroscopic torque)."
    )
    radius: Annotated[float, Num(positive=True, unit="m, propeller radius", maximum=MAX_LENGTH)] | None = Field(
        None, description="Propeller radius, m (ground effect); default: the named propeller's, else the drawn disc's."
    )
    k_d: Annotated[float, Num(nonnegative=True, unit="N/(m/s)/(rad/s), rotor drag", maximum=1.0)] = Field(
        0.0, description="Rotor drag (H-force) coefficient: H = -omega k_d v_perp, N per (m/s) per (rad/s) (RotorPy)."
    )
    k_z: Annotated[float, Num(nonnegative=True, unit="N/(m/s)/(rad/s), induced inflow", maximum=1.0)] = Field(
        0.0, description="Induced-inflow coefficient: axial force -omega k_z v_axial, N per (m/s) per (rad/s)."
    )
    k_h: Annotated[float, Num(nonnegative=True, unit="N/(m/s)^2, translational lift", maximum=100.0)] = Field(
        0.0, description="Translational lift: k_h |v_perp|^2 along the rotor axis, N per (m/s)^2 (RotorPy)."
    )
    k_flap: Annotated[float, Num(nonnegative=True, unit="N m/(m/s)/(rad/s), flapping", maximum=1.0)] = Field(
        0.0, description="Blade-flapping moment: -k_flap omega (v x a), N m per (m/s) per (rad/s) (RotorPy)."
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
