"""Writing airframe YAML by hand, so that each value can carry a comment saying where it came from.

Numbers are written so that YAML 1.1 readers (PyYAML's SafeLoader) and YAML 1.2 readers both read
them back as the same double: ``repr`` digits, with a ``.0`` and a signed exponent where ``repr``
would write ``1e-07`` (a string to YAML 1.1).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import yaml

COMMENT_COLUMN = 44


def number(x: Any) -> str:
    """A number as YAML text that reads back as the same value (ints stay ints)."""
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return str(int(x))
    value = float(x)
    if not math.isfinite(value):
        raise ValueError(f"cannot write the non-finite number {x!r} to an airframe")
    if value == 0.0:
        return "0.0"  # also -0.0
    text = repr(value)
    if "e" in text:
        mantissa, exponent = text.split("e")
        if "." not in mantissa:
            mantissa += ".0"
        if exponent[0] not in "+-":
            exponent = "+" + exponent
        text = f"{mantissa}e{exponent}"
    return text


def flow(value: Any) -> str:
    """A value in YAML flow style: numbers exactly, lists as [a, b], mappings as {k: v}, strings quoted."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, np.integer, np.floating)):
        return number(value)
    if isinstance(value, str):
        return value if _plain(value) else json.dumps(value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, Sequence):
        return "[" + ", ".join(flow(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {flow(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {type(value).__name__} to an airframe")


def _plain(text: str) -> bool:
    """A string that YAML reads back as the same string without quotes (a simple identifier)."""
    if not text or not (text[0].isalpha() or text[0] == "_"):
        return False
    if text.lower() in ("true", "false", "yes", "no", "on", "off", "null", "y", "n", "none"):
        return False
    return all(c.isalnum() or c in "_-." for c in text)


def line(text: str, comment: str | None = None) -> str:
    """``text`` with ``# comment`` at the comment column (or one space after a long text)."""
    if not comment:
        return text
    pad = max(COMMENT_COLUMN - len(text), 1)
    return f"{text}{' ' * pad}# {comment}"


def comment_block(lines: Iterable[str]) -> list[str]:
    return [f"# {t}".rstrip() for t in lines]


def block(key: str, value: Any) -> list[str]:
    """A mapping copied from another file, written in block style (PyYAML's own dumper keeps every
    value readable by the same loader)."""
    text = yaml.safe_dump({key: value}, sort_keys=False, default_flow_style=False, allow_unicode=True)
    return text.rstrip("\n").split("\n")
