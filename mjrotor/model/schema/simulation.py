"""Airframe sections ``simulation`` (MuJoCo settings) and ``drag`` (linear body drag)."""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import Field

from ...util.validation import Choice, Flag, Num, SpecModel, Vec
from .limits import MAX_TIMESTEP, MIN_TIMESTEP

INTEGRATORS = ("rk4", "euler", "implicitfast")


class SimulationSection(SpecModel):
    what: ClassVar[str] = "a mapping with timestep, integrator, ground"

    timestep: Annotated[
        float,
        Num(
            positive=True,
            unit="s",
            minimum=MIN_TIMESTEP,
            maximum=MAX_TIMESTEP,
            bounds=f"a timestep in [{MIN_TIMESTEP:g}, {MAX_TIMESTEP:g}] s",
            reason="longer is too long for a multirotor; shorter makes a second of flight over a million steps",
        ),
    ] = Field(0.001, description="MuJoCo time step, s.")
    integrator: Annotated[str, Choice(INTEGRATORS, noun="integrator")] = Field(
        "rk4", description="MuJoCo integrator: rk4 (4th order), euler, implicitfast (1st order)."
    )
    ground: Annotated[bool, Flag()] = Field(
        True,
        description="The world has a ground plane at z = 0 with contacts, where a scenario starts on the ground "
        "(take-off, landing); false: free flight, no ground (the paper's analyses).",
    )


class DragSection(SpecModel):
    """Body drag against the air, body frame: F = -(linear + |v_a| c_D) v_a, T = -angular w^B, with
    v_a = R^T (xi_dot - wind) the air-relative velocity and c_D = diag(c_Dx, c_Dy, c_Dz) RotorPy's
    parasitic drag."""

    what: ClassVar[str] = "a mapping with linear, angular, c_Dx, c_Dy, c_Dz"

    linear: Annotated[tuple[float, float, float], Vec(3, unit="N s/m, body frame", nonnegative=True)] = Field(
        (0.0, 0.0, 0.0), description="Linear drag coefficients along body x, y, z, N s/m."
    )
    angular: Annotated[tuple[float, float, float], Vec(3, unit="N m s/rad, body frame", nonnegative=True)] = Field(
        (0.0, 0.0, 0.0), description="Angular drag coefficients about body x, y, z, N m s/rad."
    )
    c_Dx: Annotated[float, Num(nonnegative=True, unit="N s^2/m^2, parasitic drag", maximum=1e3)] = Field(
        0.0, description="Quadratic (parasitic) drag along body x, N per (m/s)^2 (RotorPy's c_Dx)."
    )
    c_Dy: Annotated[float, Num(nonnegative=True, unit="N s^2/m^2, parasitic drag", maximum=1e3)] = Field(
        0.0, description="Quadratic (parasitic) drag along body y, N per (m/s)^2."
    )
    c_Dz: Annotated[float, Num(nonnegative=True, unit="N s^2/m^2, parasitic drag", maximum=1e3)] = Field(
        0.0, description="Quadratic (parasitic) drag along body z, N per (m/s)^2."
    )
