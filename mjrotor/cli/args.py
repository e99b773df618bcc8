"""Argument types shared by the command-line tools (argparse turns their errors into exit 2)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def positive_number(text: str) -> float:
    """A finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def positive_seconds(flag: str) -> Callable[[str], float]:
    """A finite number of seconds > 0; the message names the flag."""

    def parse(text: str) -> float:
        try:
            return positive_number(text)
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"{flag} must be a positive number of seconds, got {text!r}") from None

    return parse


def bounded_number(what: str, low: float, high: float) -> Callable[[str], float]:
    """A finite number in [low, high]; the message names the quantity and the range."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what} in [{low:g}, {high:g}], got {text!r}") from None
        if not math.isfinite(value) or not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {what} in [{low:g}, {high:g}], got {text!r}")
        return value

    return parse


def positive_int(flag: str) -> Callable[[str], int]:
    """A whole number >= 1; the message names the flag."""

    def parse(text: str) -> int:
        try:
            value = int(text.strip())
        except ValueError:
            value = 0
        if value < 1 or value > 10**12:
            raise argparse.ArgumentTypeError(f"{flag} must be a whole number >= 1, got {text!r}")
        return value

    return parse
