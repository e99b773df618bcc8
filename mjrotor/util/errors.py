"""Errors mjrotor raises for bad input and failed simulations.

Every error a user can cause carries a message that names the file, the field and what was
expected, so the command-line tools can print that one line and exit 2.
"""

from __future__ import annotations


class MjrotorError(Exception):
    """Base class of every error mjrotor raises on purpose."""


class AirframeError(MjrotorError, ValueError):
    """An airframe specification is invalid.

    ``source`` is the file (or ``<dict>``), ``line`` the 1-based line where known and ``path``
    the field path such as ``rotors[3].spin``.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        line: int | None = None,
        path: str | None = None,
    ) -> None:
        self.source = source
        self.line = line
        self.path = path
        self.detail = message
        where = source or "<airframe>"
        if line is not None:
            where += f":{line}"
        field = f" {path}:" if path else ""
        super().__init__(f"{where}:{field} {message}")


class UnknownAirframeError(AirframeError):
    """A name that is neither a shipped airframe nor a file. The message names it itself, so it
    carries no ``source:`` prefix (``unknown airframe 'h7' (did you mean 'h6'?); ...``)."""

    def __init__(self, name: str, message: str) -> None:
        super().__init__(message, source=name)
        self.args = (message,)


class SimulationError(MjrotorError, RuntimeError):
    """A simulation diverged (non-finite state, bad acceleration, left its bounding box)."""

    def __init__(self, message: str, *, time: float | None = None, state: dict | None = None) -> None:
        self.time = time
        self.state = state or {}
        super().__init__(message)


class InputError(MjrotorError, ValueError):
    """A bad command-line argument, scenario parameter or data file (not an airframe)."""


class OutputError(MjrotorError, OSError):
    """Output could not be written (the disk filled, the folder went away) once the work had
    started: one line, exit 1; what had finished is kept (a sweep resumes from it)."""


class ControlError(MjrotorError, RuntimeError):
    """A controller cannot do what is asked: e.g. the rotors left after a failure cannot control
    the vehicle (the message names the controls that are lost)."""
