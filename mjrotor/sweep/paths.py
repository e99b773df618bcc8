"""Airframe field paths: parse ``rotors[*].tilt_deg``, check them against the airframe schema, set them.

A path is dotted keys with optional list indices: ``mass``, ``propulsion.omega_max``,
``rotors[0].spin``, ``rotors[*].axis`` (``*``: every rotor), ``inertia[2]``. The keys are checked
against the airframe schema (:mod:`mjrotor.model.schema`) before any run, so a typo
is reported with a suggestion; the value itself is checked later by re-validating the whole
airframe with :func:`mjrotor.parse_airframe`.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from typing import Any

from ..model.schema import AirframeSpec
from ..util.validation import schema_paths, suggest

# the mappings of an airframe spec and their keys ("[]": an element of a list), and the fields
# whose value is a list that may be indexed: both read from the airframe schema itself
SCHEMA, LISTS = schema_paths(AirframeSpec)
SIMULATION_KEYS = SCHEMA["simulation"]
DRAG_KEYS = SCHEMA["drag"]
# keys that, when set, make the listed sibling keys meaningless (a propeller sets b and d)
DISPLACES = {"propeller": ("b", "d")}

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\*|\d+)\]|(\.)")


class PathError(ValueError):
    """A field path that does not parse or names no airframe field."""


@dataclass(frozen=True)
class FieldPath:
    """A parsed path: steps are keys (str) or indices (int, or None for ``*``)."""

    text: str
    steps: tuple[str | int | None, ...]

    def __str__(self) -> str:
        return self.text


def parse_path(text: str) -> FieldPath:
    """Parse and check a field path against the airframe schema; PathError if it is bad."""
    if not isinstance(text, str) or not text.strip():
        raise PathError("a field path must be a non-empty string such as 'mass' or 'rotors[*].tilt_deg'")
    steps: list[str | int | None] = []
    pos = 0
    expect_key = True
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise PathError(f"cannot read the field path {text!r} at {text[pos:]!r}")
        key, index, dot = m.groups()
        if key is not None:
            if not expect_key:
                raise PathError(f"cannot read the field path {text!r}: a '.' must separate keys")
            steps.append(key)
            expect_key = False
        elif index is not None:
            if expect_key:
                raise PathError(f"cannot read the field path {text!r}: an index must follow a key")
            steps.append(None if index == "*" else int(index))
        else:
            assert dot
            if expect_key:
                raise PathError(f"cannot read the field path {text!r}: a key must follow '.'")
            expect_key = True
        pos = m.end()
    if expect_key:
        raise PathError(f"cannot read the field path {text!r}: it ends in '.'")
    _check_schema(steps)
    return FieldPath(text, tuple(steps))


def _check_schema(steps: list[str | int | None]) -> None:
    node = ""  # schema name of the current position
    for step in steps:
        if isinstance(step, str):
            if node not in SCHEMA:
                raise PathError(f"'{node}' is a value, not a mapping; it has no field {step!r}")
            keys = SCHEMA[node]
            if step not in keys:
                where = f"in '{node}'" if node else "of an airframe"
                raise PathError(f"unknown field {step!r}{suggest(step, keys)} {where}; known fields: {', '.join(keys)}")
            node = f"{node}.{step}" if node else step
        else:
            if node not in LISTS:
                raise PathError(f"'{node}' is not a list; only {', '.join(sorted(LISTS))} can be indexed")
            node = f"{node}[]"
    # a path may stop at a mapping (set a whole section) or at a value


def set_path(spec: dict, path: FieldPath, value: Any) -> dict:
    """A deep copy of ``spec`` with ``value`` at ``path``. Missing mappings are created; a missing
    list, or an index past its end, is a PathError (an airframe with a named ``layout`` has no
    ``rotors`` list to index)."""
    out = copy.deepcopy(spec)
    _assign(out, path.steps, copy.deepcopy(value), "")
    return out


def _assign(node: Any, steps: tuple[str | int | None, ...], value: Any, where: str) -> None:
    step, rest = steps[0], steps[1:]
    if isinstance(step, str):
        if not isinstance(node, dict):
            raise PathError(f"'{where}' is not a mapping in this airframe")
        here = f"{where}.{step}" if where else step
        if not rest:
            node[step] = value
            for other in DISPLACES.get(step, ()):
                node.pop(other, None)
            return
        if node.get(step) is None:
            if rest and not isinstance(rest[0], str):
                hint = " (it uses a named layout)" if step == "rotors" and "layout" in node else ""
                raise PathError(f"this airframe has no '{here}' list{hint}")
            node[step] = {}
        _assign(node[step], rest, value, here)
        return
    if not isinstance(node, list):
        raise PathError(f"'{where}' is not a list in this airframe")
    indices = range(len(node)) if step is None else [step]
    for i in indices:
        if i >= len(node):
            raise PathError(f"'{where}' has {len(node)} entries, no index {i}")
        here = f"{where}[{i}]"
        if not rest:
            node[i] = copy.deepcopy(value)
        else:
            _assign(node[i], rest, value, here)


def touches(path: FieldPath, error_path: str | None) -> bool:
    """Whether an airframe error at ``error_path`` (e.g. ``rotors[2].tilt_deg``) lies on ``path``."""
    if not error_path:
        return False
    pattern = re.escape(path.text).replace(r"\[\*\]", r"\[\d+\]")
    return re.match(pattern + r"($|[.\[])", error_path) is not None
