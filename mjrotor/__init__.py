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
module once, and ``import mjrotor`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Airframe": "airframe", "Propulsion": "airframe", "Rotor": "airframe", "load_airframe": "airframe",
    "parse_airframe": "airframe", "shipped_airframes": "airframe",
    "allocate": "allocation", "cas_matrix": "allocation", "control_authority": "allocation",
    "hover_allocation": "allocation", "matrix_rank": "allocation", "summarize": "allocation",
    "AirframeError": "errors", "InputError": "errors", "MjrotorError": "errors", "SimulationError": "errors",
    "build_model": "mjcf", "to_mjcf": "mjcf",
    "Simulator": "sim", "VehicleState": "state", "Trajectory": "trajectory", "fly": "flight",
    "AnalyticModel": "analytic", "crosscheck": "crosscheck", "BatchSimulator": "batch",
    "get_scenario": "scenarios", "scenario_names": "scenarios",
    "from_px4": "interop",
}

__all__ = sorted(_EXPORTS)
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mjrotor' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
