"""Safe YAML reading with line numbers.

YAML is parsed by :mod:`mjrotor.util.yamlsafe` (SafeLoader's plain data with YAML 1.2 numbers,
within limits on size, nesting and alias expansion): a ``!!python/...`` tag is an error, nothing
in a file is ever executed. Alongside the data, :func:`load_yaml` returns a map from field path
(``rotors[3].spin``) to the 1-based line it was written on, so errors can point at it.
Validation is the job of the spec models (:mod:`mjrotor.util.validation`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from . import yamlsafe
from .gcpause import gc_paused
from .safeio import FileRefused, read_regular_file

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
                raise SpecError(f"duplicate key {excerpt(key)!r}", child, key_node.start_mark.line + 1)
            seen.add(key)
            lines[child] = key_node.start_mark.line + 1
            _walk(value_node, child, lines)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, f"{path}[{i}]", lines)


def _yaml_error(exc: yaml.YAMLError, prefix: str = "", text: str | None = None) -> SpecError:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    line = mark.line + 1 if mark else None
    if isinstance(exc, yaml.reader.ReaderError):  # a character YAML does not allow (NUL, a C1 control)
        code = exc.character if isinstance(exc.character, int) else ord(exc.character)
        problem = f"character #x{code:04x} is not allowed in YAML ({exc.reason})"
        if text is not None:
            line = text.count("\n", 0, exc.position) + 1
    if "maximum nesting depth" in str(problem):
        problem = f"refused: nested deeper than {yamlsafe.MAX_DEPTH} levels"
    elif "could not determine a constructor" in str(exc):
        problem = f"tag not allowed ({problem}); only plain YAML data is accepted"
    elif prefix:
        problem = prefix + str(problem)
    return SpecError(excerpt(" ".join(str(problem).split()), 200), line=line)  # one line, whatever YAML said


def line_of(lines: LineMap, path: str | None) -> int | None:
    """The line of a field path (``rotors[2].spin``) in a file read by :func:`load_yaml`, else of
    the nearest mapping or list above it; None when not even the top level is known (an error
    then names the field without a line, never the file's first line)."""
    while path:
        if path in lines:
            return lines[path]
        cut = max(path.rfind("."), path.rfind("["))
        path = path[:cut] if cut > 0 else ""
    return None


def load_yaml(text: str) -> tuple[Any, LineMap]:
    """Parse YAML text safely, within the limits of :mod:`mjrotor.util.yamlsafe` (size, nesting,
    alias expansion; YAML 1.2 numbers); return (data, line map). Raises SpecError with the line.
    The garbage collector is paused meanwhile (linear time for a large file: :mod:`mjrotor.util.gcpause`)."""
    with gc_paused():
        return _load_yaml(text)


def _load_yaml(text: str) -> tuple[Any, LineMap]:
    try:
        node = yamlsafe.compose(text)
    except yamlsafe.YamlLimitError as exc:
        raise _yaml_error(exc, "refused: ") from None
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, "not valid YAML: ", text) from None
    lines: LineMap = {}
    if node is not None:
        _walk(node, "", lines)
    try:
        data = yamlsafe.construct(node)
    except yaml.YAMLError as exc:
        raise _yaml_error(exc) from None
    return data, lines


def read_yaml_file(path: Path, limit: int | None = None, limit_name: str = "MJROTOR_YAML_MAX_BYTES"
                   ) -> tuple[Any, LineMap]:
    """Read and parse a YAML file: a regular file of at most ``MJROTOR_YAML_MAX_BYTES`` (a FIFO,
    a device or a huge file is refused from what it is and its size, not read:
    :func:`mjrotor.util.safeio.read_regular_file`). SpecError (without the path) if it cannot be read."""
    limit = yamlsafe.max_bytes() if limit is None else limit
    try:
        raw = read_regular_file(path, limit, limit_name=limit_name)
    except FileRefused as exc:
        raise SpecError(exc.reason) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError("not a text (UTF-8) file") from None
    return load_yaml(text)


def excerpt(text: str, limit: int = 60) -> str:
    """At most ``limit`` characters of a text: a message never echoes a whole file."""
    return text if len(text) <= limit else text[: limit - 3] + "..."
