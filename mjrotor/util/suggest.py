"""The "did you mean ...?" hint of error messages, in one place."""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable

CUTOFF = 0.6  # difflib's similarity ratio below which nothing is suggested (unless one edit away)


def natural_key(text: str) -> list[int | str]:
    """Sort key that orders the numbers inside names by value: ``5030_2`` before ``5030_10``."""
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", text)]


def edit_distance(a: str, b: str) -> int:
    """Levenshtein distance with adjacent transpositions (Damerau, optimal string alignment)."""
    prev2: list[int] = []
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        row = [i] + [0] * len(b)
        for j, cb in enumerate(b, 1):
            row[j] = min(prev[j] + 1, row[j - 1] + 1, prev[j - 1] + (ca != cb))
            if i > 1 and j > 1 and ca == b[j - 2] and a[i - 2] == cb:
                row[j] = min(row[j], prev2[j - 2] + 1)
        prev2, prev = prev, row
    return prev[-1]


def closest(name: str, choices: Iterable[str]) -> str | None:
    """The choice most like ``name``, or None when none is close enough.

    Close enough: difflib's similarity ratio at least :data:`CUTOFF`, or a single edit away (so
    that short names get a hint: ``h7`` gives ``h6``). Ties in similarity go to a choice that
    starts with ``name`` (what was typed is more often a prefix than a corruption), then to the
    first in natural order: ``5030`` gives ``5030_2`` rather than ``5030_3``.
    """
    scored = []
    for choice in dict.fromkeys(choices):  # unique, in the order given
        ratio = difflib.SequenceMatcher(None, name, choice).ratio()
        if ratio >= CUTOFF or (len(name) > 1 and edit_distance(name.lower(), choice.lower()) <= 1):
            scored.append((-ratio, not choice.startswith(name), natural_key(choice), choice))
    return min(scored)[-1] if scored else None


def suggest(name: str, choices: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the choice closest to ``name``, or an empty string."""
    best = closest(name, choices)
    return f" (did you mean {best!r}?)" if best is not None else ""
