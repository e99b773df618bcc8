"""Limits that the environment raises (``MJROTOR_MAX_ROTORS``, ``MJROTOR_YAML_MAX_NODES``, ...),
read on every call so that a test or a user can change them at run time."""

from __future__ import annotations

import math
import os

from .errors import InputError


def env_limit(name: str, default: int) -> int:
    """The whole number >= 1 the variable ``name`` holds (``1000000`` or ``1e6``), ``default``
    where it is unset or empty; InputError naming the variable for anything else."""
    text = os.environ.get(name, "").strip()
    if not text:
        return default
    try:
        value = float(text.replace("_", ""))
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value == int(value) and value >= 1):
        raise InputError(f"{name}={text[:40]!r}: expected a whole number >= 1 (unset: {default:,})")
    return int(value)
