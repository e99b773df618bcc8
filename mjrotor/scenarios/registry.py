"""The scenario registry: a scenario is data (a name, a duration, parameters, a command source), not a subclass.

A :class:`Scenario` builds a :class:`ScenarioSetup` (initial state, commands, disturbance) for
an airframe and computes its metrics from the flown trajectory. The open-loop scenarios
(:mod:`.open_loop`) and the closed-loop ones (:mod:`.closed_loop`) register themselves here with
:func:`register`; importing :mod:`mjrotor.scenarios` imports both, so every lookup sees them all.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import hover_allocation
from ..physics.disturbance import Disturbance
from ..physics.wind import Wind
from ..types.commands import HeldCommands, Policy
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from ..util.errors import InputError
from ..util.suggest import suggest
from .everystep import Reduction


@dataclass
class ScenarioSetup:
    initial: VehicleState
    commands: HeldCommands | Policy
    disturbance: Disturbance | None = None
    info: dict = field(default_factory=dict)  # anything the metrics need (reference, events ...)
    wind: Wind | None = None  # the air the scenario flies in (None: still air)


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    duration: float  # s, default
    build: Callable[[Airframe, dict, float], ScenarioSetup]
    defaults: dict = field(default_factory=dict)
    metrics: Callable[[Airframe, Trajectory, ScenarioSetup, dict], dict] | None = None
    closed_loop: bool = False
    # the metrics that reduce over samples, as every-step reductions (see .everystep); {}: the metrics use
    # only the first and last samples; None: the metrics need every step kept (no thinned recording)
    every_step: Callable[[Airframe, ScenarioSetup, dict], dict[str, Reduction]] | None = None
    # flies in a world with the ground (z = 0, contacts) when the airframe's simulation.ground is
    # true: it starts on the ground or comes back to it (take-off, landing)
    on_ground: bool = False

    def params(self, overrides: dict | None = None) -> dict:
        params = dict(self.defaults)
        for key, value in (overrides or {}).items():
            if key not in params:
                known = ", ".join(params) or "none"
                raise InputError(f"scenario {self.name!r} has no parameter {key!r}; its parameters: {known}")
            default = params[key]
            if isinstance(default, (int, float)) and not isinstance(default, bool):
                try:
                    value = type(default)(value)
                except (TypeError, ValueError):
                    raise InputError(
                        f"scenario {self.name!r} parameter {key!r}: expected a number, got {value!r}"
                    ) from None
                if not math.isfinite(value):
                    raise InputError(f"scenario {self.name!r} parameter {key!r}: expected a finite number, got {value}")
            params[key] = value
        return params


SCENARIOS: dict[str, Scenario] = {}


def register(scenario: Scenario) -> Scenario:
    """Add a scenario to the registry; a name is taken once (a silent overwrite hides a scenario)."""
    if scenario.name in SCENARIOS and SCENARIOS[scenario.name] is not scenario:
        raise ValueError(f"a scenario named {scenario.name!r} is already registered")
    SCENARIOS[scenario.name] = scenario
    return scenario


def get_scenario(name: str) -> Scenario:
    if name not in SCENARIOS:
        known = ", ".join(SCENARIOS)
        raise InputError(f"unknown scenario {name!r}{suggest(name, SCENARIOS)}; known scenarios: {known}")
    return SCENARIOS[name]


DEFAULT_SCENARIO = "mission"  # the closed-loop take-off, figure-eight and descent (scenarios.closed_loop)


def default_scenario_name() -> str:
    """The flight ``mjrotor run AIRFRAME`` flies."""
    return DEFAULT_SCENARIO


def scenario_names() -> list[str]:
    return list(SCENARIOS)




# ---------------------------------------------------------------------------------------------
# helpers for scenario builders


def hover_omega2(airframe: Airframe) -> np.ndarray:
    """The hover command Gamma^+ [0 0 m g 0 0 0] (eq. 20) within what the rotors can do, [0, w_max^2]
    (an airframe that cannot hover, flown with allow_infeasible, gets the nearest command it can give)."""
    return np.clip(hover_allocation(airframe).omega2, 0.0, airframe.omega_max**2)


def hover_start(airframe: Airframe, height: float = 1.0, **kw: Any) -> VehicleState:
    """At rest at ``height`` with the rotors already at hover speed."""
    return VehicleState.at_rest(
        airframe.n_rotors, position=(0.0, 0.0, height), rotor_omega2=hover_omega2(airframe), **kw
    )


