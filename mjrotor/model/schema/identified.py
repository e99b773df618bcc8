"""Airframe section ``identified``: what ``mjrotor identify`` found of the log it fitted this airframe to.

The fitted values themselves are the airframe's own fields (propulsion, inertia, drag); this
section says where they come from and carries what a replay of the log needs beyond them: the
base airframe (the nominal model a replay compares with), the thrust coefficient a thrust-only
log's thrust was computed with, and how late the log's actuation is against its IMU.
"""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import Field

from ...util.validation import Num, SpecModel
from .limits import MAX_B

MAX_DELAY_S = 1.0


class IdentifiedSection(SpecModel):
    what: ClassVar[str] = "a mapping with log, base, thrust_reference_b, actuation_delay"

    log: str = Field("", description="The flight log the values were fitted to (its file name).")
    base: str = Field("", description="The base airframe (a shipped name or a path relative to this file): the "
                      "nominal model a replay compares with.")
    thrust_reference_b: Annotated[float, Num(positive=True, unit="N s^2", maximum=MAX_B)] | None = Field(
        None, description="The thrust coefficient a thrust-only log's thrust was computed with, N s^2: each rotor's "
        "speed is read as w^2 = thrust / (N thrust_reference_b)."
    )
    actuation_delay: Annotated[
        float, Num(unit="s", minimum=-MAX_DELAY_S, maximum=MAX_DELAY_S, bounds="a delay within [-1, 1] s")
    ] = Field(0.0, description="How late the log's actuation (thrust, rotor speeds or commands) is against its IMU, "
              "s: a replay of the log reads it that much ahead.")
