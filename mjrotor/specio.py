"""Safe YAML reading with line numbers, and a field reader that validates mappings.

YAML is parsed with ``yaml.SafeLoader`` only: a ``!!python/...`` tag is an error, nothing in a
file is ever executed. Alongside the data, :func:`load_yaml` returns a map from field path
(``rotors[3].spin``) to the 1-based line it was written on, so errors can point at it.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import yaml

from .util import yamlsafe

LineMap = dict[str, int]


class SpecError(ValueError):
    """A bad field; the caller re-raises it as its own error type with the file attached."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None) -> None:
        self.message = message
        self.path = path
        self.line = line
        super().__init__(message)


def _walk(node: yaml.Node, path: str, lines: LineMap) -> None:
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for key_node, value_node in node.value:
            key = str(key_node.value)
            child = f"{path}.{key}" if path else key
            if key in seen:
                raise SpecError(f"duplicate key {_excerpt(key)!r}", child, key_node.start_mark.line + 1)
            seen.add(key)
            lines[child] = key_node.start_mark.line + 1
            _walk(value_node, child, lines)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, f"{path}[{i}]", lines)


def _yaml_error(exc: yaml.YAMLError, prefix: str = "") -> SpecError:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    if "maximum nesting depth" in str(problem):
        problem = f"refused: nested deeper than {yamlsafe.MAX_DEPTH} levels"
    elif "could not determine a constructor" in str(exc):
        problem = f"tag not allowed ({problem}); only plain YAML data is accepted"
    elif prefix:
        problem = prefix + str(problem)
    return SpecError(_excerpt(str(problem), 200), line=mark.line + 1 if mark else None)


def load_yaml(text: str) -> tuple[Any, LineMap]:
    """Parse YAML text safely, within the limits of :mod:`mjrotor.util.yamlsafe` (size, nesting,
    alias expansion; YAML 1.2 numbers); return (data, line map). Raises SpecError with the line."""
    try:
        node = yamlsafe.compose(text)
    except yamlsafe.YamlLimitError as exc:
        raise _yaml_error(exc, "refused: ") from None
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, "not valid YAML: ") from None
    lines: LineMap = {}
    if node is not None:
        _walk(node, "", lines)
    try:
        data = yamlsafe.construct(node)
    except yaml.YAMLError as exc:
        raise _yaml_error(exc) from None
    return data, lines


def read_yaml_file(path: Path) -> tuple[Any, LineMap]:
    """Read and parse a YAML file: at most ``MJROTOR_YAML_MAX_BYTES`` are read (a device or a
    huge file is refused, not slurped). OSError if it cannot be read."""
    limit = yamlsafe.max_bytes()
    with open(path, "rb") as fh:
        raw = fh.read(limit + 1)
    if len(raw) > limit:
        raise SpecError(f"refused: the file is larger than the limit of {limit:,} bytes (MJROTOR_YAML_MAX_BYTES)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError("not a text (UTF-8) file") from None
    return load_yaml(text)


def suggest(name: str, choices: list[str] | tuple[str, ...]) -> str:
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Fields:
    """Reads and validates one mapping of a spec; call :meth:`done` to reject unknown keys."""

    def __init__(self, data: Any, path: str, lines: LineMap, what: str = "a mapping") -> None:
        if not isinstance(data, Mapping):
            raise SpecError(f"expected {what}, got {_kind(data)}", path or None, lines.get(path))
        self.data = dict(data)
        self.path = path
        self.lines = lines
        self.used: set[str] = set()

    def child(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str | None, message: str) -> SpecError:
        p = self.child(key) if key else self.path
        return SpecError(message, p or None, self.lines.get(p))

    def has(self, key: str) -> bool:
        return key in self.data and self.data[key] is not None

    def raw(self, key: str, default: Any = None) -> Any:
        self.used.add(key)
        return self.data.get(key, default)

    def require(self, key: str, what: str) -> Any:
        self.used.add(key)
        if key not in self.data or self.data[key] is None:
            raise self.error(key, f"missing; expected {what}")
        return self.data[key]

    def number(
        self,
        key: str,
        default: float | None = None,
        *,
        required: bool = False,
        positive: bool = False,
        nonnegative: bool = False,
        unit: str = "",
    ) -> float | None:
        what = "a positive number" if positive else "a non-negative number" if nonnegative else "a number"
        if unit:
            what += f" ({unit})"
        value = self.require(key, what) if required else self.raw(key, default)
        if value is None:
            return None
        return check_number(value, what, positive=positive, nonnegative=nonnegative, err=lambda m: self.error(key, m))

    def string(self, key: str, default: str | None = None, *, required: bool = False) -> str | None:
        value = self.require(key, "a string") if required else self.raw(key, default)
        if value is None:
            return None
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {_kind(value)}")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {_kind(value)}")
        return value

    def vector(
        self, key: str, n: int, default: Any = None, *, required: bool = False, unit: str = ""
    ) -> list[float] | None:
        what = f"a list of {n} numbers" + (f" ({unit})" if unit else "")
        value = self.require(key, what) if required else self.raw(key, default)
        if value is None:
            return None
        return check_vector(value, n, what, err=lambda m: self.error(key, m))

    def done(self, allowed: tuple[str, ...] | None = None) -> None:
        allowed = tuple(allowed) if allowed is not None else tuple(self.used)
        for key in self.data:
            if key not in allowed:
                raise self.error(
                    str(key), f"unknown key {key!r}{suggest(str(key), allowed)}; allowed keys: {', '.join(allowed)}"
                )


def _kind(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({value})"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return f"the string {_excerpt(value)!r}"
    return f"{type(value).__name__} {_excerpt(repr(value))}"


def _excerpt(text: str, limit: int = 60) -> str:
    """At most ``limit`` characters of a text: a message never echoes a whole file."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_number(
    value: Any,
    what: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    err: Callable[[str], Exception],
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise err(f"expected {what}, got {_kind(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise err(f"expected {what}, got a non-finite number ({value})")
    if positive and x <= 0:
        raise err(f"expected {what}, got {value}")
    if nonnegative and x < 0:
        raise err(f"expected {what}, got {value}")
    return x


def check_vector(value: Any, n: int, what: str, *, err: Callable[[str], Exception]) -> list[float]:
    if not isinstance(value, list) or len(value) != n:
        raise err(
            f"expected {what}, got {_kind(value)}" + (f" of length {len(value)}" if isinstance(value, list) else "")
        )
    return [check_number(v, what, err=err) for v in value]
