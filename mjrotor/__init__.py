"""mjrotor: a MuJoCo simulator for flat (and tilted) multirotor configurations.

Public API::

    import mjrotor
    af = mjrotor.load_airframe("h6")      # shipped name or path to a YAML file
    gamma = mjrotor.cas_matrix(af)         # 6 x N CAS matrix Gamma_B (eq. 16)
    xml = mjrotor.to_mjcf(af)              # MJCF text, actuator gear = CAS column
    model = mjrotor.build_model(af)        # mujoco.MjModel
    r = mjrotor.fly(af, "climb_max")       # MuJoCo run + analytic cross-check + metrics
    fleet = mjrotor.BatchSimulator(af, 1024)

Names are imported lazily (PEP 562) so that ``python -m mjrotor.<tool>`` runs each tool's
module once, and ``import mjrotor`` stays cheap. The package's layers, lowest first: ``util``,
``propulsion``, ``model``, ``physics``, ``control`` and ``performance``, ``scenarios``,
``recording``, ``sweep``, ``cli`` (docs/architecture.md).
"""

from __future__ import annotations

import importlib
from typing import Any

from ._version import __version__ as __version__

_EXPORTS = {
    "Airframe": "model.airframe", "Propulsion": "model.airframe", "Rotor": "model.airframe",
    "load_airframe": "model.airframe", "parse_airframe": "model.airframe", "shipped_airframes": "model.airframe",
    "allocate": "model.cas", "cas_matrix": "model.cas", "control_authority": "model.cas",
    "hover_allocation": "model.cas", "matrix_rank": "model.cas", "summarize": "model.cas",
    "AirframeError": "util.errors", "InputError": "util.errors", "MjrotorError": "util.errors",
    "SimulationError": "util.errors",
    "build_model": "model.mjcf", "to_mjcf": "model.mjcf",
    "Simulator": "physics.engine", "VehicleState": "types.state", "Trajectory": "types.trajectory",
    "AnalyticModel": "physics.analytic", "crosscheck": "physics.crosscheck", "BatchSimulator": "physics.engine",
    "Wind": "physics.wind", "Dryden": "physics.wind", "Effects": "physics.forcemodel",
    "from_rotorpy": "interop.rotorpy",
    "fly": "scenarios.flight", "get_scenario": "scenarios.registry", "scenario_names": "scenarios.registry",
    "from_px4": "interop.px4",
}

__all__ = sorted(_EXPORTS)

# the Gymnasium ids (mjrotor/Hover-v0, ...): registered when Gymnasium is imported, not before
from .envs.registration import register_when_gymnasium_loads  # noqa: E402

register_when_gymnasium_loads()


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mjrotor' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
