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
      - {name: step_xyz, scene: [room, null], spawn: "3.5,0,0"}   # in a scene (a list: an axis)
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
from ..model.schema.wind import WindSpec
from ..performance.design import propeller_labels, with_propeller
from ..physics.wind import parse_wind_argument
from ..propulsion.database import get_propeller
from ..scenarios.registry import get_scenario, scenario_names
from ..util.envlimit import env_limit
from ..util.errors import AirframeError, InputError, MjrotorError
from ..util.jsonable import canonical_json
from ..util.validation import FieldProblem, excerpt, field_names, suggest, validate
from ..util.yamlio import LineMap, SpecError, line_of, read_yaml_file
from ..world.scene import load_scene, parse_spawn, shipped_scenes, site_names
from .grouping import backend_for
from .paths import FieldPath, PathError, parse_path, set_path, touches
from .points import RunPoint, run_id_for
from .schema import AXIS_KEYS as AXIS_KEYS
from .schema import Axes, GridSpec, PerturbSpec, PropellerPairSpec, ScenarioSpec, SweepSpecModel

TOP_KEYS = tuple(field_names(SweepSpecModel))
GRID_KEYS = tuple(field_names(GridSpec))
SCENARIO_KEYS = tuple(field_names(ScenarioSpec))
PERTURB_KEYS = tuple(field_names(PerturbSpec))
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
    wind: str | None = None  # as mjrotor run --wind takes it (None: still air)
    scene: str | None = None  # a shipped scene's name or an MJCF file's absolute path (None: free air)
    spawn: str | None = None  # as mjrotor run --spawn takes it (None: the scene's default)
    estimator: str | None = None  # as mjrotor run --estimator takes it (None: the truth, no sensors added)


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
    model: str = "full"  # the force model of every run (mjrotor.model.paper)
    allow_infeasible: bool = False  # fly airframes that cannot hover (mjrotor.model.feasibility)

    @property
    def size(self) -> int:
        return sum(g.size for g in self.grids)

    def error(self, where: str | None, message: str) -> SweepError:
        return SweepError(message, source=self.source, line=line_of(self.lines, where), path=where or None)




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
    """Validate a sweep mapping (as read from YAML) against :mod:`.schema`, then what needs the
    rest of mjrotor (airframes, propellers, scenarios, field paths)."""
    lines = lines or {}
    try:
        model = validate(SweepSpecModel, data)
        return _parse(model, source, lines, base_dir or Path.cwd(), default_name)
    except SpecError as exc:
        raise SweepError(exc.message, source=source, line=exc.line or line_of(lines, exc.path), path=exc.path) from None


def _parse(model: SweepSpecModel, source: str, lines: LineMap, base_dir: Path, default_name: str) -> SweepSpec:
    name = model.name or default_name
    if model.grids is not None:
        grids = [
            _grid(model, g, f"grids[{i}]", g.name or f"grid{i + 1}", base_dir) for i, g in enumerate(model.grids)
        ]
        names = [g.name for g in grids]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise FieldProblem(f"sub-grid names must differ; repeated: {', '.join(dupes)}", "grids")
    else:
        grids = [_grid(model, None, "", DEFAULT_GRID, base_dir)]
    return SweepSpec(source, name, model.description, model.crosscheck, tuple(grids), lines, model.model,
                     model.allow_infeasible)


def _pick(top: Axes, grid: Axes | None, grid_path: str, key: str) -> tuple[str | None, Any]:
    """The grid's value of an axis if it has one, else the top level's, and the path of the
    mapping that gave it ("" for the top level; None if neither has it)."""
    if grid is not None and getattr(grid, key) is not None:
        return grid_path, getattr(grid, key)
    if getattr(top, key) is not None:
        return "", getattr(top, key)
    return None, None


def _at(owner: str, key: str) -> str:
    return f"{owner}.{key}" if owner else key


def _grid(top: SweepSpecModel, grid: GridSpec | None, grid_path: str, name: str, base_dir: Path) -> Grid:
    owner, raw = _pick(top, grid, grid_path, "airframes")
    if owner is None:
        raise FieldProblem(
            "missing; expected a list of airframe names (x4, h6, ...) or YAML paths", _at(grid_path, "airframes")
        )
    airframes = tuple(_airframe(_at(owner, f"airframes[{i}]"), v, base_dir) for i, v in enumerate(raw))
    owner, raw = _pick(top, grid, grid_path, "propellers")
    propellers = None
    if owner is not None:
        propellers = tuple(_propeller(_at(owner, f"propellers[{i}]"), v) for i, v in enumerate(raw))
    owner, raw = _pick(top, grid, grid_path, "batteries")
    batteries = None
    if owner is not None:
        batteries = tuple(_battery(_at(owner, f"batteries[{i}]"), v) for i, v in enumerate(raw))
    fields_axes = _fields(top, grid, grid_path)
    owner, raw = _pick(top, grid, grid_path, "scenarios")
    if owner is None:
        raise FieldProblem(
            "missing; expected a list of scenario names (hover, climb_max, ...)", _at(grid_path, "scenarios")
        )
    scenarios: list[ScenarioChoice] = []
    for i, item in enumerate(raw):
        scenarios.extend(_scenarios(_at(owner, f"scenarios[{i}]"), item, base_dir))
    seeds_owner, raw = _pick(top, grid, grid_path, "seeds")
    seeds: tuple[int, ...] = (0,) if seeds_owner is None else raw
    owner, raw = _pick(top, grid, grid_path, "perturb")
    perturb = (raw or PerturbSpec()).model_dump()
    if len(seeds) > 1 and not any(perturb.values()):
        fixed = [s.name for s in scenarios if "seed" not in s.params]
        if fixed:
            raise FieldProblem(
                f"{len(seeds)} seeds, but nothing in this grid is random ({', '.join(sorted(set(fixed)))} "
                "take no 'seed' parameter): give 'perturb' (initial-state noise drawn from the seed) or one seed",
                _at(seeds_owner or "", "seeds"),
            )
    return Grid(name, airframes, propellers, batteries, fields_axes, tuple(scenarios), seeds, perturb, grid_path)


def _airframe(where: str, value: str, base_dir: Path) -> AirframeChoice:
    if not value.strip():
        raise FieldProblem(f"expected an airframe name (x4, h6, ...) or a YAML path, got {value!r}", where)
    text = value.strip()
    is_path = text.lower().endswith((".yaml", ".yml")) or "/" in text
    try:
        path = find_airframe_file(base_dir / text if is_path and not Path(text).is_absolute() else text)
    except AirframeError:
        if is_path:
            raise FieldProblem(
                f"no such airframe file {excerpt(text)!r} (paths are relative to the sweep file)", where
            ) from None
        known = list(shipped_airframes())
        raise FieldProblem(
            f"unknown airframe {excerpt(text)!r}{suggest(text, known)}; known airframes: {', '.join(known)}", where
        ) from None
    return AirframeChoice(text, path, where)


def _propeller_name(where: str, raw: Any) -> str:

    try:
        return get_propeller(raw).name
    except KeyError as exc:
        raise FieldProblem(str(exc.args[0]) if exc.args else f"unknown propeller {raw!r}", where) from None
    except MjrotorError as exc:
        raise FieldProblem(f"cannot read the propeller database: {exc}", where) from None


def _propeller(where: str, value: Any) -> PropellerChoice:
    if isinstance(value, PropellerPairSpec):
        top = _propeller_name(f"{where}.top", value.top)
        bottom = _propeller_name(f"{where}.bottom", value.bottom) if value.bottom is not None else None
        return PropellerChoice(top, bottom, where)
    if isinstance(value, str) and "/" in value:
        parts = [p.strip() for p in value.split("/")]
        if len(parts) != 2 or not all(parts):
            raise FieldProblem(f"expected TOP/BOTTOM (two propeller names), got {excerpt(value)!r}", where)
        return PropellerChoice(_propeller_name(where, parts[0]), _propeller_name(where, parts[1]), where)
    return PropellerChoice(_propeller_name(where, value), None, where)


def _battery(where: str, value: Any) -> BatteryChoice:
    label = value.get(BATTERY_LABEL_KEY)
    body = {k: copy.deepcopy(v) for k, v in value.items() if k != BATTERY_LABEL_KEY}
    if not body:
        raise FieldProblem("an empty battery: give at least one of " + ", ".join(BATTERY_KEYS), where)
    if label is None:
        label = ",".join(f"{k}={_short(v)}" for k, v in body.items())
    return BatteryChoice(label, body, where)


def _short(value: Any) -> str:
    return json.dumps(value, separators=(",", ":")) if not isinstance(value, str) else value


def _fields(top: Axes, grid: Axes | None, grid_path: str) -> tuple[FieldAxis, ...]:
    merged: dict[str, tuple[str, list]] = {}
    for owner, axes in (("", top), (grid_path, grid)):
        if axes is None or axes.fields is None:
            continue
        for key, values in axes.fields.items():
            merged[str(key)] = (_at(owner, f"fields.{key}"), values)
    out = []
    for key, (where, values) in merged.items():
        try:
            path = parse_path(key)
        except PathError as exc:
            raise FieldProblem(str(exc), where) from None
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
        out.append(FieldAxis(path, tuple(values), numeric, where))
    return tuple(out)


def _scene(where: str, value: str, base_dir: Path) -> str:
    """A scene entry as a run carries it: a shipped name as is, a file as an absolute path
    (relative to the sweep file), checked by loading it."""
    shipped = shipped_scenes()
    relative = value not in shipped and value.endswith(".xml") and not Path(value).is_absolute()
    try:
        _, path = load_scene(str(base_dir / value) if relative else value)
    except InputError as exc:
        raise FieldProblem(str(exc), where) from None
    return value if value in shipped else str(path.resolve())


def _spawn_for(where: str, spawn: str | None, scene: str) -> str | None:
    """The spawn entry, checked against ``scene`` (a site must be one of its sites)."""
    if spawn is None:
        return None
    try:
        parsed = parse_spawn(spawn, "spawn")
    except InputError as exc:
        raise FieldProblem(str(exc).removeprefix("spawn: "), where) from None
    if parsed.site is not None:
        sites = site_names(load_scene(scene)[0])
        if parsed.site not in sites:
            raise FieldProblem(f"scene {scene} has no site {parsed.site!r}{suggest(parsed.site, sites)}; its sites: "
                               f"{', '.join(sites) or 'none'}", where)
    return spawn


def _scenarios(where: str, item: Any, base_dir: Path) -> list[ScenarioChoice]:

    if isinstance(item, str):
        spec = ScenarioSpec(name=item)
        name_at = where
    else:
        spec = item
        name_at = f"{where}.name"
    names = scenario_names()
    if spec.name not in names:
        raise FieldProblem(
            f"unknown scenario {excerpt(spec.name)!r}{suggest(spec.name, names)}; known scenarios: {', '.join(names)}",
            name_at,
        )
    sc = get_scenario(spec.name)
    durations = spec.duration if isinstance(spec.duration, list) else [spec.duration]
    axes = [[(key, v) for v in (value if isinstance(value, list) else [value])] for key, value in spec.params.items()]
    winds = list(spec.wind) if isinstance(spec.wind, list) else [spec.wind]
    for i, text in enumerate(winds):
        at = f"{where}.wind[{i}]" if isinstance(spec.wind, list) else f"{where}.wind"
        if isinstance(text, dict):  # a wind section: validated here, carried as canonical JSON text
            try:
                winds[i] = canonical_json(validate(WindSpec, text).model_dump(mode="json"))
            except FieldProblem as exc:
                raise FieldProblem(exc.message, f"{at}.{exc.path}" if exc.path else at) from None
        elif text is not None:
            try:
                parse_wind_argument(text)
            except InputError as exc:
                raise FieldProblem(str(exc).replace("--wind ", "", 1), at) from None
    estimators = list(spec.estimator) if isinstance(spec.estimator, list) else [spec.estimator]
    estimators = [None if e == "truth" and not isinstance(spec.estimator, list) else e for e in estimators]
    if any(e not in (None, "truth") for e in estimators) and not sc.closed_loop:
        at = f"{where}.estimator"
        raise FieldProblem(f"scenario {spec.name!r} is open loop: an estimator needs a closed-loop scenario", at)
    raw_scenes = spec.scene if isinstance(spec.scene, list) else [spec.scene]
    scenes: list[tuple[str | None, str | None]] = []
    for i, value in enumerate(raw_scenes):
        at = f"{where}.scene[{i}]" if isinstance(spec.scene, list) else f"{where}.scene"
        if value is None:
            scenes.append((None, None))
            continue
        resolved = _scene(at, value, base_dir)
        scenes.append((resolved, _spawn_for(f"{where}.spawn", spec.spawn, resolved)))
    if sc.on_ground and any(sc_ is None for sc_, _ in scenes):  # free air: Simulator, BatchSimulator, no ground
        raise FieldProblem(
            f"scenario {spec.name!r} starts on the ground: a sweep flies it in a scene only (scene: room, field or "
            f"an MJCF file with a floor), or fly it with mjrotor run AIRFRAME --scenario {spec.name} (docs/world.md)",
            name_at,
        )
    if spec.spawn is not None and all(sc_ is None for sc_, _ in scenes):
        raise FieldProblem("a spawn pose needs a scene (scene: room, field or an MJCF file)", f"{where}.spawn")
    out = []
    for duration in durations:
        dur = sc.duration if duration is None else float(duration)
        for combo in itertools.product(*axes):
            try:
                params = sc.params(dict(combo))
            except InputError as exc:
                bad = next((k for k in spec.params if k not in sc.defaults), None)
                raise FieldProblem(str(exc), f"{where}.params.{bad}" if bad else f"{where}.params") from None
            for air in winds:
                for scene_, spawn_ in scenes:
                    for est in estimators:
                        out.append(ScenarioChoice(spec.name, dur, params, sc.closed_loop, where, air, scene_, spawn_,
                                                  est))
    return out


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
                af = parse_airframe(data, source=str(choice.path), lines=lines, default_name=choice.path.stem,
                                    allow_infeasible=True)  # a run that cannot hover fails on its own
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
            af = parse_airframe(spec, source=_describe_source(choice, prop, bat, axes, combo), lines=base.lines,
                                allow_infeasible=True)  # a run that cannot hover fails on its own (the worker says why)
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
        inputs.update({"scenario": sc.name, "duration_s": sc.duration, "model": self.spec.model})
        if sc.wind is not None:
            inputs["wind"] = sc.wind
        if sc.scene is not None:
            inputs["scene"] = sc.scene
            inputs["spawn"] = sc.spawn
        if sc.estimator is not None:
            inputs["estimator"] = sc.estimator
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
        if sc.wind is not None:  # only then: the run ids of sweeps without wind stay as they were
            resolved["wind"] = sc.wind
        if self.spec.model != "full":  # likewise
            resolved["model"] = self.spec.model
        if self.spec.allow_infeasible:
            resolved["allow_infeasible"] = True
        if sc.scene is not None:  # only then, as for the wind
            resolved["scene"] = {"scene": sc.scene, "spawn": sc.spawn}
        if sc.estimator is not None:  # likewise
            resolved["estimator"] = sc.estimator
        backend, key = backend_for(af, sc.name, sc.closed_loop, sc.duration, params)
        # a flight in a scene flies alone in its world; one on an estimate has its own sensors and estimator
        if sc.scene is not None or sc.estimator not in (None, "truth"):
            backend, key = "single", None
        if sc.wind is not None and key is not None:
            key = (*key, sc.wind, seed if "dryden" in sc.wind else None)  # a batch shares its wind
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
            wind=sc.wind,
            scene=sc.scene,
            spawn=sc.spawn,
            estimator=sc.estimator,
            model=self.spec.model,
            allow_infeasible=self.spec.allow_infeasible,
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


MAX_SWEEP_RUNS = 100_000  # runs in one sweep (each is validated and listed before any flies)


def max_sweep_runs() -> int:
    """The limit in force: ``MJROTOR_MAX_SWEEP_RUNS`` if set, else :data:`MAX_SWEEP_RUNS`."""
    return env_limit("MJROTOR_MAX_SWEEP_RUNS", MAX_SWEEP_RUNS)


def expand(spec: SweepSpec) -> list[RunPoint]:
    """Every run of the sweep, validated, in grid order (duplicates listed once). A grid larger
    than :func:`max_sweep_runs` is refused at once, from the sizes of its axes (bounded work:
    a 1,000 x 1,000 grid is never expanded)."""
    limit = max_sweep_runs()
    if spec.size > limit:
        sizes = ", ".join(f"{g.name!r}: {_axes(g)}" for g in spec.grids if g.size)
        raise spec.error(
            None,
            f"refused: the sweep has {spec.size:,} runs ({sizes}), more than the {limit:,} one sweep may have "
            "(MJROTOR_MAX_SWEEP_RUNS raises the limit); split it into several sweeps",
        )
    return Expander(spec).points()


def _axes(grid: Grid) -> str:
    """``2 airframes x 1000 mass x 3 scenarios`` (the axes with more than one value)."""
    axes = [(len(grid.airframes), "airframes"), (len(grid.propellers or ()), "propellers"),
            (len(grid.batteries or ()), "batteries")]
    axes += [(len(a.values), str(a.path)) for a in grid.fields]
    axes += [(len(grid.scenarios), "scenarios"), (len(grid.seeds), "seeds")]
    shown = [f"{n:,} {what}" for n, what in axes if n > 1]
    return " x ".join(shown) or "1 run"
