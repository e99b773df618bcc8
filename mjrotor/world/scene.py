"""Scenes: any MJCF world, loaded as a ``mujoco.MjSpec``, and the spawn poses vehicles start from.

A scene is a plain MJCF file (MuJoCo loads it alone): its bodies and geoms are the obstacles, its
sites are named spawn places. Two ship with mjrotor (``assets/scenes/``): ``room`` (indoor: a floor,
four walls, a landing pad, a pillar, crates, a table) and ``field`` (outdoor: trees, rocks, a
shed, a gate, a mesh ramp). ``--scene`` takes a shipped name or a path.

A spawn pose is where a scenario's origin goes in the scene: ``x,y,z[,yaw_deg]``, or the name of
a site of the scene (its position and its heading). A scenario that starts 1 m up starts 1 m above
the spawn point, and its reference is moved (and turned) with it.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..util.errors import InputError
from ..util.suggest import suggest

SCENE_SUFFIXES = (".xml", ".mjcf")


def shipped_scene_dirs() -> list[Path]:
    """Folders of the shipped scenes: a source checkout's ``assets/scenes``, then the wheel's copy."""
    package = Path(__file__).resolve().parents[1]  # mjrotor/
    dirs = [package.parent / "assets" / "scenes", package / "data" / "assets" / "scenes"]
    return [d for d in dirs if d.is_dir()]


def shipped_scenes() -> dict[str, Path]:
    """Shipped scene names -> MJCF paths."""
    found: dict[str, Path] = {}
    for d in shipped_scene_dirs():
        for p in sorted(d.glob("*.xml")):
            found.setdefault(p.stem, p)
    return found


def find_scene_file(name_or_path: str | os.PathLike) -> Path:
    """The MJCF file of a shipped scene name or a path; InputError naming what was given."""
    text = str(name_or_path)
    p = Path(text)
    if p.suffix.lower() in SCENE_SUFFIXES or os.sep in text or p.is_file():
        if p.is_dir():
            raise InputError(f"scene {text}: is a directory; expected an MJCF file or a shipped scene name")
        if not p.is_file():
            raise InputError(f"scene {text}: no such file")
        return p
    shipped = shipped_scenes()
    if text in shipped:
        return shipped[text]
    raise InputError(
        f"unknown scene {text!r}{suggest(text, shipped)}; shipped scenes: {', '.join(shipped) or '(none found)'}"
        " (or give a path to an MJCF file)"
    )


def _first_line(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    return text[:300] if text else type(exc).__name__


def load_scene(name_or_path: str | os.PathLike) -> tuple[mujoco.MjSpec, Path]:
    """Parse a scene into an MjSpec (and compile it once, so that a broken world fails here,
    naming the file and MuJoCo's own message in one line)."""
    path = find_scene_file(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"scene {path}: cannot read it ({exc})") from None
    try:
        # from_file resolves meshes and textures relative to the scene's folder
        spec = mujoco.MjSpec.from_file(str(path))
        spec.compile()
    except (ValueError, mujoco.FatalError) as exc:
        raise InputError(f"scene {path}: MuJoCo cannot load it: {_first_line(exc)}") from None
    if not text.strip():
        raise InputError(f"scene {path}: the file is empty")
    return spec, path


@dataclass(frozen=True)
class Pose:
    """Where a scenario's origin goes: a position (m, world frame) and a heading (rad about +z)."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw: float = 0.0

    def offset(self, dx: float, dy: float) -> Pose:
        """This pose moved by (dx, dy) in its own heading's frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x, y, z = self.position
        return Pose((x + c * dx - s * dy, y + s * dx + c * dy, z), self.yaw)

    def describe(self) -> dict:
        return {"position_m": list(self.position), "yaw_deg": math.degrees(self.yaw)}


@dataclass(frozen=True)
class Spawn:
    """A spawn pose as given: numbers (``pose``) or a site of the scene (``site``)."""

    pose: Pose | None = None
    site: str | None = None

    def text(self) -> str:
        if self.site is not None:
            return f"site {self.site!r}"
        assert self.pose is not None
        return ",".join(f"{v:g}" for v in (*self.pose.position, math.degrees(self.pose.yaw)))


def parse_spawn(text: str, what: str = "--spawn") -> Spawn:
    """``x,y,z[,yaw_deg]`` (metres, degrees) or a site name."""
    raw = str(text).strip()
    if not raw:
        raise InputError(f"{what}: expected x,y,z[,yaw_deg] or the name of a site of the scene, got nothing")
    parts = [p.strip() for p in raw.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        if len(parts) == 1:
            return Spawn(site=raw)
        raise InputError(f"{what}: expected x,y,z[,yaw_deg] in m and degrees, got {raw!r}") from None
    if len(values) not in (3, 4) or not all(math.isfinite(v) for v in values):
        raise InputError(f"{what}: expected 3 or 4 finite numbers x,y,z[,yaw_deg], got {raw!r}")
    yaw = math.radians(values[3]) if len(values) == 4 else 0.0
    return Spawn(pose=Pose((values[0], values[1], values[2]), yaw))


def as_spawn(value, what: str = "spawn") -> Spawn:
    """A Spawn from what a user or a spec file gives: text, a list of 3 or 4 numbers, a Pose, a Spawn."""
    if isinstance(value, Spawn):
        return value
    if isinstance(value, Pose):
        return Spawn(pose=value)
    if isinstance(value, str):
        return parse_spawn(value, what)
    if isinstance(value, (list, tuple)) and not isinstance(value, str):
        return parse_spawn(",".join(str(v) for v in value), what)
    raise InputError(f"{what}: expected x,y,z[,yaw_deg] or a site name, got {value!r}")


def site_names(spec: mujoco.MjSpec) -> list[str]:
    return [s.name for s in spec.sites if s.name]


def resolve_spawn(spawn: Spawn, model: mujoco.MjModel, source: Path | str, what: str = "--spawn") -> Pose:
    """The pose of a spawn in a compiled scene (a site: its position and its heading)."""
    if spawn.pose is not None:
        return spawn.pose
    assert spawn.site is not None
    names = [model.site(i).name for i in range(model.nsite)]
    if spawn.site not in names:
        known = ", ".join(n for n in names if n) or "(the scene has no sites)"
        raise InputError(f"{what}: scene {source} has no site {spawn.site!r}{suggest(spawn.site, names)}; "
                         f"its sites: {known}")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    sid = model.site(spawn.site).id
    R = data.site_xmat[sid].reshape(3, 3)
    yaw = math.atan2(R[1, 0], R[0, 0])
    return Pose(tuple(float(v) for v in data.site_xpos[sid]), float(yaw))  # type: ignore[arg-type]


def grid_offsets(n: int, spacing: float) -> np.ndarray:
    """(n, 2) offsets of a formation on a grid (rows of ceil(sqrt(n))), centred on (0, 0)."""
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise InputError(f"the number of vehicles must be a whole number >= 1, got {n!r}")
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    out = np.array([(i % cols, i // cols) for i in range(n)], dtype=float) * spacing
    out -= np.array([(cols - 1) * spacing / 2, (rows - 1) * spacing / 2])
    return out


DEFAULT_SPAWN_SITE = "spawn"


def default_spawn(scene: str | os.PathLike | None) -> Spawn:
    """Where vehicles go when no spawn is given: the scene's site ``spawn`` if it has one, else the origin."""
    if scene is None:
        return Spawn(pose=Pose())
    spec, _ = load_scene(scene)
    return Spawn(site=DEFAULT_SPAWN_SITE) if DEFAULT_SPAWN_SITE in site_names(spec) else Spawn(pose=Pose())
