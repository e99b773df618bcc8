"""References from a small YAML format or from command-line strings, validated.

YAML (one reference per file; errors name the file, the line and the field, as the airframe
loader does)::

    kind: waypoints            # hold | waypoints | figure8
    speed: 1.0                 # m/s, mean speed of segments that give no duration
    start_yaw_deg: 0
    waypoints:                 # minimum-jerk segments, rest to rest
      - {position: [0, 0, 1.5], duration: 2.5, hold: 0.5}   # duration: s from the previous point
      - {position: [1, 0, 1.5], yaw_deg: 90}

    kind: figure8
    center: [0, 0, 1.5]        # m
    size: 1.0                  # m, half-width (x = size sin phi, y = size/2 sin 2 phi)
    period: 5.0                # s per lap
    laps: 1
    ramp: 2.0                  # s to speed up (and to slow down at the end)
    yaw_deg: 0

    kind: hold
    position: [0, 0, 1]
    yaw_deg: 0

Command line (scenario ``track``): ``setpoint="x,y,z[,yaw_deg]"`` or
``waypoints="x,y,z;x,y,z;..."`` (each point may add ``,yaw_deg``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..util.errors import InputError
from ..util.suggest import suggest
from ..util.yamlio import Fields, LineMap, SpecError, read_yaml_file
from .reference import FigureEight, Hold, Reference, Waypoint, Waypoints

KINDS = ("hold", "waypoints", "figure8")
WAYPOINT_KEYS = ("position", "yaw_deg", "duration", "hold")


def _error(source: str, exc: SpecError) -> InputError:
    where = source + (f":{exc.line}" if exc.line is not None else "")
    field = f" {exc.path}:" if exc.path else ""
    return InputError(f"{where}:{field} {exc.message}")


def load_reference(path: str | Path, start: tuple[float, float, float], start_yaw: float = 0.0) -> Reference:
    """Read a reference YAML file. ``start``: where the vehicle is (a waypoint path begins there)."""
    p = Path(path)
    source = str(p)
    if not p.is_file():
        raise InputError(f"{source}: no such reference file")
    try:
        data, lines = read_yaml_file(p)
        return parse_reference(data, lines, start, start_yaw)
    except SpecError as exc:
        raise _error(source, exc) from None


def parse_reference(data: Any, lines: LineMap, start: tuple[float, float, float], start_yaw: float = 0.0) -> Reference:
    top = Fields(data, "", lines, what="a reference mapping (kind: hold | waypoints | figure8, ...)")
    kind = top.string("kind", required=True)
    if kind not in KINDS:
        raise top.error("kind", f"unknown reference kind {kind!r}{suggest(str(kind), KINDS)}; expected one of "
                        + ", ".join(KINDS))
    if kind == "hold":
        top.done(("kind", "position", "yaw_deg"))
        pos = top.vector("position", 3, required=True, unit="m, E-frame")
        return Hold(tuple(pos), math.radians(top.number("yaw_deg", 0.0) or 0.0))  # type: ignore[arg-type]
    if kind == "figure8":
        top.done(("kind", "center", "size", "period", "laps", "ramp", "yaw_deg"))
        center = top.vector("center", 3, required=True, unit="m, E-frame")
        return FigureEight(
            tuple(center),  # type: ignore[arg-type]
            size=top.number("size", 1.0, positive=True, unit="m") or 1.0,
            period=top.number("period", 5.0, positive=True, unit="s per lap") or 5.0,
            laps=top.number("laps", 1.0, positive=True) or 1.0,
            ramp=top.number("ramp", 2.0, positive=True, unit="s") or 2.0,
            yaw=math.radians(top.number("yaw_deg", 0.0) or 0.0),
        )
    top.done(("kind", "speed", "start_yaw_deg", "waypoints"))
    speed = top.number("speed", 1.0, positive=True, unit="m/s") or 1.0
    yaw0 = math.radians(top.number("start_yaw_deg", math.degrees(start_yaw)) or 0.0)
    items = top.require("waypoints", "a non-empty list of waypoints")
    if not isinstance(items, list) or not items:
        raise top.error("waypoints", "expected a non-empty list of waypoints ({position: [x, y, z], ...})")
    points = []
    for i, item in enumerate(items):
        f = Fields(item, f"waypoints[{i}]", lines, what="a waypoint mapping {position: [x, y, z], ...}")
        f.done(WAYPOINT_KEYS)
        pos = f.vector("position", 3, required=True, unit="m, E-frame")
        points.append(
            Waypoint(
                tuple(pos),  # type: ignore[arg-type]
                yaw=math.radians(f.number("yaw_deg", 0.0) or 0.0),
                duration=f.number("duration", None, positive=True, unit="s"),
                hold=f.number("hold", 0.0, nonnegative=True, unit="s") or 0.0,
            )
        )
    return Waypoints(start, points, start_yaw=yaw0, speed=speed)


def _numbers(text: str, what: str, sizes: tuple[int, ...]) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"{what}: expected comma-separated numbers, got {text!r}") from None
    if len(values) not in sizes or not all(math.isfinite(v) for v in values):
        counts = " or ".join(map(str, sizes))
        raise InputError(f"{what}: expected {counts} finite numbers (x,y,z[,yaw_deg]), got {text!r}")
    return values


def setpoint_from_text(text: str) -> Hold:
    """``"x,y,z"`` or ``"x,y,z,yaw_deg"`` -> a setpoint."""
    v = _numbers(text, "setpoint", (3, 4))
    return Hold((v[0], v[1], v[2]), math.radians(v[3]) if len(v) == 4 else 0.0)


def waypoints_from_text(
    text: str, start: tuple[float, float, float], speed: float = 1.0, hold: float = 0.0
) -> Waypoints:
    """``"x,y,z;x,y,z[,yaw_deg];..."`` -> minimum-jerk waypoints from ``start``."""
    chunks = [c for c in text.split(";") if c.strip()]
    if not chunks:
        raise InputError(f"waypoints: expected 'x,y,z;x,y,z;...', got {text!r}")
    points = []
    for k, chunk in enumerate(chunks):
        v = _numbers(chunk, f"waypoint {k + 1}", (3, 4))
        points.append(Waypoint((v[0], v[1], v[2]), yaw=math.radians(v[3]) if len(v) == 4 else 0.0, hold=hold))
    return Waypoints(start, points, speed=speed)
