"""Sweep specification (YAML): validated like an airframe, expanded to a list of runs.

::

    name: paper
    airframes: [x4, h6, o8]               # shipped names or YAML paths (relative to this file)
    propellers: ["5030_2", "5040_2"]      # sets propulsion.propeller; "TOP/BOTTOM" for coaxial pairs
    batteries:                            # merged over the airframe's battery section
      - {name: 3S-1500, cells: 3, capacity_mah: 1500}
    fields:                               # any airframe field by path, each a list of values
      mass: [0.4, 0.5, 0.6]
      propulsion.omega_max: [2000.0, 2200.0]
      rotors[*].tilt_deg: [0.0, 10.0]
    scenarios:                            # a name, or a mapping; a list in duration/params is an axis
      - climb_max
      - {name: step_roll, duration: 1.5, params: {fraction: [0.1, 0.2]}}
    seeds: [0, 1, 2]                      # or a count: seeds: 3
    perturb: {euler_deg: 2.0}             # initial-state noise drawn from each run's seed
    crosscheck: true                      # the analytic cross-check of every flight
    grids:                                # optional: sub-grids, each overriding the keys above
      - {name: single, airframes: [x4, h6, o8]}
      - {name: coaxial, airframes: [y6, x8], propellers: ["5030_2/5040_2"]}

The grid is the product airframes x propellers x batteries x fields x scenarios (x durations x
parameters) x seeds, in that order. Every point's airframe is rebuilt from its spec dict with
the overrides applied and re-validated with :func:`mjrotor.parse_airframe` before any run
starts, so a bad value gets the airframe loader's message, pointed at the sweep file's line.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..model.airframe import BATTERY_KEYS, Airframe, find_airframe_file, parse_airframe, shipped_airframes
from ..performance.design import propeller_labels, with_propeller
from ..propulsion.database import get_propeller
from ..scenarios.registry import get_scenario, scenario_names
from ..util.errors import AirframeError, InputError, MjrotorError
from ..util.jsonable import canonical_json
from ..util.suggest import suggest
from ..util.yamlio import Fields, LineMap, SpecError, read_yaml_file
from .grouping import backend_for
from .paths import FieldPath, PathError, parse_path, set_path, touches
from .points import RunPoint, run_id_for

AXIS_KEYS = ("airframes", "propellers", "batteries", "fields", "scenarios", "seeds", "perturb")
TOP_KEYS = ("name", "description", "crosscheck", "grids", *AXIS_KEYS)
GRID_KEYS = ("name", *AXIS_KEYS)
SCENARIO_KEYS = ("name", "duration", "params")
PERTURB_KEYS = ("position_m", "euler_deg", "velocity_m_s", "omega_body_rad_s")
BATTERY_LABEL_KEY = "name"
DEFAULT_GRID = "main"


class SweepError(InputError):
    """A bad sweep spec: the message names the file, the line and the field."""

    def __init__(self, message: str, *, source: str, line: int | None = None, path: str | None = None) -> None:
        self.source, self.line, self.path, self.detail = source, line, path, message
        where = source + (f":{line}" if line else "")
        super().__init__(f"{where}:{f' {path}:' if path else ''} {message}")


# ---------------------------------------------------------------------------------------------
# the parsed spec


@dataclass(frozen=True)
class AirframeChoice:
    label: str  # as written in the sweep file
    path: Path
    where: str  # field path in the sweep file, e.g. grids[1].airframes[0]


@dataclass(frozen=True)
class PropellerChoice:
    top: str
    bottom: str | None
    where: str

    @property
    def label(self) -> str:
        return self.top if self.bottom is None else f"{self.top}/{self.bottom}"


@dataclass(frozen=True)
class BatteryChoice:
    label: str
    fields: dict
    where: str


@dataclass(frozen=True)
class FieldAxis:
    path: FieldPath
    values: tuple
    numeric: bool  # every value a number: a float column; otherwise text (JSON unless a string)
    where: str


@dataclass(frozen=True)
class ScenarioChoice:
    name: str
    duration: float
    params: dict  # every parameter, defaults filled in
    closed_loop: bool
    where: str


@dataclass(frozen=True)
class Grid:
    name: str
    airframes: tuple[AirframeChoice, ...]
    propellers: tuple[PropellerChoice, ...] | None
    batteries: tuple[BatteryChoice, ...] | None
    fields: tuple[FieldAxis, ...]
    scenarios: tuple[ScenarioChoice, ...]
    seeds: tuple[int, ...]
    perturb: dict
    where: str

    @property
    def size(self) -> int:
        n = len(self.airframes) * len(self.propellers or [None]) * len(self.batteries or [None])
        for axis in self.fields:
            n *= len(axis.values)
        return n * len(self.scenarios) * len(self.seeds)


@dataclass(frozen=True)
class SweepSpec:
    source: str
    name: str
    description: str
    crosscheck: bool
    grids: tuple[Grid, ...]
    lines: LineMap = field(default_factory=dict, repr=False)

    @property
    def size(self) -> int:
        return sum(g.size for g in self.grids)

    def error(self, where: str | None, message: str) -> SweepError:
        return SweepError(message, source=self.source, line=_line(self.lines, where), path=where or None)


def _line(lines: LineMap, where: str | None) -> int | None:
    while where:
        if where in lines:
            return lines[where]
        where = where.rsplit(".", 1)[0] if "." in where else where.rsplit("[", 1)[0] if "[" in where else ""
    return None


# ---------------------------------------------------------------------------------------------
# reading


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file; SweepError (file:line: field: message) if it is bad."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise SweepError("no such sweep file", source=source)
    try:
        data, lines = read_yaml_file(path)
    except SpecError as exc:
        raise SweepError(exc.message, source=source, line=exc.line, path=exc.path) from None
    except OSError as exc:
        raise SweepError(f"cannot read: {exc.strerror}", source=source) from None
    return parse_sweep(data, source=source, lines=lines, base_dir=path.parent, default_name=path.stem)


def parse_sweep(
    data: Any,
    *,
    source: str = "<sweep>",
    lines: LineMap | None = None,
    base_dir: Path | None = None,
    default_name: str = "sweep",
) -> SweepSpec:
    """Validate a sweep mapping (as read from YAML)."""
    lines = lines or {}
    try:
        return _parse(data, source, lines, base_dir or Path.cwd(), default_name)
    except SpecError as exc:
        raise SweepError(exc.message, source=source, line=exc.line, path=exc.path) from None


def _parse(data: Any, source: str, lines: LineMap, base_dir: Path, default_name: str) -> SweepSpec:
    top = Fields(data, "", lines, what="a mapping of sweep axes (airframes, scenarios, ...)")
    top.done(TOP_KEYS)
    name = top.string("name", default_name) or default_name
    description = top.string("description", "") or ""
    crosscheck = top.boolean("crosscheck", True)
    if top.has("grids"):
        items = top.raw("grids")
        if not isinstance(items, list) or not items:
            raise top.error("grids", "empty grid: expected a non-empty list of sub-grids")
        grids = []
        for i, item in enumerate(items):
            g = Fields(item, f"grids[{i}]", lines, what="a sub-grid mapping (name, airframes, ...)")
            g.done(GRID_KEYS)
            grids.append(_grid(top, g, g.string("name", f"grid{i + 1}") or f"grid{i + 1}", base_dir))
        names = [g.name for g in grids]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise top.error("grids", f"sub-grid names must differ; repeated: {', '.join(dupes)}")
    else:
        grids = [_grid(top, None, DEFAULT_GRID, base_dir)]
    return SweepSpec(source, name, description, crosscheck, tuple(grids), lines)


def _pick(top: Fields, grid: Fields | None, key: str) -> tuple[Fields | None, Any]:
    """The grid's value of an axis if it has one, else the top level's (and which gave it)."""
    if grid is not None and grid.has(key):
        return grid, grid.raw(key)
    if top.has(key):
        return top, top.raw(key)
    return None, None


def _list(owner: Fields, key: str, value: Any, what: str) -> list:
    if not isinstance(value, list):
        raise owner.error(key, f"expected a list of {what}, got {type(value).__name__}")
    if not value:
        raise owner.error(key, f"empty list: the grid would have no runs; expected a non-empty list of {what}")
    return value


def _grid(top: Fields, grid: Fields | None, name: str, base_dir: Path) -> Grid:
    owner, raw = _pick(top, grid, "airframes")
    if owner is None:
        f = grid or top
        raise f.error("airframes", "missing; expected a list of airframe names (x4, h6, ...) or YAML paths")
    airframes = tuple(
        _airframe(owner, i, v, base_dir) for i, v in enumerate(_list(owner, "airframes", raw, "airframes"))
    )
    owner, raw = _pick(top, grid, "propellers")
    propellers = None
    if owner is not None:
        items = _list(owner, "propellers", raw, "propeller names")
        propellers = tuple(_propeller(owner, i, v) for i, v in enumerate(items))
    owner, raw = _pick(top, grid, "batteries")
    batteries = None
    if owner is not None:
        items = _list(owner, "batteries", raw, "battery mappings")
        batteries = tuple(_battery(owner, i, v) for i, v in enumerate(items))
    fields_axes = _fields(top, grid)
    owner, raw = _pick(top, grid, "scenarios")
    if owner is None:
        f = grid or top
        raise f.error("scenarios", "missing; expected a list of scenario names (hover, climb_max, ...)")
    scenarios: list[ScenarioChoice] = []
    for i, item in enumerate(_list(owner, "scenarios", raw, "scenarios")):
        scenarios.extend(_scenarios(owner, i, item))
    owner, raw = _pick(top, grid, "seeds")
    seeds = (0,) if owner is None else _seeds(owner, raw)
    owner, raw = _pick(top, grid, "perturb")
    perturb = {} if owner is None else _perturb(owner, raw)
    if len(seeds) > 1 and not any(perturb.values()):
        fixed = [s.name for s in scenarios if "seed" not in s.params]
        if fixed:
            f = _pick(top, grid, "seeds")[0] or top
            raise f.error(
                "seeds",
                f"{len(seeds)} seeds, but nothing in this grid is random ({', '.join(sorted(set(fixed)))} "
                "take no 'seed' parameter): give 'perturb' (initial-state noise drawn from the seed) or one seed",
            )
    g = Grid(
        name,
        airframes,
        propellers,
        batteries,
        fields_axes,
        tuple(scenarios),
        seeds,
        perturb,
        grid.path if grid is not None else "",
    )
    return g


def _airframe(owner: Fields, i: int, value: Any, base_dir: Path) -> AirframeChoice:
    where = f"airframes[{i}]"
    if not isinstance(value, str) or not value.strip():
        raise owner.error(where, f"expected an airframe name (x4, h6, ...) or a YAML path, got {value!r}")
    text = value.strip()
    is_path = text.lower().endswith((".yaml", ".yml")) or "/" in text
    try:
        path = find_airframe_file(base_dir / text if is_path and not Path(text).is_absolute() else text)
    except AirframeError:
        if is_path:
            raise owner.error(where, f"no such airframe file {text!r} (paths are relative to the sweep file)") from None
        known = list(shipped_airframes())
        raise owner.error(
            where, f"unknown airframe {text!r}{suggest(text, known)}; known airframes: {', '.join(known)}"
        ) from None
    return AirframeChoice(text, path, owner.child(where))


def _propeller_name(owner: Fields, where: str, raw: Any) -> str:
    if isinstance(raw, bool) or not isinstance(raw, (str, int)):
        raise owner.error(where, f"expected a propeller name such as 5030_2, got {raw!r}")
    try:
        return get_propeller(raw).name
    except KeyError as exc:
        raise owner.error(where, str(exc.args[0]) if exc.args else f"unknown propeller {raw!r}") from None
    except MjrotorError as exc:
        raise owner.error(where, f"cannot read the propeller database: {exc}") from None


def _propeller(owner: Fields, i: int, value: Any) -> PropellerChoice:
    where = f"propellers[{i}]"
    if isinstance(value, dict):
        f = Fields(value, owner.child(where), owner.lines, what="a mapping {top: NAME, bottom: NAME}")
        f.done(("top", "bottom"))
        top = _propeller_name(f, "top", f.require("top", "a propeller name"))
        bottom = _propeller_name(f, "bottom", f.raw("bottom")) if f.has("bottom") else None
        return PropellerChoice(top, bottom, owner.child(where))
    if isinstance(value, str) and "/" in value:
        parts = [p.strip() for p in value.split("/")]
        if len(parts) != 2 or not all(parts):
            raise owner.error(where, f"expected TOP/BOTTOM (two propeller names), got {value!r}")
        return PropellerChoice(
            _propeller_name(owner, where, parts[0]), _propeller_name(owner, where, parts[1]), owner.child(where)
        )
    return PropellerChoice(_propeller_name(owner, where, value), None, owner.child(where))


def _battery(owner: Fields, i: int, value: Any) -> BatteryChoice:
    where = f"batteries[{i}]"
    f = Fields(value, owner.child(where), owner.lines, what="a battery mapping (name, cells, capacity_mah, ...)")
    f.done((BATTERY_LABEL_KEY, *BATTERY_KEYS))
    label = f.string(BATTERY_LABEL_KEY, None)
    body = {k: copy.deepcopy(v) for k, v in f.data.items() if k != BATTERY_LABEL_KEY}
    if not body:
        raise owner.error(where, "an empty battery: give at least one of " + ", ".join(BATTERY_KEYS))
    if label is None:
        label = ",".join(f"{k}={_short(v)}" for k, v in body.items())
    return BatteryChoice(label, body, owner.child(where))


def _short(value: Any) -> str:
    return json.dumps(value, separators=(",", ":")) if not isinstance(value, str) else value


def _fields(top: Fields, grid: Fields | None) -> tuple[FieldAxis, ...]:
    merged: dict[str, tuple[Fields, Any]] = {}
    for owner in (top, grid):
        if owner is None or not owner.has("fields"):
            continue
        f = Fields(owner.raw("fields"), owner.child("fields"), owner.lines, what="a mapping of field paths to lists")
        if not f.data:
            raise owner.error("fields", "empty mapping: give field paths with lists of values, or leave it out")
        for key in f.data:
            merged[str(key)] = (f, f.data[key])
    axes = []
    for key, (f, values) in merged.items():
        try:
            path = parse_path(key)
        except PathError as exc:
            raise f.error(key, str(exc)) from None
        if not isinstance(values, list):
            raise f.error(key, f"expected a list of values for {key}, got {type(values).__name__}")
        if not values:
            raise f.error(key, "empty list: the grid would have no runs")
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        axes.append(FieldAxis(path, tuple(values), numeric, f.child(key)))
    return tuple(axes)


def _scenarios(owner: Fields, i: int, item: Any) -> list[ScenarioChoice]:
    where = f"scenarios[{i}]"
    if isinstance(item, str):
        f = None
        name = item
        durations: list[Any] = [None]
        raw_params: dict = {}
    else:
        f = Fields(item, owner.child(where), owner.lines, what="a scenario name or a mapping (name, duration, params)")
        f.done(SCENARIO_KEYS)
        name = f.string("name", required=True) or ""
        d = f.raw("duration")
        durations = d if isinstance(d, list) else [d]
        if not durations:
            raise f.error("duration", "empty list: the grid would have no runs")
        raw_params = f.raw("params", {}) or {}
        if not isinstance(raw_params, dict):
            raise f.error("params", f"expected a mapping of scenario parameters, got {type(raw_params).__name__}")
    names = scenario_names()
    if name not in names:
        target = (f, "name") if f is not None else (owner, where)
        raise target[0].error(
            target[1], f"unknown scenario {name!r}{suggest(name, names)}; known scenarios: {', '.join(names)}"
        )
    sc = get_scenario(name)
    axes = []
    for key, value in raw_params.items():
        values = value if isinstance(value, list) else [value]
        if not values:
            assert f is not None
            raise f.error(f"params.{key}", "empty list: the grid would have no runs")
        axes.append([(key, v) for v in values])
    out = []
    for duration in durations:
        if duration is None:
            dur = sc.duration
        elif isinstance(duration, bool) or not isinstance(duration, (int, float)) or not duration > 0:
            assert f is not None
            raise f.error("duration", f"expected a positive duration in seconds, got {duration!r}")
        else:
            dur = float(duration)
        for combo in itertools.product(*axes):
            try:
                params = sc.params(dict(combo))
            except InputError as exc:
                bad = next((k for k in raw_params if k not in sc.defaults), None)
                assert f is not None
                raise f.error(f"params.{bad}" if bad else "params", str(exc)) from None
            out.append(ScenarioChoice(name, dur, params, sc.closed_loop, owner.child(where)))
    return out


def _seeds(owner: Fields, raw: Any) -> tuple[int, ...]:
    if isinstance(raw, int) and not isinstance(raw, bool):
        if raw < 1:
            raise owner.error("seeds", f"expected a count of seeds >= 1 or a list of integers, got {raw}")
        return tuple(range(raw))
    items = _list(owner, "seeds", raw, "integer seeds")
    for j, s in enumerate(items):
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise owner.error(f"seeds[{j}]", f"expected a non-negative integer seed, got {s!r}")
    if len(set(items)) != len(items):
        raise owner.error("seeds", f"repeated seeds in {items}: each would repeat the same runs")
    return tuple(items)


def _perturb(owner: Fields, raw: Any) -> dict:
    f = Fields(raw, owner.child("perturb"), owner.lines, what="a mapping of standard deviations")
    f.done(PERTURB_KEYS)
    unit = {"position_m": "m", "euler_deg": "deg", "velocity_m_s": "m/s", "omega_body_rad_s": "rad/s"}
    return {k: f.number(k, 0.0, nonnegative=True, unit=f"standard deviation, {unit[k]}") for k in PERTURB_KEYS}


# ---------------------------------------------------------------------------------------------
# expansion


@dataclass
class _Base:
    data: dict
    lines: LineMap
    airframe: Airframe


class Expander:
    """Expands a :class:`SweepSpec` into validated :class:`RunPoint` s (caching airframes)."""

    def __init__(self, spec: SweepSpec) -> None:
        self.spec = spec
        self._bases: dict[Path, _Base] = {}
        self._parsed: dict[str, Airframe] = {}

    def points(self) -> list[RunPoint]:
        points: list[RunPoint] = []
        seen: set[str] = set()
        for grid in self.spec.grids:
            for p in self._grid_points(grid, len(points)):
                if p.run_id in seen:  # the same run listed twice (overlapping sub-grids): run it once
                    continue
                seen.add(p.run_id)
                points.append(dataclasses.replace(p, index=len(points)))
        return points

    def _base(self, choice: AirframeChoice) -> _Base:
        if choice.path not in self._bases:
            try:
                data, lines = read_yaml_file(choice.path)
                if isinstance(data, dict) and "name" not in data:
                    data = {"name": choice.path.stem, **data}
                af = parse_airframe(data, source=str(choice.path), lines=lines, default_name=choice.path.stem)
            except SpecError as exc:
                raise self.spec.error(choice.where, f"{choice.path}:{exc.line or ''} {exc.message}") from None
            except AirframeError as exc:
                raise self.spec.error(choice.where, f"airframe {choice.label!r} is invalid: {exc}") from None
            self._bases[choice.path] = _Base(data, lines, af)
        return self._bases[choice.path]

    def _grid_points(self, grid: Grid, start: int) -> list[RunPoint]:
        out: list[RunPoint] = []
        for af_choice in grid.airframes:
            base = self._base(af_choice)
            for prop in grid.propellers or [None]:
                with_prop = self._with_propeller(base, af_choice, prop)
                for bat in grid.batteries or [None]:
                    with_bat = self._with_battery(with_prop, bat)
                    for combo in itertools.product(*[a.values for a in grid.fields]):
                        spec = with_bat
                        for axis, value in zip(grid.fields, combo, strict=True):
                            try:
                                spec = set_path(spec, axis.path, value)
                            except PathError as exc:
                                raise self.spec.error(axis.where, f"on airframe {af_choice.label!r}: {exc}") from None
                        af = self._validate(spec, base, af_choice, prop, bat, grid.fields, combo)
                        for sc in grid.scenarios:
                            for seed in grid.seeds:
                                out.append(
                                    self._point(grid, af_choice, prop, bat, combo, spec, af, sc, seed, start + len(out))
                                )
        return out

    def _with_propeller(self, base: _Base, choice: AirframeChoice, prop: PropellerChoice | None) -> dict:
        if prop is None:
            return base.data
        try:
            return with_propeller(base.airframe, prop.top, prop.bottom).spec
        except AirframeError as exc:
            raise self.spec.error(
                prop.where, f"propeller {prop.label} on airframe {choice.label!r}: {exc.detail}"
            ) from None

    def _with_battery(self, spec: dict, bat: BatteryChoice | None) -> dict:
        if bat is None:
            return spec
        out = copy.deepcopy(spec)
        out["battery"] = {**(out.get("battery") or {}), **copy.deepcopy(bat.fields)}
        return out

    def _validate(
        self,
        spec: dict,
        base: _Base,
        choice: AirframeChoice,
        prop: PropellerChoice | None,
        bat: BatteryChoice | None,
        axes: tuple[FieldAxis, ...],
        combo: tuple,
    ) -> Airframe:
        key = canonical_json(spec)
        if key in self._parsed:
            return self._parsed[key]
        try:
            af = parse_airframe(spec, source=_describe_source(choice, prop, bat, axes, combo), lines=base.lines)
        except AirframeError as exc:
            for axis, value in zip(axes, combo, strict=True):
                if touches(axis.path, exc.path):
                    raise self.spec.error(
                        axis.where, f"{value!r} on airframe {choice.label!r}: {exc.path}: {exc.detail}"
                    ) from None
            if bat is not None and (exc.path or "").startswith("battery"):
                raise self.spec.error(
                    bat.where, f"battery {bat.label!r} on airframe {choice.label!r}: {exc.path}: {exc.detail}"
                ) from None
            raise self.spec.error(
                choice.where, f"airframe {choice.label!r} with the sweep's overrides: {exc}"
            ) from None
        self._parsed[key] = af
        return af

    def _point(
        self,
        grid: Grid,
        choice: AirframeChoice,
        prop: PropellerChoice | None,
        bat: BatteryChoice | None,
        combo: tuple,
        spec: dict,
        af: Airframe,
        sc: ScenarioChoice,
        seed: int,
        index: int,
    ) -> RunPoint:
        labels = propeller_labels(af)
        inputs: dict[str, Any] = {
            "grid": grid.name,
            "airframe": choice.label,
            "layout": af.layout or "custom",
            "n_rotors": af.n_rotors,
            "propeller": labels.get("all") or labels.get("top") or labels.get("mid"),
            "propeller_bottom": labels.get("bottom", labels.get("all") if af.coax is not None else None),
            "battery": bat.label if bat is not None else None,
        }
        for axis, value in zip(grid.fields, combo, strict=True):
            inputs[f"field.{axis.path}"] = _column_value(value, axis.numeric)
        inputs.update({"scenario": sc.name, "duration_s": sc.duration})
        for k, v in sc.params.items():
            inputs[f"param.{k}"] = v
        inputs.update({"seed": seed, "integrator": af.simulation.integrator, "timestep_s": af.simulation.timestep})
        perturb = dict(grid.perturb) if any(grid.perturb.values()) else {}
        params = dict(sc.params)
        if "seed" in params:
            params["seed"] = seed
        resolved = {
            "airframe": spec,
            "derived": {
                "b": af.b.tolist(),
                "d": af.d.tolist(),
                "omega_max": af.omega_max.tolist(),
                "integrator": af.simulation.integrator,
                "timestep": af.simulation.timestep,
            },
            "scenario": sc.name,
            "params": params,
            "duration": sc.duration,
            "seed": seed,
            "perturb": perturb,
            "crosscheck": self.spec.crosscheck,
        }
        backend, key = backend_for(af, sc.name, sc.closed_loop, sc.duration, params)
        return RunPoint(
            index=index,
            run_id=run_id_for(resolved),
            inputs=inputs,
            airframe_spec=spec,
            airframe_source=af.source,
            scenario=sc.name,
            duration=sc.duration,
            params=params,
            seed=seed,
            perturb=perturb,
            crosscheck=self.spec.crosscheck,
            backend=backend,
            batch_key=key,
        )


def _column_value(value: Any, numeric: bool) -> Any:
    """A field axis value as a table cell: a float (numeric axes), a string, or JSON text."""
    if numeric:
        return float(value)
    return value if isinstance(value, str) else json.dumps(value)


def _describe_source(
    choice: AirframeChoice,
    prop: PropellerChoice | None,
    bat: BatteryChoice | None,
    axes: tuple[FieldAxis, ...],
    combo: tuple,
) -> str:
    parts = [f"propeller {prop.label}"] if prop is not None else []
    if bat is not None:
        parts.append(f"battery {bat.label}")
    parts += [f"{a.path}={v!r}" for a, v in zip(axes, combo, strict=True)]
    return f"{choice.path}" + (f" [{', '.join(parts)}]" if parts else "")


def expand(spec: SweepSpec) -> list[RunPoint]:
    """Every run of the sweep, validated, in grid order (duplicates listed once)."""
    return Expander(spec).points()
