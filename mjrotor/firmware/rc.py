"""RC scripts: what the pilot's sticks and switches do, as a time table (or a Python function).

A script is a small YAML file (or a shipped one by name: ``angle_hover``, ``acro_roll_step``)::

    description: arm, take off in angle mode, hover, land, disarm
    hover: [6.0, 16.0]        # s: the hover phase (the metric max_tilt_deg is taken over it)
    steps:
      - {at: 0.0, arm: false, mode: angle, throttle: 0.0}
      - {at: 2.0, arm: true}
      - {at: 4.0, throttle: 0.5, ramp: true}   # from the previous step's values, linearly
      - {at: 18.0, arm: false}

Each step holds from its time ``at`` (s, increasing) to the next; the channels it does not name keep
their values. Sticks are normalised: ``roll``, ``pitch``, ``yaw`` in [-1, 1] (right, nose down,
nose right positive, as the sticks move: full right roll is 1), ``throttle`` in [0, 1] or relative
to the airframe's hover throttle (``hover``, ``hover+0.1``, ``hover-0.05``: the stick at which the
firmware's motor outputs would hold the vehicle's weight, worked out by the firmware link), or
``hold H``: a pilot keeps the vehicle H m above its take-off point with the throttle stick (a
negative H below it: a landing; the bridge's :data:`~mjrotor.firmware.bridge.PILOT_KP`); switches:
``arm`` (true or false) and ``mode`` (``acro``, ``horizon``, ``angle``). ``ramp: true`` moves the
sticks linearly from the previous step's values to this step's over the time between them (the
switches change at ``at``). ``duration`` (s) defaults to the last step's time plus one second.

A Python callable ``f(t) -> dict`` with the same keys stands in for a file
(:func:`callable_script`); it is called once per firmware loop and the keys it leaves out hold.
The firmware link turns the values into its own channels (Betaflight: microseconds, AETR, the
switches on AUX1 and AUX2).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..util.errors import InputError
from ..util.suggest import suggest
from ..util.yamlio import LineMap, SpecError, excerpt, line_of, read_yaml_file

# the neutral channel order every firmware link reads: sticks, then switches
CHANNELS = ("roll", "pitch", "throttle", "yaw", "arm", "mode")
STICKS = ("roll", "pitch", "throttle", "yaw")
MODES = ("acro", "horizon", "angle")  # mode channel values 0, 1, 2
ROLL, PITCH, THROTTLE, YAW, ARM, MODE = range(6)
STEP_KEYS = ("at", "ramp", *CHANNELS)
TOP_KEYS = ("description", "duration", "hover", "steps")
MAX_STEPS = 10_000
START = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # centred sticks, throttle down, disarmed, acro
HOLD = re.compile(r"^hold\s+([+-]?(?:\d+(?:\.\d*)?|\.\d+))$")
HOVER = re.compile(r"^hover(?:\s*([+-])\s*(\d+(?:\.\d*)?|\.\d+))?$")


@dataclass
class RcScript:
    """A time table of the neutral channels (:data:`CHANNELS`): ``times`` (K,) and ``values``
    (K, 6) from each time on; ``ramps[k]``: the sticks move linearly into step k."""

    name: str
    source: str
    description: str
    times: np.ndarray
    values: np.ndarray
    ramps: np.ndarray
    duration: float
    hover: tuple[float, float] | None = None
    hover_offsets: np.ndarray | None = None  # (K,) throttle relative to the hover throttle (NaN: absolute)
    holds: np.ndarray | None = None  # (K,) height (m) the pilot holds with the throttle from step k (NaN: none)
    _k: int = field(default=0, repr=False)

    def resolved(self, hover_throttle: float) -> RcScript:
        """The script with its hover-relative throttles (``hover+0.1``) made absolute."""
        values = self.values.copy()
        if self.hover_offsets is not None:
            rel = ~np.isnan(self.hover_offsets)
            values[rel, THROTTLE] = np.clip(hover_throttle + self.hover_offsets[rel], 0.0, 1.0)
        return RcScript(self.name, self.source, self.description, self.times, values, self.ramps, self.duration,
                        self.hover, None, self.holds)

    def hold_at(self) -> float:
        """The height the pilot holds at the step :meth:`at` last returned (NaN: the throttle is as given)."""
        return math.nan if self.holds is None else float(self.holds[self._k])

    def at(self, t: float) -> np.ndarray:
        """The channel values at time ``t`` (s); fast for increasing ``t`` (a cursor)."""
        times = self.times
        k = self._k
        if k >= len(times) or times[k] > t:
            k = 0
        while k + 1 < len(times) and times[k + 1] <= t:
            k += 1
        self._k = k
        if k + 1 < len(times) and self.ramps[k + 1] and t > times[k]:  # ramping into the next step
            a = (t - times[k]) / (times[k + 1] - times[k])
            out = self.values[k].copy()
            out[:4] += a * (self.values[k + 1, :4] - self.values[k, :4])
            return out
        return self.values[k]

    def changes(self, channel: int) -> list[tuple[float, float]]:
        """(time, new value) of each change of a switch channel (ARM, MODE), the first value included."""
        out: list[tuple[float, float]] = []
        for t, v in zip(self.times, self.values[:, channel], strict=True):
            if not out or v != out[-1][1]:
                out.append((float(t), float(v)))
        return out


class CallableScript:
    """A Python function of time as the RC script (see the module docstring)."""

    def __init__(self, fn: Callable[[float], Mapping[str, Any]], duration: float, name: str = "callable",
                 hover: tuple[float, float] | None = None) -> None:
        if not callable(fn):
            raise InputError(f"an RC script must be a YAML file, a shipped name or a callable, got {type(fn).__name__}")
        self.fn = fn
        self.name = name
        self.source = f"<{name}>"
        self.description = getattr(fn, "__doc__", None) or name
        self.duration = float(duration)
        self.hover = hover
        self._last = START.copy()
        self._hold = math.nan
        self.hover_throttle: float | None = None  # set by the link (a "hover" throttle needs it)
        self._arm: list[tuple[float, float]] = []
        self._mode: list[tuple[float, float]] = []

    def at(self, t: float) -> np.ndarray:
        raw = self.fn(t)
        if not isinstance(raw, Mapping):
            raise InputError(f"RC script {self.name}: at t = {t:g} s it returned {type(raw).__name__}, expected a dict "
                             f"of {', '.join(CHANNELS)}")
        out = self._last.copy()
        for key, value in raw.items():
            i = channel_index(str(key), self.source, None)
            offset = hover_offset(value) if key == "throttle" else None
            held = hold_height(value) if key == "throttle" else None
            if held is not None:
                self._hold = held
                continue
            if key == "throttle":
                self._hold = math.nan
            if offset is not None:
                if self.hover_throttle is None:
                    raise InputError(f"RC script {self.name}: a 'hover' throttle needs the firmware's hover throttle")
                out[i] = min(max(self.hover_throttle + offset, 0.0), 1.0)
            else:
                out[i] = channel_value(str(key), value, self.source, None)
        for ch, log in ((ARM, self._arm), (MODE, self._mode)):
            if not log or log[-1][1] != out[ch]:
                log.append((t, float(out[ch])))
        self._last = out
        return out

    def changes(self, channel: int) -> list[tuple[float, float]]:
        return list(self._arm if channel == ARM else self._mode)

    def hold_at(self) -> float:
        return self._hold

    def resolved(self, hover_throttle: float) -> CallableScript:
        self.hover_throttle = hover_throttle
        return self


Script = RcScript | CallableScript


def callable_script(fn: Callable[[float], Mapping[str, Any]], duration: float, *, name: str = "callable",
                    hover: tuple[float, float] | None = None) -> CallableScript:
    return CallableScript(fn, duration, name, hover)


def _where(source: str, lines: LineMap | None, path: str) -> str:
    line = line_of(lines, path) if lines is not None else None
    return f"{source}:{line}: {path}" if line is not None else f"{source}: {path}"


def channel_index(key: str, source: str, lines: LineMap | None, path: str = "") -> int:
    if key not in CHANNELS:
        where = _where(source, lines, path) if path else source
        raise InputError(f"{where}: unknown channel {excerpt(repr(key))}{suggest(key, CHANNELS)}; the channels are "
                         f"{', '.join(CHANNELS)}")
    return CHANNELS.index(key)


def hover_offset(value: Any) -> float | None:
    """The offset of a hover-relative throttle (``hover`` 0, ``hover+0.1`` 0.1), None for a number."""
    if not isinstance(value, str):
        return None
    m = HOVER.match(value.strip())
    if m is None:
        return None
    return 0.0 if m.group(1) is None else float(m.group(1) + m.group(2))


def hold_height(value: Any) -> float | None:
    """The height of a ``hold H`` throttle (m), None for anything else."""
    if not isinstance(value, str):
        return None
    m = HOLD.match(value.strip())
    return None if m is None else float(m.group(1))


def channel_value(key: str, value: Any, source: str, lines: LineMap | None, path: str = "") -> float:
    """A channel's value as the neutral number (sticks as given, arm 0/1, mode 0/1/2)."""
    where = _where(source, lines, path) if path else f"{source}: {key}"
    if key == "arm":
        if not isinstance(value, bool):
            raise InputError(f"{where}: arm must be true or false, got {excerpt(repr(value))}")
        return 1.0 if value else 0.0
    if key == "mode":
        if value not in MODES:
            raise InputError(f"{where}: mode must be one of {', '.join(MODES)}, got {excerpt(repr(value))}"
                             + (suggest(value, MODES) if isinstance(value, str) else ""))
        return float(MODES.index(value))
    low = 0.0 if key == "throttle" else -1.0
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or \
            not low <= value <= 1.0:
        also = " or hover, hover+X, hover-X, hold H" if key == "throttle" else ""
        raise InputError(f"{where}: {key} must be a number in [{low:g}, 1]{also}, got {excerpt(repr(value))}")
    return float(value)


def parse_script(data: Any, lines: LineMap | None, source: str, name: str) -> RcScript:
    """An :class:`RcScript` from YAML data (InputError naming the file, line and field)."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: an RC script is a mapping with 'steps' (a list), got {type(data).__name__}")
    for key in data:
        if key not in TOP_KEYS:
            raise InputError(f"{_where(source, lines, str(key))}: unknown field{suggest(str(key), TOP_KEYS)}; an RC "
                             f"script has {', '.join(TOP_KEYS)}")
    steps = data.get("steps")
    if not isinstance(steps, list) or not steps:
        raise InputError(f"{_where(source, lines, 'steps')}: expected a list of steps ({{at: seconds, channel: "
                         "value, ...}})")
    if len(steps) > MAX_STEPS:
        raise InputError(f"{_where(source, lines, 'steps')}: {len(steps)} steps, at most {MAX_STEPS}")
    times: list[float] = []
    rows: list[np.ndarray] = []
    ramps: list[bool] = []
    offsets: list[float] = []
    holds: list[float] = []
    current = START.copy()
    offset = hold = math.nan
    for k, step in enumerate(steps):
        path = f"steps[{k}]"
        if not isinstance(step, dict):
            raise InputError(f"{_where(source, lines, path)}: a step is a mapping {{at: seconds, channel: value}}")
        if "at" not in step:
            raise InputError(f"{_where(source, lines, path)}: a step needs 'at' (its time, s)")
        at = step["at"]
        if isinstance(at, bool) or not isinstance(at, (int, float)) or not math.isfinite(at) or at < 0:
            raise InputError(f"{_where(source, lines, path + '.at')}: expected a time >= 0 s, got {excerpt(repr(at))}")
        if times and at <= times[-1]:
            raise InputError(f"{_where(source, lines, path + '.at')}: {at:g} s is not after the previous step's "
                             f"{times[-1]:g} s")
        if k == 0 and at != 0:
            raise InputError(f"{_where(source, lines, path + '.at')}: the first step is at 0 s, got {at:g}")
        ramp = step.get("ramp", False)
        if not isinstance(ramp, bool):
            raise InputError(f"{_where(source, lines, path + '.ramp')}: expected true or false, got "
                             f"{excerpt(repr(ramp))}")
        if ramp and k == 0:
            raise InputError(f"{_where(source, lines, path + '.ramp')}: the first step has nothing to ramp from")
        if ramp and not math.isnan(hold):
            raise InputError(f"{_where(source, lines, path + '.ramp')}: the previous step holds a height (the pilot "
                             "flies the throttle): give this step's throttle without a ramp")
        for key, value in step.items():
            if key in ("at", "ramp"):
                continue
            i = channel_index(str(key), source, lines, f"{path}.{key}")
            rel = hover_offset(value) if key == "throttle" else None
            held = hold_height(value) if key == "throttle" else None
            if held is not None:
                if ramp:
                    raise InputError(f"{_where(source, lines, path + '.ramp')}: a held height is not ramped (the pilot "
                                     "flies to it)")
                hold, offset, current[i] = held, math.nan, 0.0
            elif rel is not None:
                offset, hold, current[i] = rel, math.nan, math.nan
            else:
                current[i] = channel_value(str(key), value, source, lines, f"{path}.{key}")
                if key == "throttle":
                    offset = hold = math.nan
        times.append(float(at))
        rows.append(current.copy())
        ramps.append(ramp)
        offsets.append(offset)
        holds.append(hold)
    duration = data.get("duration", times[-1] + 1.0)
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not math.isfinite(duration) or \
            duration <= 0:
        raise InputError(f"{_where(source, lines, 'duration')}: expected a positive number of seconds, got "
                         f"{excerpt(repr(duration))}")
    hover = data.get("hover")
    if hover is not None:
        numbers = isinstance(hover, list) and len(hover) == 2 and all(
            isinstance(h, (int, float)) and not isinstance(h, bool) and math.isfinite(h) for h in hover)
        ok = numbers and 0 <= hover[0] < hover[1]
        if not ok:
            raise InputError(f"{_where(source, lines, 'hover')}: expected [start, end] in s with start < end, got "
                             f"{excerpt(repr(hover))}")
        hover = (float(hover[0]), float(hover[1]))
    description = data.get("description", name)
    if not isinstance(description, str):
        raise InputError(f"{_where(source, lines, 'description')}: expected text")
    relative, heights = np.array(offsets), np.array(holds)
    return RcScript(name, source, description, np.array(times), np.array(rows), np.array(ramps, dtype=bool),
                    float(duration), hover, relative if not np.all(np.isnan(relative)) else None,
                    heights if not np.all(np.isnan(heights)) else None)


def shipped_scripts() -> dict[str, Path]:
    """The RC scripts that ship with mjrotor, by name."""
    folder = resources.files("mjrotor.firmware") / "scripts"
    return {Path(str(p)).stem: Path(str(p)) for p in folder.iterdir() if str(p).endswith(".yaml")}


def load_script(name_or_path: str | Path) -> RcScript:
    """A shipped script by name, or a YAML file."""
    shipped = shipped_scripts()
    text = str(name_or_path)
    if text in shipped:
        path, name = shipped[text], text
    else:
        path = Path(text).expanduser()
        name = path.stem
        if not os.path.lexists(path):  # what exists but is no regular file is refused below, as what it is
            looks_like_a_path = "/" in text or text.endswith((".yaml", ".yml"))
            hint = "" if looks_like_a_path else suggest(text, shipped)
            shown = repr(text) if looks_like_a_path else excerpt(repr(text))  # a file named in full
            raise InputError(f"--rc {shown}: no such RC script{hint}; give a YAML file or one of "
                             f"{', '.join(sorted(shipped))}")
    try:
        data, lines = read_yaml_file(path)
    except SpecError as exc:
        where = f"{path}:{exc.line}" if exc.line else str(path)
        raise InputError(f"{where}: {exc.message}") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({exc.strerror})") from None
    return parse_script(data, lines, str(path), name)
