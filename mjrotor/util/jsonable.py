"""Values as plain JSON data, in one place: numpy arrays and scalars to Python, non-finite floats handled.

:func:`jsonable` gives what a report prints (``NaN`` and ``inf`` as ``null``: strict JSON).
:func:`canonical_json` gives the text a run id is hashed from: sorted keys, no spaces, integers
written as floats (``mass: 1`` and ``mass: 1.0`` agree), non-finite floats as their ``repr``
(so ``inf`` and a missing value do not collide), and a TypeError for anything that is not data.
"""

from __future__ import annotations

import json
import math
from typing import Any


def jsonable(value: Any, *, canonical: bool = False) -> Any:
    """``value`` with numpy arrays and scalars (nested in dicts, lists, tuples) as plain Python.

    Non-finite floats become None; mapping keys become strings. ``canonical=True``: the form
    :func:`canonical_json` hashes (integers as floats, non-finite floats as ``'inf'``/``'nan'``,
    TypeError for a value that is not plain data)."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, dict):
        return {str(k): jsonable(v, canonical=canonical) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, canonical=canonical) for v in value]
    if isinstance(value, float):  # numpy's float64 included
        if not math.isfinite(value):
            return repr(value) if canonical else None
        return float(value)
    if isinstance(value, int):
        return float(value) if canonical else value
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return jsonable(value.tolist(), canonical=canonical)
    if canonical:
        raise TypeError(f"cannot hash a value of type {type(value).__name__}: {value!r}")
    return value


def canonical_json(value: Any) -> str:
    """Sorted-key, compact JSON with integers as floats: equal inputs give equal text."""
    return json.dumps(jsonable(value, canonical=True), sort_keys=True, separators=(",", ":"), allow_nan=False)


def nonfinite(value: Any, path: str = "") -> list[tuple[str, float]]:
    """(dotted path, value) of every non-finite float in ``value`` (what :func:`jsonable` turns into null)."""
    if isinstance(value, dict):
        return [hit for k, v in value.items() for hit in nonfinite(v, f"{path}.{k}" if path else str(k))]
    if isinstance(value, (list, tuple)):
        return [hit for i, v in enumerate(value) for hit in nonfinite(v, f"{path}[{i}]")]
    if hasattr(value, "tolist") and not isinstance(value, (bool, int, float, str)):
        return nonfinite(value.tolist(), path)
    if isinstance(value, float) and not math.isfinite(value):
        return [(path, value)]
    return []
