"""Scenarios: what to fly. A registry of named scenarios (data, not subclasses) and ``fly``.

Importing this package registers every scenario: the open-loop ones (:mod:`.open_loop`) and the
closed-loop ones flown by :mod:`mjrotor.control` (:mod:`.closed_loop`).

    from mjrotor.scenarios import fly, get_scenario
    result = fly(load_airframe("h6"), "climb_max")
"""

from __future__ import annotations

from . import closed_loop, open_loop  # noqa: F401  (each registers its scenarios)
from .flight import FlightResult, fly
from .registry import (
    SCENARIOS,
    Scenario,
    ScenarioSetup,
    default_scenario_name,
    get_scenario,
    hover_omega2,
    hover_start,
    register,
    scenario_names,
)

__all__ = [
    "SCENARIOS", "FlightResult", "Scenario", "ScenarioSetup", "default_scenario_name", "fly", "get_scenario",
    "hover_omega2", "hover_start", "register", "scenario_names",
]
