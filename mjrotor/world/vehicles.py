"""A vehicles file: the airframes of one world, each at its own spawn pose
(``mjrotor run --vehicles FILE.yaml``).

::

    scene: room                            # optional (mjrotor run --scene wins); a name or an MJCF file
    vehicles:
      - {airframe: h6, spawn: "-1,0,0"}    # a shipped name or a YAML file (relative to this file)
      - {airframe: hex_plus, spawn: [1, 0, 0, 180]}
      - {spawn: corner}                    # a site of the scene; no airframe: the command's

The vehicles of one world share a rotor count and a motor model (one engine steps them); each
flies the scenario with its own controller, in its own frame at its spawn. Bad input is one
line, ``FILE:LINE: vehicles[1].spawn: message``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field, field_validator

from ..model.airframe import Airframe, find_airframe_file, load_airframe
from ..model.schema.common import spawn_text
from ..util.errors import InputError, MjrotorError
from ..util.validation import SpecModel, bad, kind, suggest, validate
from ..util.yamlio import LineMap, SpecError, line_of, read_yaml_file
from .scene import Spawn, as_spawn, default_spawn, find_scene_file, load_scene, site_names

MAX_VEHICLES = 1024  # one world; a batch of independent worlds is the fleet's (docs/fleets.md)


class VehicleEntry(SpecModel):
    what: ClassVar[str] = "a vehicle: {airframe: NAME|FILE.yaml, spawn: 'x,y,z[,yaw_deg]'|SITE}"

    airframe: str | None = Field(None, description="A shipped airframe or a YAML file; default: the command's.")
    spawn: Any = Field(None, description="'x,y,z[,yaw_deg]', [x, y, z(, yaw_deg)] or a site of the scene; "
                                         "default: the scene's site 'spawn', else the origin.")

    @field_validator("spawn", mode="before")
    @classmethod
    def _spawn(cls, value: Any) -> Any:
        return spawn_text(value)


class VehiclesFile(SpecModel):
    what: ClassVar[str] = "a vehicles file: a mapping with vehicles (a list) and an optional scene"

    scene: str | None = Field(None, description="A shipped scene or an MJCF file (relative to this file).")
    vehicles: list[VehicleEntry] = Field(description="The vehicles, each an airframe and a spawn pose.")

    @field_validator("vehicles", mode="before")
    @classmethod
    def _count(cls, value: Any) -> Any:
        if not isinstance(value, list):
            raise bad(f"expected a list of vehicles, got {kind(value)}")
        if not 1 <= len(value) <= MAX_VEHICLES:
            raise bad(f"expected 1 to {MAX_VEHICLES:,} vehicles (N >= 1), got {len(value)}")
        return value


@dataclass(frozen=True)
class VehicleList:
    """What a vehicles file says, resolved: the scene (None: not given), an airframe and a spawn each."""

    source: str
    scene: str | None
    airframes: list[Airframe]
    spawns: list[Spawn]




def _error(source: str, lines: LineMap, where: str | None, message: str) -> InputError:
    line = line_of(lines, where)
    return InputError(f"{source}{f':{line}' if line else ''}:{f' {where}:' if where else ''} {message}")


def _relative(base: Path, text: str, suffixes: tuple[str, ...]) -> str:
    """A file named relative to the vehicles file (a shipped name stays as is)."""
    if text.endswith(suffixes) and not Path(text).is_absolute():
        return str(base / text)
    return text


def load_vehicles(path: str | Path, default: Airframe, scene: str | None = None) -> VehicleList:
    """Read and check a vehicles file; ``default`` flies where an entry names no airframe,
    ``scene`` (the command's) replaces the file's. InputError (FILE:LINE: field: message)."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise InputError(f"--vehicles {source}: no such file (give a whole number N >= 1 or a vehicles YAML file)")
    lines: LineMap = {}
    try:
        data, lines = read_yaml_file(path)
        spec = validate(VehiclesFile, data)
    except SpecError as exc:
        raise _error(source, lines, exc.path, exc.message) from None
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror}") from None
    base = path.parent
    where_scene = scene
    if where_scene is None and spec.scene is not None:
        try:
            where_scene = str(find_scene_file(_relative(base, spec.scene, (".xml",))))
        except MjrotorError as exc:
            raise _error(source, lines, "scene", str(exc)) from None
    airframes: list[Airframe] = []
    spawns: list[Spawn] = []
    loaded: dict[str, Airframe] = {}
    for i, entry in enumerate(spec.vehicles):
        if entry.airframe is None:
            af = default
        else:
            name = _relative(base, entry.airframe, (".yaml", ".yml"))
            if name not in loaded:
                try:
                    loaded[name] = load_airframe(find_airframe_file(name))
                except MjrotorError as exc:
                    raise _error(source, lines, f"vehicles[{i}].airframe", str(exc)) from None
            af = loaded[name]
        try:
            spawn = default_spawn(where_scene) if entry.spawn is None else as_spawn(entry.spawn, "spawn")
        except InputError as exc:
            raise _error(source, lines, f"vehicles[{i}].spawn", str(exc).removeprefix("spawn: ")) from None
        if spawn.site is not None:
            if where_scene is None:
                raise _error(source, lines, f"vehicles[{i}].spawn", f"site {spawn.site!r} needs a scene "
                             "(scene: in this file, or --scene)")
            sites = site_names(load_scene(where_scene)[0])
            if spawn.site not in sites:
                raise _error(source, lines, f"vehicles[{i}].spawn", f"scene {where_scene} has no site {spawn.site!r}"
                             f"{suggest(spawn.site, sites)}; its sites: {', '.join(sites) or 'none'}")
        airframes.append(af)
        spawns.append(spawn)
    counts = sorted({a.n_rotors for a in airframes})
    if len(counts) > 1:
        raise _error(source, lines, "vehicles", f"the vehicles of one world must share a rotor count, got {counts} "
                     f"({', '.join(dict.fromkeys(f'{a.name}: {a.n_rotors}' for a in airframes))})")
    return VehicleList(source, where_scene, airframes, spawns)

