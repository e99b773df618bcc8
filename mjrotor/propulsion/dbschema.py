"""The schema of the propeller database file (``assets/propellers.yaml``), declared once."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

from pydantic import Field, field_validator
from pydantic_core import core_schema

from ..util.validation import Int, Num, SpecModel, _Marker, bad, kind


@dataclass(frozen=True)
class ScalingRow(_Marker):
    """[family, blades >= 3, ct_ratio > 0, cp_ratio > 0]."""

    def what(self) -> str:
        return "[family, blades >= 3, ct_ratio > 0, cp_ratio > 0]"

    def check(self, value: Any) -> tuple[str, int, float, float]:
        ok = isinstance(value, list) and len(value) == 4 and isinstance(value[0], str)
        ok = ok and isinstance(value[1], int) and not isinstance(value[1], bool) and value[1] >= 3
        ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) and 0 < v < 1e3 for v in value[2:])
        if not ok:
            raise bad(f"expected {self.what()}, got {kind(value) if not isinstance(value, list) else value!r}")
        return (value[0], int(value[1]), float(value[2]), float(value[3]))

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.list_schema(core_schema.any_schema(), min_length=4, max_length=4)


class BladeScalingSpec(SpecModel):
    """C_T and C_P ratios of n-blade props against the 2-blade prop of the same family."""

    what: ClassVar[str] = "a mapping with citation and ratios"

    citation: str = Field(description="Key in 'citations'.")
    ratios: list[Annotated[tuple[str, int, float, float], ScalingRow()]] = Field(
        description="Rows [family, blades, ct_ratio, cp_ratio]."
    )

    @field_validator("ratios", mode="before")
    @classmethod
    def _non_empty(cls, value: Any) -> Any:
        if not isinstance(value, list) or not value:
            raise bad("expected a non-empty list of [family, blades, ct_ratio, cp_ratio]")
        return value


class PropellerEntrySpec(SpecModel):
    """One propeller: measured or published C_T, C_P with provenance, or ``scaled_from`` a 2-blade
    entry by blade-count scaling (then ct, cp, diameter_in and the provenance come from there)."""

    what: ClassVar[str] = "a propeller entry"

    diameter_in: Annotated[float, Num(positive=True, unit="in, of the measured propeller", maximum=1000.0)] | None = (
        Field(None, description="Diameter of the propeller the data were measured on, in.")
    )
    pitch_in: Annotated[float, Num(positive=True, unit="in", maximum=1000.0)] | None = Field(
        None, description="Pitch, in (a scaled entry: default its base's)."
    )
    blades: Annotated[int, Int("a whole number of blades >= 2", minimum=2, maximum=100)] = Field(
        description="Blade count."
    )
    ct: Annotated[float, Num(positive=True, unit="static thrust coefficient", maximum=10.0)] | None = Field(
        None, description="Static thrust coefficient C_T (T = C_T rho n^2 D^4)."
    )
    cp: Annotated[float, Num(positive=True, unit="static power coefficient", maximum=10.0)] | None = Field(
        None, description="Static power coefficient C_P (P = C_P rho n^3 D^5)."
    )
    stands_in_for: str | None = Field(None, description="The measured or published propeller the data are from.")
    method: str | None = Field(None, description="How the coefficients were obtained.")
    quality: str | None = Field(None, description="measured | extrapolated | predicted ...")
    citation: str | None = Field(None, description="Key in 'citations'.")
    notes: str = Field("", description="Free text.")
    scaled_from: str | None = Field(None, description="The 2-blade entry this one is blade-count scaled from.")


class PropellerDatabaseSpec(SpecModel):
    """The propeller database: air density, citations, blade-count scaling and the entries."""

    what: ClassVar[str] = "a mapping with air_density, citations, blade_scaling, propellers"

    air_density: Annotated[float, Num(positive=True, unit="kg/m^3", maximum=100.0)] = Field(
        description="Air density the coefficients are turned into b, d with, kg/m^3."
    )
    citations: dict[str, str] = Field(description="Citation keys -> text.")
    blade_scaling: BladeScalingSpec
    propellers: dict[str, PropellerEntrySpec] = Field(description="Propeller names -> entries.")
