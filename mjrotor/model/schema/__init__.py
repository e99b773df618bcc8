"""The airframe schema, declared once: one pydantic model per section.

:class:`AirframeSpec` (``airframe.py``) lists the sections; each is a
:class:`~mjrotor.util.validation.SpecModel` whose fields carry type, range, unit, default and
documentation. From these models come validation with mjrotor's messages
(:func:`mjrotor.util.validation.validate`), the JSON Schema (``mjrotor schema airframe``) and the
sweep's field paths. The typed runtime :class:`mjrotor.airframe.Airframe` is built from them.
See ``airframe.py`` for how to add a section, and ``limits.py`` for every limit and its reason.
"""

from .airframe import AirframeSpec
from .energy import BatterySection, PowerSection
from .limits import MAX_ROTORS, NAME_PATTERN, max_rotors
from .propulsion import CoaxSection, PropulsionSpec
from .rotors import LEVELS, SPINS, RotorSpec
from .simulation import INTEGRATORS, DragSection, SimulationSection

__all__ = [
    "AirframeSpec",
    "BatterySection",
    "CoaxSection",
    "DragSection",
    "INTEGRATORS",
    "LEVELS",
    "MAX_ROTORS",
    "NAME_PATTERN",
    "PowerSection",
    "PropulsionSpec",
    "RotorSpec",
    "SPINS",
    "SimulationSection",
    "max_rotors",
]
