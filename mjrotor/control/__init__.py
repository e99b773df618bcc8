"""Closed-loop flight: a cascaded controller and a saturating allocator for any airframe.

The closed-loop scenarios that fly it are in :mod:`mjrotor.scenarios.closed_loop`.

    from mjrotor.control import CascadeController, Waypoints, Waypoint
    ctrl = CascadeController(airframe, reference)        # a Policy for Simulator.run
    Simulator(airframe).run(ctrl, 10.0, initial)
"""

from __future__ import annotations

from .allocator import AllocationResult, Allocator
from .failure import RotorFailure
from .gains import Gains, derive_gains
from .position_cascade import CascadeController
from .reference import Chain, FigureEight, Hold, Reference, ReferenceSample, Steps, Waypoint, Waypoints
from .refspec import load_reference

__all__ = [
    "AllocationResult", "Allocator", "CascadeController", "Chain", "FigureEight", "Gains", "Hold", "Reference",
    "ReferenceSample", "RotorFailure", "Steps", "Waypoint", "Waypoints", "derive_gains", "load_reference",
]
