"""The errors of a firmware in the loop.

:class:`FirmwareSetupError` (an :class:`~mjrotor.util.errors.InputError`: exit 2) is everything
that stops a flight before it starts: a missing compiler, a failed build, ports taken by another
simulator, an airframe the firmware cannot mix, a configuration the firmware refuses.
:class:`FirmwareError` (a :class:`~mjrotor.util.errors.SimulationError`: exit 1) is a flight that
failed under way: the firmware stopped answering or exited, or did not arm when the RC script
asked it to. Both say which port, file or log to look at.
"""

from __future__ import annotations

from ..util.errors import InputError, SimulationError


class FirmwareSetupError(InputError):
    """The firmware cannot be built, started or configured for this flight."""


class FirmwareError(SimulationError):
    """The firmware failed during the flight (no answer, exited, did not arm)."""
