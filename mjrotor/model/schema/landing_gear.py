"""Airframe section ``landing_gear``: the collision geometry the vehicle stands on.

The gear, the arms, the hub and the rotor discs are the vehicle's collision geometry
(:mod:`mjrotor.model.collision`); they add no mass (the airframe's mass and inertia are the
vehicle's). Sizes left out follow from the frame: see :func:`mjrotor.model.collision.landing_gear`.
"""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import Field

from ...util.validation import Choice, Int, Num, SpecModel
from .limits import MAX_LENGTH

GEAR_TYPES = ("legs", "skids", "points")


class LandingGearSection(SpecModel):
    what: ClassVar[str] = "a mapping with type, count, height, spread, length, radius, friction, time_constant"

    type: Annotated[str, Choice(GEAR_TYPES, noun="landing gear type")] = Field(
        "legs",
        description="legs: struts from the hub to a foot each; skids: two tubes along body x on struts; "
        "points: feet only (spheres).",
    )
    count: Annotated[int, Int("a whole number of legs from 3 to 16", minimum=3, maximum=16)] = Field(
        4, description="legs and points: how many feet, evenly spaced in azimuth between the arms."
    )
    height: Annotated[float, Num(positive=True, unit="m, COG to the bottom of the feet", maximum=MAX_LENGTH)] | None = (
        Field(None, description="Distance from the COG down to the ground contact, m (default: below every part of "
              "the frame by a quarter of the arm).")
    )
    spread: Annotated[float, Num(positive=True, unit="m, horizontal distance of a foot", maximum=MAX_LENGTH)] | None = (
        Field(None, description="Horizontal distance from the COG's vertical to each foot (skids: to each skid), m "
              "(default: 0.6 of the arm).")
    )
    length: Annotated[float, Num(positive=True, unit="m, half length of a skid", maximum=MAX_LENGTH)] | None = Field(
        None, description="skids: half length of each skid along body x, m (default: the spread)."
    )
    radius: Annotated[float, Num(positive=True, unit="m, foot or tube radius", maximum=MAX_LENGTH)] | None = Field(
        None, description="Radius of the feet, struts and skid tubes, m (default: 0.04 of the arm, at least 3 mm)."
    )
    friction: Annotated[float, Num(nonnegative=True, unit="sliding friction coefficient", maximum=10.0)] = Field(
        1.0, description="Sliding friction coefficient of the vehicle's contacts."
    )
    time_constant: Annotated[
        float,
        Num(positive=True, unit="s, contact stiffness (MuJoCo solref)", maximum=1.0,
            reason="MuJoCo's contact time constant; it must be at least twice the timestep"),
    ] = Field(0.005, description="Contact time constant (MuJoCo solref), s: smaller is stiffer; >= 2 timesteps.")
    damping_ratio: Annotated[float, Num(positive=True, unit="contact damping ratio", maximum=10.0)] = Field(
        1.0, description="Contact damping ratio (MuJoCo solref): 1 is critical."
    )
