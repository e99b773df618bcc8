"""One rotor of an explicit ``rotors`` list."""

from __future__ import annotations

import math
from typing import Annotated, ClassVar

from pydantic import Field, model_validator

from ...util.validation import Choice, Num, SpecModel, Vec, bad
from .common import Name
from .limits import MAX_LENGTH
from .propulsion import PropulsionSpec

SPINS = {"cw": 1, "ccw": -1}
LEVELS = ("mid", "top", "bottom")


class RotorSpec(SpecModel):
    """A rotor at ``position`` (or ``angle_deg`` + ``arm`` + ``z``), with its spin and thrust axis
    (``axis``, or ``tilt_deg`` about its arm; default straight up)."""

    what: ClassVar[str] = "a rotor mapping (position or angle_deg + arm, spin)"

    name: Name | None = Field(None, description="Actuator name (default rotor<i>).")
    position: Annotated[tuple[float, float, float], Vec(3, unit="m, FLU relative to the COG")] | None = Field(
        None, description="Rotor centre relative to the COG, body frame FLU, m."
    )
    angle_deg: Annotated[
        float, Num(unit="deg, counter-clockwise from the nose (FLU), or give 'position'", minimum=-3600, maximum=3600)
    ] | None = Field(None, description="Azimuth counter-clockwise from the nose (chi_i of eq. 12), deg.")
    arm: Annotated[float, Num(positive=True, unit="m", maximum=MAX_LENGTH)] | None = Field(
        None, description="Distance from the COG in the x-y plane, m."
    )
    z: Annotated[float, Num(unit="m", minimum=-MAX_LENGTH, maximum=MAX_LENGTH)] = Field(
        0.0, description="Height above the COG (with angle_deg + arm), m."
    )
    spin: Annotated[str, Choice(tuple(SPINS))] = Field(description="cw (P = +1) or ccw (P = -1), seen from above.")
    axis: Annotated[tuple[float, float, float], Vec(3, unit="unit vector, FLU")] | None = Field(
        None, description="Thrust axis, a unit vector with a positive z component, body frame."
    )
    tilt_deg: Annotated[float, Num(unit="deg, rotation of the axis about the arm")] = Field(
        0.0, description="Rotation of the thrust axis about the rotor's arm, |tilt| < 90 deg."
    )
    level: Annotated[str, Choice(LEVELS, hint=" (coaxial pairs: top/bottom)")] = Field(
        "mid", description="Coaxial pairs: top or bottom (bottom rotors get propulsion_bottom and the coax penalty)."
    )
    propulsion: PropulsionSpec | None = Field(None, description="This rotor's own propulsion (over the airframe's).")

    @model_validator(mode="after")
    def _consistent(self) -> RotorSpec:
        if self.position is not None:
            for key in ("angle_deg", "arm"):
                if self.given(key):
                    raise bad("give either 'position' or 'angle_deg' + 'arm', not both", key)
            if self.given("z"):
                raise bad("give the height in 'position' (z goes with angle_deg + arm)", "z")
            if max(abs(c) for c in self.position) > MAX_LENGTH:
                raise bad(f"expected coordinates within +-{MAX_LENGTH:g} m, got {list(self.position)}", "position")
        else:
            angle = "a number (deg, counter-clockwise from the nose (FLU), or give 'position')"
            for key, unit in (("angle_deg", angle), ("arm", "a positive number (m)")):
                if getattr(self, key) is None:
                    raise bad(f"missing; expected {unit}", key)
        if self.axis is not None and self.given("tilt_deg"):
            raise bad("give either 'axis' or 'tilt_deg', not both", "tilt_deg")
        if self.axis is not None:
            norm = math.sqrt(sum(c * c for c in self.axis))
            if abs(norm - 1.0) > 1e-6:
                raise bad(f"expected a unit vector, got length {norm:.6g}", "axis")
            if self.axis[2] <= 0:
                raise bad("the thrust axis must point upwards (positive z component)", "axis")
        if abs(self.tilt_deg) >= 90:
            raise bad(f"expected |tilt_deg| < 90, got {self.tilt_deg}", "tilt_deg")
        return self
