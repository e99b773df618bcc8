"""The ``wind`` section of a sweep scenario or a wind file (``mjrotor run --wind FILE.yaml``).

    mean: [3.0, 0.0, 0.0]                          # m/s, E-frame
    steps: [{time: 2.0, velocity: [0, 2, 0]}]      # added from their time on
    ramps: [{start: 1.0, duration: 2.0, velocity: [1, 0, 0]}]   # 0 -> velocity over the ramp, then held
    gusts: [{start: 3.0, duration: 1.0, velocity: [0, 4, 0]}]   # 1 - cos, peak in the middle
    turbulence: {level: moderate, altitude: 10.0}  # Dryden (MIL-F-8785C), seeded by the run's seed
    shear: {exponent: 0.14, reference_height: 10.0}

Data only: :func:`mjrotor.physics.wind.wind_from_spec` builds the wind.
"""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import Field

from ...util.validation import Choice, Num, SpecModel, Vec

DRYDEN_LEVELS = ("light", "moderate", "severe")
Velocity = Annotated[tuple[float, float, float], Vec(3, unit="m/s, E-frame")]
Seconds = Annotated[float, Num(nonnegative=True, unit="s", maximum=1e7)]
Duration = Annotated[float, Num(positive=True, unit="s", maximum=1e7)]


class WindStep(SpecModel):
    what: ClassVar[str] = "a step {time, velocity}"
    time: Seconds = Field(description="When the step comes, s.")
    velocity: Velocity = Field(description="Added from then on, m/s (E-frame).")


class WindRamp(SpecModel):
    what: ClassVar[str] = "a ramp {start, duration, velocity}"
    start: Seconds = Field(description="When the ramp starts, s.")
    duration: Duration = Field(description="How long it rises, s.")
    velocity: Velocity = Field(description="Reached at start + duration, then held, m/s (E-frame).")


class WindGust(SpecModel):
    what: ClassVar[str] = "a gust {start, duration, velocity}"
    start: Seconds = Field(description="When the gust starts, s.")
    duration: Duration = Field(description="How long it lasts, s (1 - cos: 0, peak in the middle, 0).")
    velocity: Velocity = Field(description="Peak velocity, m/s (E-frame).")


class Turbulence(SpecModel):
    what: ClassVar[str] = "a Dryden turbulence {level, altitude, airspeed}"
    level: Annotated[str, Choice(DRYDEN_LEVELS, noun="Dryden turbulence level")] = Field(
        "moderate", description="MIL-F-8785C level: the wind speed at 20 ft is 15, 30, 45 kt."
    )
    altitude: Annotated[float, Num(positive=True, unit="m", maximum=1e4)] = Field(
        10.0, description="Height the scale lengths and intensities are taken at, m (low altitude: 3-300 m)."
    )
    airspeed: Annotated[float, Num(positive=True, unit="m/s", maximum=1e3)] | None = Field(
        None, description="Speed at which the frozen field passes the vehicle, m/s (default: the level's W20)."
    )


class Shear(SpecModel):
    what: ClassVar[str] = "a power-law shear {exponent, reference_height}"
    exponent: Annotated[float, Num(unit="", minimum=-1.0, maximum=1.0)] = Field(
        0.14, description="alpha of w(z) = w (z / z_ref)^alpha (about 0.14 over open ground)."
    )
    reference_height: Annotated[float, Num(positive=True, unit="m", maximum=1e4)] = Field(
        10.0, description="z_ref, m: the height the wind above holds at."
    )


class WindSpec(SpecModel):
    """The air's velocity: the sum of the parts, scaled by the shear law."""

    what: ClassVar[str] = "a wind mapping (mean, steps, ramps, gusts, turbulence, shear)"
    mean: Velocity = Field((0.0, 0.0, 0.0), description="Constant wind, m/s (E-frame).")
    steps: list[WindStep] = Field(default_factory=list, description="Steps added from their time on.")
    ramps: list[WindRamp] = Field(default_factory=list, description="Linear rises, then held.")
    gusts: list[WindGust] = Field(default_factory=list, description="1 - cos gusts.")
    turbulence: Turbulence | None = Field(None, description="Dryden turbulence (seeded by the run's seed).")
    shear: Shear | None = Field(None, description="Height profile (default: uniform).")
