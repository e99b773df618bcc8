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
from ..util.safeio import FileRefused, check_regular_file
from ..util.validation import FieldProblem, kind, suggest, validate
from ..util.yamlio import LineMap, SpecError, line_of, read_yaml_file
from .reference import FigureEight, Hold, Reference, Waypoint, Waypoints
from .refschema import KINDS as REFERENCE_KINDS
from .refschema import Figure8Spec, HoldSpec, WaypointsSpec

KINDS = tuple(REFERENCE_KINDS)


def _error(source: str, exc: SpecError | FieldProblem, lines: LineMap | None = None) -> InputError:
    line = exc.line if exc.line is not None else line_of(lines or {}, exc.path)
    where = source + (f":{line}" if line is not None else "")
    field = f" {exc.path}:" if exc.path else ""
    return InputError(f"{where}:{field} {exc.message}")




def load_reference(path: str | Path, start: tuple[float, float, float], start_yaw: float = 0.0) -> Reference:
    """Read a reference YAML file. ``start``: where the vehicle is (a waypoint path begins there)."""
    p = Path(path)
    source = str(p)
    try:
        check_regular_file(p)
    except FileRefused as exc:
        reason = "no such reference file" if exc.reason == "no such file" else exc.reason
        raise InputError(f"{source}: {reason}") from None
    try:
        data, lines = read_yaml_file(p)
    except SpecError as exc:
        raise _error(source, exc) from None
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror}") from None
    try:
        return parse_reference(data, lines, start, start_yaw)
    except FieldProblem as exc:
        raise _error(source, exc, lines) from None


def parse_reference(data: Any, lines: LineMap, start: tuple[float, float, float], start_yaw: float = 0.0) -> Reference:
    """The reference of a mapping (FieldProblem if it is bad); the schema is :mod:`.refschema`."""
    if not isinstance(data, dict):
        raise FieldProblem(f"expected a reference mapping (kind: hold | waypoints | figure8, ...), got {kind(data)}")
    name = data.get("kind")
    if name is None:
        raise FieldProblem("missing; expected a string (hold | waypoints | figure8)", "kind")
    if not isinstance(name, str) or name not in REFERENCE_KINDS:
        shown = name if isinstance(name, str) else kind(name)
        raise FieldProblem(
            f"unknown reference kind {shown!r}{suggest(str(name), KINDS)}; expected one of " + ", ".join(KINDS), "kind"
        )
    spec: HoldSpec | Figure8Spec | WaypointsSpec = validate(REFERENCE_KINDS[name], data)  # type: ignore[arg-type]
    if isinstance(spec, HoldSpec):
        return Hold(spec.position, math.radians(spec.yaw_deg))
    if isinstance(spec, Figure8Spec):
        return FigureEight(
            spec.center, size=spec.size, period=spec.period, laps=spec.laps, ramp=spec.ramp,
            yaw=math.radians(spec.yaw_deg),
        )
    assert isinstance(spec, WaypointsSpec)
    yaw0 = start_yaw if spec.start_yaw_deg is None else math.radians(spec.start_yaw_deg)
    points = [
        Waypoint(w.position, yaw=math.radians(w.yaw_deg), duration=w.duration, hold=w.hold) for w in spec.waypoints
    ]
    return Waypoints(start, points, start_yaw=yaw0, speed=spec.speed)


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
