"""One point of a sweep: the fully resolved inputs of one run, and its stable ``run_id``.

A :class:`RunPoint` is plain data (picklable, JSON-able): the resolved airframe spec dict (the
airframe's YAML with the sweep's overrides applied, already validated), the scenario, its
parameters, duration and seed. Workers rebuild the airframe from the spec themselves.

``run_id`` is the first 16 hex digits of the SHA-256 of the canonical JSON (sorted keys, no
spaces, integers written as floats so ``mass: 1`` and ``mass: 1.0`` agree) of everything that
determines the run: the resolved airframe spec, the per-rotor b, d, omega_max it resolves to (so
a changed propeller database gives new ids), integrator and timestep, scenario, parameters,
duration, seed, perturbation and whether the cross-check runs. A batchable point flown with
``--no-batch`` gets an id derived from this one and the engine
(:func:`mjrotor.sweep.driver.with_engine`): its numbers can differ in the last digits.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

from ..util.jsonable import canonical_json

RUN_ID_VERSION = 1
RUN_ID_LENGTH = 16


@dataclass(frozen=True)
class RunPoint:
    index: int  # position in the grid (the order of the results table)
    run_id: str
    inputs: dict  # the row's input columns, in order (grid, airframe, propeller, ..., seed)
    airframe_spec: dict  # resolved and validated
    airframe_source: str  # for messages: the airframe file and the overrides
    scenario: str
    duration: float  # s
    params: dict  # every scenario parameter (defaults filled in)
    seed: int
    perturb: dict = field(default_factory=dict)  # initial-state noise, standard deviations
    crosscheck: bool = True
    backend: str = "single"  # "single" | "batch": how the flight is simulated
    batch_key: tuple | None = None  # points with equal keys may be simulated together
    wind: str | None = None  # as mjrotor run --wind takes it (seeded by ``seed``); None: still air
    scene: str | None = None  # a shipped scene or an MJCF file's absolute path; None: free air
    spawn: str | None = None  # as mjrotor run --spawn takes it; None: the scene's site "spawn" or the origin
    estimator: str | None = None  # as mjrotor run --estimator takes it (sensors seeded by ``seed``); None: truth
    model: str = "full"  # the force model (mjrotor.model.paper): full or paper
    allow_infeasible: bool = False  # fly an airframe that cannot hover (mjrotor.model.feasibility)


def run_id_for(resolved: dict) -> str:
    """The run id of a fully resolved run description (see the module docstring)."""
    text = canonical_json({"version": RUN_ID_VERSION, **resolved})
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:RUN_ID_LENGTH]
