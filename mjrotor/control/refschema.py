"""The schema of reference YAML files (mjrotor.control.refspec), declared once: one model per kind."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

from pydantic import Field, TypeAdapter, field_validator

from ..util.validation import Num, SpecModel, Vec, bad

POSITION = Vec(3, unit="m, E-frame")
ANGLE = Num(unit="deg", minimum=-1e6, maximum=1e6)


class HoldSpec(SpecModel):
    """Hold a position and heading."""

    what: ClassVar[str] = "a reference mapping (kind: hold, position, yaw_deg)"

    kind: Literal["hold"]
    position: Annotated[tuple[float, float, float], POSITION] = Field(
        description="Position to hold, m (E-frame, Z up)."
    )
    yaw_deg: Annotated[float, ANGLE] = Field(0.0, description="Heading, deg.")


class Figure8Spec(SpecModel):
    """A figure eight: x = size sin phi, y = size/2 sin 2 phi about ``center``."""

    what: ClassVar[str] = "a reference mapping (kind: figure8, center, size, period, ...)"

    kind: Literal["figure8"]
    center: Annotated[tuple[float, float, float], POSITION] = Field(description="Centre of the figure, m (E-frame).")
    size: Annotated[float, Num(positive=True, unit="m", maximum=1e4)] = Field(1.0, description="Half-width, m.")
    period: Annotated[float, Num(positive=True, unit="s per lap", maximum=1e5)] = Field(5.0, description="s per lap.")
    laps: Annotated[float, Num(positive=True, maximum=1e4)] = Field(1.0, description="Number of laps.")
    ramp: Annotated[float, Num(positive=True, unit="s", maximum=1e5)] = Field(
        2.0, description="Time to speed up (and to slow down at the end), s."
    )
    yaw_deg: Annotated[float, ANGLE] = Field(0.0, description="Heading, deg.")


class WaypointSpec(SpecModel):
    what: ClassVar[str] = "a waypoint mapping {position: [x, y, z], ...}"

    position: Annotated[tuple[float, float, float], POSITION] = Field(description="Waypoint, m (E-frame).")
    yaw_deg: Annotated[float, ANGLE] = Field(0.0, description="Heading at the waypoint, deg.")
    duration: Annotated[float, Num(positive=True, unit="s", maximum=1e6)] | None = Field(
        None, description="Time from the previous point, s (default: distance / speed)."
    )
    hold: Annotated[float, Num(nonnegative=True, unit="s", maximum=1e6)] = Field(
        0.0, description="Time to hold at the waypoint, s."
    )


class WaypointsSpec(SpecModel):
    """Minimum-jerk segments, rest to rest, from where the vehicle is through each waypoint."""

    what: ClassVar[str] = "a reference mapping (kind: waypoints, speed, waypoints, ...)"

    kind: Literal["waypoints"]
    speed: Annotated[float, Num(positive=True, unit="m/s", maximum=1e3)] = Field(
        1.0, description="Mean speed of segments that give no duration, m/s."
    )
    start_yaw_deg: Annotated[float, ANGLE] | None = Field(
        None, description="Heading at the start (default: the vehicle's)."
    )
    waypoints: list[WaypointSpec] = Field(description="The waypoints, in order.")

    @field_validator("waypoints", mode="before")
    @classmethod
    def _non_empty(cls, value: Any) -> Any:
        if not isinstance(value, list) or not value:
            raise bad("expected a non-empty list of waypoints ({position: [x, y, z], ...})")
        if len(value) > 100_000:
            raise bad(f"{len(value)} waypoints: at most 100000 are allowed")
        return value


KINDS = {"hold": HoldSpec, "waypoints": WaypointsSpec, "figure8": Figure8Spec}
ReferenceSpec = Annotated[HoldSpec | WaypointsSpec | Figure8Spec, Field(discriminator="kind")]


def reference_json_schema() -> dict[str, Any]:
    """JSON Schema of a reference file (one of the kinds, told apart by ``kind``)."""
    return TypeAdapter(ReferenceSpec).json_schema(mode="validation")
