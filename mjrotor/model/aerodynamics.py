"""Aerodynamic coefficients estimated from an airframe's propeller and frame (the shipped airframes' numbers).

**Rotor terms** - blade-element momentum theory (BEMT) for a rotor with uniform inflow (Leishman,
*Principles of Helicopter Aerodynamics*, 2nd ed., ch. 3), from the named propeller's own data:
diameter D = 2R, geometric pitch p, and its measured static C_T, C_P (n in rev/s, T = C_T rho n^2 D^4,
P = C_P rho n^3 D^5). In rotor coefficients (T = C_T' rho A (w R)^2, P = C_P' rho A (w R)^3):
C_T' = 4 C_T / pi^3, C_P' = 4 C_P / pi^4, the hover inflow lambda_h = sqrt(C_T'/2), the blade pitch
at 3/4 radius theta = atan(p / (2 pi 0.75 R)), and:

* the lift slope times solidity from C_T' = (sigma a / 2)(theta / 3 - lambda_h / 2):
  sigma a = 2 C_T' / (theta / 3 - lambda_h / 2);
* the profile drag from the power the momentum theory does not explain:
  sigma C_d0 = 8 (C_P' - kappa lambda_h C_T'), kappa = 1.15 (induced-power factor);
* **induced inflow** (``k_z``, the thrust lost per m/s of axial airspeed at the rotor speed w):
  the BEMT gust response with the inflow free, dC_T'/dlambda_c = -(sigma a / 8) / (1 + sigma a /
  (16 lambda_h)), so dT/dV = -k_z w with k_z = rho pi R^3 (sigma a / 8) / (1 + sigma a / (16 lambda_h));
* **rotor drag** (``k_d``, the in-plane H-force per m/s of edgewise airspeed): C_H' = mu (sigma C_d0 / 4
  + sigma a theta lambda_h / 4) for a rigid rotor without flapping, so H = -k_d w v with
  k_d = rho pi R^3 (sigma C_d0 / 4 + sigma a theta lambda_h / 4).

Translational lift (``k_h``) and blade flapping (``k_flap``) are not estimated (0). The rigid-blade
H-force is a lower bound: the rotor drag identified on real multirotors, which includes blade
flapping and bending, is several times larger.

**Body drag** - the parts of the frame as mjrotor draws them (:func:`mjrotor.model.geometry.vehicle_parts`:
hub, arms, motors; the rotor discs are the rotor terms' business), each part's area projected on
the plane normal to each body axis, times a bluff-body drag coefficient C_D = 1.1 (Hoerner,
*Fluid-Dynamic Drag*: 1.05 for a cube face-on, 1.2 for a cylinder in cross-flow):
c_D,k = 1/2 rho C_D A_k. The drawn frame has no battery or canopy, so this too is a lower bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..propulsion.database import get_propeller
from ..util.constants import AIR_DENSITY
from ..util.errors import InputError
from .airframe import Airframe
from .geometry import vehicle_parts

LIFT_SLOPE = 5.73  # 1/rad: only sigma a matters, taken from C_T (kept for the docs' sigma estimate)
INDUCED_POWER_FACTOR = 1.15  # kappa: induced power over the ideal momentum theory's
BLUFF_BODY_CD = 1.1  # Hoerner: 1.05 for a cube face-on, 1.2 for a cylinder in cross-flow
METHOD = ("blade-element momentum theory from the propeller's C_T, C_P, pitch and diameter (rotor drag, induced "
          "inflow); projected frame areas x C_D 1.1 (body drag): mjrotor.model.aerodynamics")


@dataclass(frozen=True)
class RotorAero:
    """BEMT figures of one propeller (rotor coefficients) and the force model's coefficients."""

    propeller: str
    radius: float  # m
    ct: float  # C_T' = T / (rho A (w R)^2)
    cp: float  # C_P' = P / (rho A (w R)^3)
    inflow: float  # lambda_h
    blade_pitch: float  # rad, at 3/4 radius
    sigma_a: float  # solidity times lift slope
    sigma_cd0: float  # solidity times profile drag coefficient
    k_d: float  # N per (m/s) per (rad/s)
    k_z: float  # N per (m/s) per (rad/s)


@dataclass(frozen=True)
class AeroEstimate:
    """The estimated coefficients of an airframe (one ``RotorAero`` per distinct propeller)."""

    rotors: tuple[RotorAero, ...]  # per rotor
    c_d: tuple[float, float, float]  # N/(m/s)^2 along body x, y, z
    areas: tuple[float, float, float]  # m^2 projected frame areas

    def yaml_lines(self) -> list[str]:
        """The lines to paste into an airframe file (one value per coefficient: the mean over rotors)."""
        k_d = float(np.mean([r.k_d for r in self.rotors]))
        k_z = float(np.mean([r.k_z for r in self.rotors]))
        return [
            f"# estimated by {METHOD}",
            "propulsion:",
            f"  k_d: {k_d:.3g}   # N/(m/s)/(rad/s): rotor drag (H-force), rigid-blade BEMT",
            f"  k_z: {k_z:.3g}   # N/(m/s)/(rad/s): induced inflow (axial), BEMT gust response",
            "drag:",
            f"  c_Dx: {self.c_d[0]:.3g}   # N/(m/s)^2: 1/2 rho C_D A, A {self.areas[0] * 1e4:.3g} cm^2",
            f"  c_Dy: {self.c_d[1]:.3g}   # A {self.areas[1] * 1e4:.3g} cm^2",
            f"  c_Dz: {self.c_d[2]:.3g}   # A {self.areas[2] * 1e4:.3g} cm^2",
        ]


def rotor_aero(propeller: str, air_density: float = AIR_DENSITY) -> RotorAero:
    """The BEMT estimate of one propeller of the database (see the module docstring)."""
    prop = get_propeller(propeller)
    radius = 0.5 * prop.diameter
    ct = 4.0 * prop.ct / math.pi**3
    cp = 4.0 * prop.cp / math.pi**4
    inflow = math.sqrt(ct / 2.0)
    theta = math.atan(prop.pitch / (2.0 * math.pi * 0.75 * radius))
    if theta / 3.0 <= inflow / 2.0:
        raise InputError(f"propeller {propeller}: its pitch ({theta:.3f} rad at 3/4 radius) is too low for its C_T "
                         "in blade-element theory; give k_d and k_z yourself")
    sigma_a = 2.0 * ct / (theta / 3.0 - inflow / 2.0)
    sigma_cd0 = max(8.0 * (cp - INDUCED_POWER_FACTOR * inflow * ct), 0.0)
    scale = air_density * math.pi * radius**3
    k_z = scale * (sigma_a / 8.0) / (1.0 + sigma_a / (16.0 * inflow))
    k_d = scale * (sigma_cd0 / 4.0 + sigma_a * theta * inflow / 4.0)
    return RotorAero(prop.name, radius, ct, cp, inflow, theta, sigma_a, sigma_cd0, k_d, k_z)


def projected_areas(airframe: Airframe) -> np.ndarray:
    """(3,) m^2: the drawn frame's parts (hub, nose, arms, motors) projected on the planes normal to body x, y, z."""
    total = np.zeros(3)
    for part in vehicle_parts(airframe):
        if part.name.startswith("disc"):
            continue
        for k in range(3):
            c = abs(float(part.axis[k]))  # the part's axis against body axis k
            s = math.sqrt(max(1.0 - c * c, 0.0))
            if part.kind == "box":
                hx, hy, hz = part.size
                total[k] += 4.0 * (hy * hz, hx * hz, hx * hy)[k]
            elif part.kind == "cylinder":
                r, h = part.size
                total[k] += 4.0 * r * h * s + math.pi * r * r * c
            else:  # capsule of radius r between end centres 2 half_length apart
                r = part.size[0]
                total[k] += 4.0 * r * part.half_length * s + math.pi * r * r
    return total


def estimate_aero(airframe: Airframe, air_density: float = AIR_DENSITY) -> AeroEstimate:
    """The aerodynamic coefficients of ``airframe`` by the module's method; InputError for a rotor
    without a named propeller (its C_T, C_P and pitch are what the estimate needs)."""
    per_rotor = []
    cache: dict[str, RotorAero] = {}
    for i, rotor in enumerate(airframe.rotors):
        name = rotor.propulsion.propeller
        if name is None:
            raise InputError(f"{airframe.source}: rotor {i + 1} has no named propeller (propulsion.propeller): the "
                             "estimate needs its C_T, C_P and pitch")
        if name not in cache:
            cache[name] = rotor_aero(name, air_density)
        per_rotor.append(cache[name])
    areas = projected_areas(airframe)
    c_d = 0.5 * air_density * BLUFF_BODY_CD * areas
    return AeroEstimate(tuple(per_rotor), (float(c_d[0]), float(c_d[1]), float(c_d[2])),
                        (float(areas[0]), float(areas[1]), float(areas[2])))
