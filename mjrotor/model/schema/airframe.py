"""The airframe spec: the top-level mapping of an airframe YAML file.

Adding a section: write its model (a :class:`~mjrotor.util.validation.SpecModel` subclass, one
per section, with its fields' types, ranges, units, defaults and docs) in a module of this
package and add ONE field for it to :class:`AirframeSpec` below. Validation, defaults, the error
messages, the JSON Schema (``mjrotor schema airframe``, ``schemas/airframe.schema.json``) and the
sweep's field paths (``mjrotor.sweep.paths``) all follow from that; the builder
(:func:`mjrotor.airframe.parse_airframe`) turns the validated section into its runtime object.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

from pydantic import Field, field_validator, model_validator

from ...util.errors import InputError
from ...util.validation import Choice, Num, SpecModel, bad
from ..layouts import ALIASES, COAXIAL, LAYOUTS, resolve_layout
from .common import InertiaTensor, Name
from .energy import BatterySection, PowerSection
from .identified import IdentifiedSection
from .landing_gear import LandingGearSection
from .limits import MAX_LENGTH, MAX_MASS, MJ_MINVAL, max_rotors
from .propulsion import CoaxSection, PropulsionSpec
from .rotors import RotorSpec
from .sensors import CameraSection, SensorsSection
from .simulation import DragSection, SimulationSection

LAYOUT_CHOICE = Choice(tuple(LAYOUTS), noun="layout", aliases=tuple(ALIASES))


class AirframeSpec(SpecModel):
    """A multirotor: mass, inertia, rotors (a named layout or an explicit list), propulsion, and
    optional power, battery, coax, simulation and drag sections. SI units, body frame FLU with
    its origin at the centre of gravity, spin cw = +1 seen from above."""

    what: ClassVar[str] = "a mapping of airframe fields (name, mass, inertia, ...)"

    name: Name | None = Field(None, description="Airframe name (default: the file name).")
    description: str = Field("", description="One line shown in listings and recordings.")
    source: str = Field("", description="Where the numbers come from (free text).")
    mass: Annotated[
        float,
        Num(positive=True, unit="kg", minimum=MJ_MINVAL, maximum=MAX_MASS, reason="MuJoCo's minimum mass is mjMINVAL"),
    ] = Field(description="All-up mass, kg.")
    inertia: Annotated[Any, InertiaTensor()] = Field(
        description="Inertia about the COG, body frame: [Ixx, Iyy, Izz] (principal axes) or a symmetric 3x3 matrix, "
        "kg m^2."
    )
    layout: Annotated[str, LAYOUT_CHOICE] | None = Field(
        None, description="Named layout (PX4 motor order and spins); or give 'rotors'."
    )
    arm_length: Annotated[float, Num(positive=True, unit="m, rotor centre to COG", maximum=MAX_LENGTH)] | None = Field(
        None, description="With 'layout': rotor centre to COG in the x-y plane, m."
    )
    coax_spacing: Annotated[
        float, Num(positive=True, unit="m, vertical distance of a coaxial pair", maximum=MAX_LENGTH)
    ] | None = Field(None, description="With a coaxial layout (hex_cox, octa_cox): vertical distance of a pair, m.")
    rotor_z: Annotated[
        float, Num(unit="m, height of the rotor plane above the COG", minimum=-MAX_LENGTH, maximum=MAX_LENGTH)
    ] = Field(0.0, description="With 'layout': height of the rotor plane above the COG, m.")
    rotors: list[RotorSpec] | None = Field(None, description="Explicit rotors; or give 'layout'.")
    propulsion: PropulsionSpec = Field(description="Propulsion of every rotor (rotors may override it).")
    propulsion_bottom: PropulsionSpec | None = Field(
        None, description="Coaxial airframes: propulsion of the bottom rotors, over 'propulsion'."
    )
    coax: CoaxSection | None = Field(None, description="Coaxial airframes: wake penalty of the bottom rotors.")
    power: PowerSection | None = Field(None, description="Motor and ESC efficiency, avionics power.")
    battery: BatterySection | None = Field(None, description="Battery pack.")
    simulation: SimulationSection = Field(default_factory=SimulationSection, description="MuJoCo settings.")
    drag: DragSection = Field(default_factory=DragSection, description="Linear body drag.")
    landing_gear: LandingGearSection = Field(
        default_factory=LandingGearSection, description="Landing gear (collision geometry; adds no mass)."
    )
    sensors: SensorsSection | None = Field(
        None, description="Onboard sensors (IMU, magnetometer, barometer, GPS, motion capture, rangefinder)."
    )
    camera: CameraSection | None = Field(None, description="An onboard colour and depth camera.")
    identified: IdentifiedSection | None = Field(
        None, description="Written by mjrotor identify: the log the values were fitted to, the base airframe."
    )

    @field_validator("rotors", mode="before")
    @classmethod
    def _rotor_list(cls, value: Any) -> Any:
        if value is None:
            return None
        if not isinstance(value, list) or not value:
            raise bad("no rotors: expected a non-empty list of rotors")
        try:
            limit = max_rotors()
        except InputError as exc:  # a ValueError that pydantic would prefix with "Value error,"
            raise bad(str(exc)) from None
        if len(value) > limit:
            raise bad(
                f"{len(value)} rotors: at most {limit} are allowed (MJROTOR_MAX_ROTORS raises the limit)"
            )
        return value

    @model_validator(mode="after")
    def _rotor_source(self) -> AirframeSpec:
        if self.layout is not None and self.rotors is not None:
            raise bad("give either 'layout' or an explicit 'rotors' list, not both", "rotors")
        if self.layout is None and self.rotors is None:
            raise bad("no rotors: give 'layout' (e.g. hex_x) with 'arm_length', or a 'rotors' list")
        if self.rotors is not None:
            for key in ("arm_length", "coax_spacing", "rotor_z"):
                if self.given(key):
                    raise bad(f"'{key}' applies to a named 'layout'; explicit rotors give their own positions", key)
        else:
            layout = self.layout_name
            if self.arm_length is None:
                raise bad("missing; expected a positive number (m, rotor centre to COG)", "arm_length")
            if layout in COAXIAL and self.coax_spacing is None:
                what = "a positive number (m, vertical distance of a coaxial pair)"
                raise bad(f"missing; expected {what}", "coax_spacing")
            if layout not in COAXIAL and self.coax_spacing is not None:
                raise bad(f"only coaxial layouts (hex_cox, octa_cox) have a coax_spacing, not {layout}", "coax_spacing")
        if not self.has_bottom_rotors:
            for key in ("coax", "propulsion_bottom"):
                if getattr(self, key) is not None:
                    raise bad("applies to coaxial pairs only: this airframe has no bottom rotors", key)
        return self

    @property
    def layout_name(self) -> str | None:
        """The canonical layout name (aliases resolved)."""
        return None if self.layout is None else resolve_layout(self.layout)

    @property
    def has_bottom_rotors(self) -> bool:
        if self.rotors is not None:
            return any(r.level == "bottom" for r in self.rotors)
        layout = self.layout_name
        return layout is not None and any(lr.level == "bottom" for lr in LAYOUTS[layout])
