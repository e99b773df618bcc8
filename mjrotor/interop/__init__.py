"""Autopilot interoperability: PX4 and ArduPilot parameter import and export.

* :func:`from_px4` — an Airframe from PX4's control-allocation parameters (a QGroundControl
  ``.params`` file, a ULog's initial parameters, or a mapping);
* :func:`to_px4_params` / :func:`to_px4_init` — an airframe's ``CA_*`` parameters as a
  QGroundControl parameter file or a PX4 airframe start-up file;
* :func:`to_ardupilot_lua` — an ArduPilot scripted frame (``MotorsMatrix``) with ArduPilot's
  normalised roll, pitch and yaw factors, and :func:`builtin_frame` for the FRAME_CLASS / FRAME_TYPE
  that ArduPilot has built in for the same layout.

The conventions (FRD ↔ FLU, the sign of KM ↔ spin, CT/KM ↔ b/d, ArduPilot's normalisation) are
written out in :mod:`mjrotor.interop.px4` and :mod:`mjrotor.interop.ardupilot`.
"""

from __future__ import annotations

from .ardupilot import builtin_frame, motor_factors, to_ardupilot_lua
from .px4 import from_px4, px4_airframe_yaml, px4_parameters, to_px4_init, to_px4_params

__all__ = [
    "builtin_frame", "from_px4", "motor_factors", "px4_airframe_yaml", "px4_parameters", "to_ardupilot_lua",
    "to_px4_init", "to_px4_params",
]  # fmt: skip
