"""Airframe sections ``power`` (motor, ESC, avionics) and ``battery`` (mjrotor.propulsion.battery)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

from pydantic import Field, model_validator
from pydantic_core import core_schema

from ...propulsion.battery import LIPO_OCV
from ...util.validation import Int, Num, SpecModel, _finite, _Marker, bad, kind

EFFICIENCY = Num(positive=True, unit="fraction in (0, 1]", maximum=1.0, bounds="an efficiency in (0, 1]")


class PowerSection(SpecModel):
    """Electrical power: P_el = sum(P_shaft) / (motor_efficiency esc_efficiency) + avionics_power."""

    what: ClassVar[str] = "a mapping with motor_efficiency, esc_efficiency"

    motor_efficiency: Annotated[float, EFFICIENCY] = Field(description="Shaft power / motor electrical power.")
    esc_efficiency: Annotated[float, EFFICIENCY] = Field(description="Motor power / ESC input power.")
    avionics_power: Annotated[float, Num(nonnegative=True, unit="W", maximum=1e6)] = Field(
        0.0, description="Flight controller, sensors, radio, W."
    )


@dataclass(frozen=True)
class OcvTable(_Marker):
    """The open-circuit cell voltage table [[soc, V], ...]: SOC rising strictly from 0 to 1,
    voltage positive and not falling."""

    list_depth = 2

    def what(self) -> str:
        return "a list of [state_of_charge, cell_voltage] pairs, SOC rising from 0 to 1, voltage not falling"

    def check(self, value: Any) -> tuple[tuple[float, float], ...]:
        what = self.what()
        if not isinstance(value, list | tuple) or len(value) < 2:
            raise bad(f"expected {what}")
        pairs = []
        for row in value:
            if not isinstance(row, list | tuple) or len(row) != 2:
                raise bad(f"expected {what}, got {kind(row)}")
            pairs.append((_finite(row[0], what), _finite(row[1], what)))
        soc = [p[0] for p in pairs]
        volts = [p[1] for p in pairs]
        if soc[0] != 0.0 or soc[-1] != 1.0 or any(b <= a for a, b in zip(soc, soc[1:], strict=False)):
            raise bad(f"state of charge must rise strictly from 0 to 1; got {soc}")
        if min(volts) <= 0 or any(b < a for a, b in zip(volts, volts[1:], strict=False)):
            raise bad(f"cell voltages must be positive and must not fall as SOC rises; got {volts}")
        return tuple(pairs)

    def input_schema(self) -> core_schema.CoreSchema:
        pair = core_schema.list_schema(core_schema.float_schema(), min_length=2, max_length=2)
        return core_schema.list_schema(pair, min_length=2)


class BatterySection(SpecModel):
    """Battery with internal resistance (voltage sag) and Peukert's law (mjrotor.propulsion.battery)."""

    what: ClassVar[str] = "a battery mapping (cells, capacity_mah, ...)"

    cells: Annotated[int, Int("a whole number of cells in series >= 1", minimum=1, maximum=10_000)] = Field(
        description="Cells in series."
    )
    capacity_mah: Annotated[float, Num(positive=True, unit="mAh", maximum=1e7)] = Field(description="Capacity, mAh.")
    usable_fraction: Annotated[
        float, Num(positive=True, unit="fraction of the capacity in (0, 1]", maximum=1.0, bounds="a fraction in (0, 1]")
    ] = Field(0.8, description="Fraction of the capacity used before the flight ends.")
    cell_resistance: Annotated[float, Num(nonnegative=True, unit="ohm per cell", maximum=1e3)] = Field(
        0.0, description="Internal resistance per cell, ohm."
    )
    cutoff_cell_voltage: Annotated[float, Num(positive=True, unit="V per cell, under load", maximum=100.0)] = Field(
        3.3, description="Cut-off voltage per cell under load, V."
    )
    nominal_cell_voltage: Annotated[
        float, Num(positive=True, unit="V per cell, at which omega_max holds", maximum=100.0)
    ] = Field(3.7, description="Nominal cell voltage, V: omega_max holds at this voltage.")
    peukert_exponent: Annotated[
        float, Num(positive=True, unit="k >= 1", minimum=1.0, maximum=1.5, bounds="a Peukert exponent in [1, 1.5]")
    ] = Field(1.0, description="Peukert exponent k (1: none).")
    peukert_reference_current: Annotated[float, Num(positive=True, unit="A", maximum=1e6)] | None = Field(
        None, description="Current at which the capacity is rated, A (default: the 1-hour rate)."
    )
    ocv: Annotated[tuple[tuple[float, float], ...], OcvTable()] = Field(
        LIPO_OCV, description="Open-circuit cell voltage against state of charge, [[soc, V], ...] (default: LiPo)."
    )

    @model_validator(mode="after")
    def _cutoff_below_full(self) -> BatterySection:
        full = self.ocv[-1][1]
        if self.cutoff_cell_voltage >= full:
            raise bad(
                f"{self.cutoff_cell_voltage} V is not below the full-charge cell voltage {full} V",
                "cutoff_cell_voltage",
            )
        return self
