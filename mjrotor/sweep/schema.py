"""The schema of sweep files, declared once (what :mod:`mjrotor.sweep.spec` validates and expands).

The top level and each sub-grid (``grids[i]``) hold the same axes; a sub-grid's axis replaces
the top level's. What needs the rest of mjrotor (airframe names and files, propeller names,
scenario parameters, field paths against the airframe schema) is checked by ``spec.py`` on the
validated model, with the same ``file:line: field: message`` form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

from pydantic import Field, create_model, field_validator
from pydantic_core import core_schema

from ..model.schema import BatterySection
from ..model.schema.common import Name, spawn_text
from ..util.validation import Choice, Flag, Num, SpecModel, _Marker, bad, kind, validate
from ..util.yamlio import excerpt

MAX_SEEDS = 100_000


def _non_empty(value: Any, what: str) -> Any:
    if value is None:
        return None
    if not isinstance(value, list):
        raise bad(f"expected a list of {what}, got {kind(value)}")
    if not value:
        raise bad(f"empty list: the grid would have no runs; expected a non-empty list of {what}")
    return value


@dataclass(frozen=True)
class PropellerItem(_Marker):
    """A propeller name, ``TOP/BOTTOM`` for a coaxial pair, or ``{top: NAME, bottom: NAME}``."""

    def what(self) -> str:
        return "a propeller name such as 5030_2, TOP/BOTTOM, or {top: NAME, bottom: NAME}"

    def check(self, value: Any) -> Any:
        if isinstance(value, dict):
            try:
                return validate(PropellerPairSpec, value)
            except Exception as exc:  # FieldProblem: re-raised with its sub-path
                raise bad(getattr(exc, "message", str(exc)), getattr(exc, "path", None)) from None
        if isinstance(value, bool) or not isinstance(value, str | int):
            raise bad(f"expected a propeller name such as 5030_2, got {kind(value)}")
        return value

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.union_schema([core_schema.str_schema(), PropellerPairSpec.__pydantic_core_schema__])


class PropellerPairSpec(SpecModel):
    what: ClassVar[str] = "a mapping {top: NAME, bottom: NAME}"

    top: str | int = Field(description="Propeller of the top rotors (and of every rotor of a flat airframe).")
    bottom: str | int | None = Field(None, description="Propeller of the bottom rotors of coaxial pairs.")


class ScenarioSpec(SpecModel):
    what: ClassVar[str] = "a scenario name or a mapping (name, duration, params)"

    name: str = Field(description="Scenario name (python -m mjrotor.run --list).")
    duration: Any = Field(None, description="Seconds, or a list of durations (an axis); default: the scenario's.")
    params: dict[str, Any] = Field(
        default_factory=dict, description="Scenario parameters; a list of values is an axis of the grid."
    )
    wind: Any = Field(
        None,
        description="The air: a constant 'wx,wy,wz' (m/s, E-frame) or 'dryden:light|moderate|severe[,wx,wy,wz]' "
        "(seeded by the run's seed), as mjrotor run --wind takes it; a list is an axis of the grid.",
    )

    estimator: Any = Field(
        None,
        description="What the controller flies on: truth (the default), ekf or complementary, on the airframe's "
        "sensors (an airframe without a 'sensors:' section gets the mocap set: IMU and motion capture), as mjrotor "
        "run --estimator; the estimation RMSEs join the metrics; a list is an axis of the grid.",
    )

    @field_validator("estimator", mode="before")
    @classmethod
    def _estimators(cls, value: Any) -> Any:
        from ..estimation import ESTIMATORS

        values = value if isinstance(value, list) else [value]
        if not values:
            raise bad("empty list: the grid would have no runs")
        for v in values:
            if v is not None and v not in ESTIMATORS:
                raise bad(f"unknown estimator {excerpt(str(v))!r}; expected one of {', '.join(ESTIMATORS)} "
                          "or a list of them")
        return value

    scene: Any = Field(
        None,
        description="A scene to fly in (mjrotor run --scene): a shipped name (room, field) or an MJCF file "
        "(relative to the sweep file); a list is an axis of the grid. Default: free air.",
    )
    spawn: Any = Field(
        None,
        description="Where in the scene (mjrotor run --spawn): 'x,y,z[,yaw_deg]', [x, y, z(, yaw_deg)] or a site "
        "of the scene; default: its site 'spawn' if it has one, else the origin.",
    )

    @field_validator("scene", mode="before")
    @classmethod
    def _scenes(cls, value: Any) -> Any:
        values = value if isinstance(value, list) else [value]
        if not values:
            raise bad("empty list: the grid would have no runs")
        for v in values:
            if v is not None and not isinstance(v, str):
                raise bad(f"expected a scene: a shipped name such as room, an MJCF file or a list of them, "
                          f"got {kind(v)}")
        return value

    @field_validator("spawn", mode="before")
    @classmethod
    def _spawn(cls, value: Any) -> Any:
        return spawn_text(value)

    @field_validator("wind", mode="before")
    @classmethod
    def _winds(cls, value: Any) -> Any:
        values = value if isinstance(value, list) else [value]
        if not values:
            raise bad("empty list: the grid would have no runs")
        for v in values:
            if v is not None and not isinstance(v, str | dict):
                raise bad(
                    f"expected a wind: '3,0,0', 'dryden:light', a wind mapping (mean, steps, ramps, gusts, "
                    f"turbulence, shear) or a list of them, got {kind(v)}"
                )
        return value

    @field_validator("duration", mode="before")
    @classmethod
    def _durations(cls, value: Any) -> Any:
        values = value if isinstance(value, list) else [value]
        if not values:
            raise bad("empty list: the grid would have no runs")
        for v in values:
            if v is None and not isinstance(value, list):
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v < 1e7:
                raise bad(f"expected a positive duration in seconds, got {v!r}")
        return value

    @field_validator("params", mode="before")
    @classmethod
    def _params(cls, value: Any) -> Any:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise bad(f"expected a mapping of scenario parameters, got {kind(value)}")
        for key, v in value.items():
            if isinstance(v, list) and not v:
                raise bad("empty list: the grid would have no runs", str(key))
        return value


@dataclass(frozen=True)
class ScenarioItem(_Marker):
    def what(self) -> str:
        return ScenarioSpec.what

    def check(self, value: Any) -> Any:
        if isinstance(value, str):
            return value
        try:
            return validate(ScenarioSpec, value)
        except Exception as exc:  # FieldProblem: re-raised with its sub-path
            raise bad(getattr(exc, "message", str(exc)), getattr(exc, "path", None)) from None

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.union_schema([core_schema.str_schema(), ScenarioSpec.__pydantic_core_schema__])


@dataclass(frozen=True)
class Seeds(_Marker):
    """A count of seeds (0 .. n-1) or a list of distinct non-negative integers."""

    def what(self) -> str:
        return "a count of seeds >= 1 or a list of integers"

    def check(self, value: Any) -> tuple[int, ...]:
        if isinstance(value, int) and not isinstance(value, bool):
            if not 1 <= value <= MAX_SEEDS:
                raise bad(f"expected a count of seeds in [1, {MAX_SEEDS}] or a list of integers, got {value}")
            return tuple(range(value))
        if not isinstance(value, list):
            raise bad(f"expected a list of integer seeds, got {kind(value)}")
        if not value:
            raise bad("empty list: the grid would have no runs; expected a non-empty list of integer seeds")
        for j, s in enumerate(value):
            if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < 2**63:
                raise bad(f"expected a non-negative integer seed, got {s!r}", f"[{j}]")
        if len(set(value)) != len(value):
            raise bad(f"repeated seeds in {value}: each would repeat the same runs")
        return tuple(value)

    def input_schema(self) -> core_schema.CoreSchema:
        return core_schema.union_schema(
            [core_schema.int_schema(ge=1), core_schema.list_schema(core_schema.int_schema(ge=0), min_length=1)]
        )


STD = {"position_m": "m", "euler_deg": "deg", "velocity_m_s": "m/s", "omega_body_rad_s": "rad/s"}


class PerturbSpec(SpecModel):
    """Standard deviations of the initial-state noise drawn from each run's seed."""

    what: ClassVar[str] = "a mapping of standard deviations"

    position_m: Annotated[float, Num(nonnegative=True, unit="standard deviation, m", maximum=1e3)] = 0.0
    euler_deg: Annotated[float, Num(nonnegative=True, unit="standard deviation, deg", maximum=180.0)] = 0.0
    velocity_m_s: Annotated[float, Num(nonnegative=True, unit="standard deviation, m/s", maximum=1e3)] = 0.0
    omega_body_rad_s: Annotated[float, Num(nonnegative=True, unit="standard deviation, rad/s", maximum=1e3)] = 0.0


def _battery_choice_model() -> type[SpecModel]:
    """A battery of the sweep: a name, and any fields of the airframe's battery section, merged
    over the airframe's (so none is required here)."""
    fields: dict[str, Any] = {"name": (str | None, Field(None, description="Label of this battery in the results."))}
    for key, info in BatterySection.model_fields.items():
        annotation = Annotated[(info.annotation, *info.metadata)] if info.metadata else info.annotation
        fields[key] = (annotation | None, Field(None, description=info.description))  # type: ignore[operator]
    model = create_model("BatteryChoiceSpec", __base__=SpecModel, **fields)
    model.what = "a battery mapping (name, cells, capacity_mah, ...)"
    return model


BatteryChoiceSpec = _battery_choice_model()


@dataclass(frozen=True)
class BatteryItem(_Marker):
    """A battery mapping, validated field by field; kept as written (it is merged into the
    airframe's spec, which is validated again as a whole)."""

    def what(self) -> str:
        return BatteryChoiceSpec.what

    def check(self, value: Any) -> dict:
        try:
            validate(BatteryChoiceSpec, value)
        except Exception as exc:  # FieldProblem: re-raised with its sub-path
            raise bad(getattr(exc, "message", str(exc)), getattr(exc, "path", None)) from None
        return dict(value)

    def input_schema(self) -> core_schema.CoreSchema:
        return BatteryChoiceSpec.__pydantic_core_schema__


class Axes(SpecModel):
    """The axes of a grid: its runs are the product airframes x propellers x batteries x
    fields x scenarios (x durations x parameters) x seeds."""

    airframes: list[str] | None = Field(
        None, description="Shipped names (x4, h6, ...) or YAML paths (relative to this file)."
    )
    propellers: list[Annotated[Any, PropellerItem()]] | None = Field(
        None, description="Sets propulsion.propeller; TOP/BOTTOM or {top, bottom} for coaxial pairs."
    )
    batteries: list[Annotated[dict, BatteryItem()]] | None = Field(
        None, description="Batteries merged over each airframe's battery section."
    )
    fields: dict[str, list[Any]] | None = Field(
        None, description="Airframe field paths (mass, propulsion.omega_max, rotors[*].tilt_deg) -> lists of values."
    )
    scenarios: list[Annotated[Any, ScenarioItem()]] | None = Field(
        None, description="Scenario names, or mappings {name, duration, params}."
    )
    seeds: Annotated[tuple[int, ...], Seeds()] | None = Field(None, description="A count, or a list of seeds.")
    perturb: PerturbSpec | None = Field(None, description="Initial-state noise drawn from each run's seed.")

    @field_validator("airframes", mode="before")
    @classmethod
    def _airframes(cls, value: Any) -> Any:
        return _non_empty(value, "airframes")

    @field_validator("propellers", mode="before")
    @classmethod
    def _propellers(cls, value: Any) -> Any:
        return _non_empty(value, "propeller names")

    @field_validator("batteries", mode="before")
    @classmethod
    def _batteries(cls, value: Any) -> Any:
        return _non_empty(value, "battery mappings")

    @field_validator("scenarios", mode="before")
    @classmethod
    def _scenarios(cls, value: Any) -> Any:
        return _non_empty(value, "scenarios")

    @field_validator("fields", mode="before")
    @classmethod
    def _fields(cls, value: Any) -> Any:
        if value is None:
            return None
        if not isinstance(value, dict):
            raise bad(f"expected a mapping of field paths to lists, got {kind(value)}")
        if not value:
            raise bad("empty mapping: give field paths with lists of values, or leave it out")
        for key, values in value.items():
            if not isinstance(values, list):
                raise bad(f"expected a list of values for {key}, got {type(values).__name__}", str(key))
            if not values:
                raise bad("empty list: the grid would have no runs", str(key))
        return value


class GridSpec(Axes):
    what: ClassVar[str] = "a sub-grid mapping (name, airframes, ...)"

    name: Name | None = Field(None, description="Sub-grid name (default grid<i>).")


class SweepSpecModel(Axes):
    """A sweep: a grid of runs (or several sub-grids), each validated before any run starts."""

    what: ClassVar[str] = "a mapping of sweep axes (airframes, scenarios, ...)"

    name: Name | None = Field(None, description="Sweep name (default: the file name); names its output directory.")
    description: str = Field("", description="One line.")
    crosscheck: Annotated[bool, Flag()] = Field(
        True, description="Cross-check every flight against the analytic model."
    )
    model: Annotated[str, Choice(("full", "paper"), noun="model")] = Field(
        "full", description="The force model: full (aerodynamics on) or paper (the paper's idealised model)."
    )
    allow_infeasible: Annotated[bool, Flag()] = Field(
        False, description="Fly airframes that cannot hover or hold their yaw (otherwise such a run fails, saying why)."
    )
    grids: list[GridSpec] | None = Field(None, description="Sub-grids, each overriding the axes above.")

    @field_validator("grids", mode="before")
    @classmethod
    def _grids(cls, value: Any) -> Any:
        if value is not None and (not isinstance(value, list) or not value):
            raise bad("empty grid: expected a non-empty list of sub-grids")
        return value


AXIS_KEYS = tuple(Axes.model_fields)
