"""Coaxial pairs: the lower rotor works in the upper rotor's wake.

Model (one assumption, stated once): the lower rotor of a pair keeps its propeller's static law but
with scaled coefficients, ``b_lower = thrust_factor * b`` and ``d_lower = torque_factor * d``
(eqs. 13-14), the upper rotor being unaffected. The airframe applies these factors to its bottom
rotors (``Rotor.level == "bottom"``) when it is built, so Gamma_B (eq. 16), the MJCF actuators, the
analytic model and every analysis see the same wake penalty; the free-air values stay on
``Propulsion.b_isolated`` / ``d_isolated``. With the factors on b and d, the power penalty follows:
to give the same thrust the lower rotor must spin faster, and its shaft power is d w^3.

Named models (their figures and sources: ``tests/data/coax_models.csv``):

* ``momentum`` (the default model of a ``coax:`` section; a spec without one gets ``none``):
  simple momentum theory with the lower rotor in the fully contracted wake of the upper one, at
  torque balance (equal torque at equal speed, same propeller): the lower rotor gives 0.696 of the
  upper rotor's thrust (Leishman, *Principles of Helicopter Aerodynamics*, 2nd ed.; Leishman &
  Ananthan 2006). A pair of identical props then needs
  ``pair_power_ratio`` = 1.28 times the power of two isolated rotors at the same total thrust
  (the momentum-theory kappa_int); it applies to the whole shaft power since the static b-d law
  lumps induced and profile power.
* ``pair_efficiency_085``: the reference report's recommended pair efficiency 0.85 (induced-power
  interference diluted by profile power, FM 0.45-0.65), as a thrust factor at equal torque.
* ``none``: no interference (rotors far apart).
"""

from __future__ import annotations

from dataclasses import dataclass

MOMENTUM_THRUST_RATIO = 0.696  # lower/upper thrust at torque balance, coax_models.csv


@dataclass(frozen=True)
class CoaxModel:
    """Wake penalty on the lower rotor of a coaxial pair: b and d multipliers."""

    name: str
    thrust_factor: float  # b_lower = thrust_factor * b (free air)
    torque_factor: float = 1.0  # d_lower = torque_factor * d (free air)
    source: str = ""

    @property
    def pair_power_ratio(self) -> float:
        """Shaft power of a pair of identical props at equal speed, against two isolated rotors
        at the same total thrust: (1 + k_Q) / (2 ((1 + k_T) / 2)^1.5)."""
        return pair_power_ratio(self.thrust_factor, self.torque_factor)


def pair_power_ratio(thrust_factor: float, torque_factor: float = 1.0) -> float:
    """(1 + k_Q) / (2 ((1 + k_T)/2)^1.5): P ~ T^1.5 at fixed b, d (eqs. 13-14, P = d w^3)."""
    return (1.0 + torque_factor) / (2.0 * ((1.0 + thrust_factor) / 2.0) ** 1.5)


def thrust_factor_for_pair_efficiency(efficiency: float, torque_factor: float = 1.0) -> float:
    """The thrust factor k_T whose pair power ratio is 1/efficiency (inverse of pair_power_ratio)."""
    return 2.0 * ((1.0 + torque_factor) * efficiency / 2.0) ** (2.0 / 3.0) - 1.0


COAX_MODELS: dict[str, CoaxModel] = {
    "momentum": CoaxModel(
        "momentum",
        MOMENTUM_THRUST_RATIO,
        1.0,
        "simple momentum theory at torque balance, T_lower/T_upper = 0.696 (Leishman; Leishman & Ananthan 2006)",
    ),
    "pair_efficiency_085": CoaxModel(
        "pair_efficiency_085",
        thrust_factor_for_pair_efficiency(0.85),
        1.0,
        "recommended default pair efficiency 0.85 (induced-power interference diluted by profile power), "
        "as a thrust factor at equal torque",
    ),
    "none": CoaxModel("none", 1.0, 1.0, "no interference"),
}
DEFAULT_COAX_MODEL = "momentum"
