"""Inertia of the shipped airframes from a stated component model (the numbers in airframes/*.yaml).

Model (micro indoor frames with 5-inch propellers): a central box (flight controller, ESCs,
battery) of the remaining mass and size 0.09 x 0.06 x 0.04 m at the COG; each arm a thin rod of
0.010 kg from the centre to the rotor; each motor + propeller a point mass of 0.035 kg at the
rotor position. Prints [Ixx, Iyy, Izz] about the COG in kg m^2.

    python scripts/airframe_inertia.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mjrotor.model.airframe import load_airframe, shipped_airframes  # noqa: E402

MOTOR_KG, ARM_KG, BOX = 0.035, 0.010, (0.09, 0.06, 0.04)


def component_inertia(mass: float, positions: np.ndarray) -> np.ndarray:
    n = len(positions)
    core = mass - n * (MOTOR_KG + ARM_KG)
    a, b, c = BOX
    inertia = core / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    for p in positions:
        r2 = p @ p
        inertia += MOTOR_KG * (r2 * np.eye(3) - np.outer(p, p))
        q = np.array([p[0], p[1], 0.0])  # rod from the centre to the rotor, I = m L^2 / 3 about its end
        inertia += ARM_KG / 3.0 * ((q @ q) * np.eye(3) - np.outer(q, q))
    return inertia


if __name__ == "__main__":
    for name in shipped_airframes():
        af = load_airframe(name)
        I = component_inertia(af.mass, af.positions)
        print(f"{name:12s} mass {af.mass:.3f} kg  inertia [{I[0, 0]:.4e}, {I[1, 1]:.4e}, {I[2, 2]:.4e}]")
