"""Fly a scenario: build it, run MuJoCo, cross-check against the analytic model, compute metrics.

This is the one function the command line, the recorder and the sweeps call::

    result = fly(load_airframe("h6"), "climb_max")
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from ..control.battery import BatteryInLoop, BatteryState
from ..model.airframe import Airframe
from ..physics.commands import HeldCommands
from ..physics.contacts import ContactEvent, ContactEvents
from ..physics.crosscheck import CrossCheck, StreamingCrossCheck
from ..physics.engine import Simulator
from ..physics.trajectory import Trajectory
from ..physics.wind import Wind
from ..util.errors import InputError
from .registry import Scenario, ScenarioSetup, get_scenario

GROUND_Z = 0.0  # m: the world's ground plane, for the scenarios that fly on the ground


@dataclass
class FlightResult:
    airframe: Airframe
    scenario: Scenario
    params: dict
    setup: ScenarioSetup
    trajectory: Trajectory
    crosscheck: CrossCheck | None
    metrics: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    sim_wall_time_s: float = 0.0
    analytic: Trajectory | None = None  # the analytic model at the trajectory's samples (with the cross-check)
    crosscheck_wall_time_s: float = 0.0
    wind: Wind | None = None
    battery: BatteryState | None = None  # the pack at the end, when the battery was in the loop
    events: list[ContactEvent] = field(default_factory=list)  # touch-down, lift-off, collisions, crash
    ended_at: float | None = None  # s: the time a crash ended the flight (None: it flew its duration)

    @property
    def crash(self) -> ContactEvent | None:
        return next((e for e in self.events if e.kind == "crash"), None)


def world_of(airframe: Airframe, scenario: Scenario) -> float | None:
    """The ground height of the world ``scenario`` flies in: the ground (z = 0, contacts) for a
    scenario on the ground when the airframe's ``simulation.ground`` is true, else None (free
    flight: the scenarios that start and stay in the air, the paper's analyses)."""
    return GROUND_Z if scenario.on_ground and airframe.simulation.ground else None


class _Timed:
    """An engine observer that times another (the cross-check's share of a run's wall time)."""

    def __init__(self, observer: StreamingCrossCheck) -> None:
        self.observer, self.seconds = observer, 0.0

    def on_chunk(self, chunk) -> None:
        t0 = time.perf_counter()
        self.observer.on_chunk(chunk)
        self.seconds += time.perf_counter() - t0


def fly(
    airframe: Airframe,
    scenario: str | Scenario,
    *,
    duration: float | None = None,
    params: dict | None = None,
    integrator: str | None = None,
    timestep: float | None = None,
    with_crosscheck: bool = True,
    simulator: Simulator | None = None,
    progress=None,
    wind: Wind | None = None,
    record_every: int = 1,
    crosscheck_seconds: float | None = None,
    keep_analytic: bool = False,
    battery: bool = True,
    on_start: Callable[[], None] | None = None,
) -> FlightResult:
    """Build ``scenario`` for ``airframe``, fly it in MuJoCo and compute its metrics.

    With ``with_crosscheck`` the analytic model flies beside it on the same inputs (a streaming
    observer: nothing extra is kept) over the first ``crosscheck_seconds`` (all of it by default);
    ``keep_analytic`` keeps its states at the trajectory's samples (for the recording). ``wind``
    overrides the scenario's own. A closed-loop flight of an airframe with ``battery`` and ``power``
    flies with the battery in the loop (its voltage sag caps w_max; ``battery=False`` turns it off);
    open-loop commands are flown as given. ``on_start()`` is called once the scenario is built and
    its parameters have been checked, just before MuJoCo steps (the command line says "flying"
    there, so that a bad parameter is reported before anything is announced)."""
    start = time.perf_counter()
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    p = sc.params(params)
    dur = sc.duration if duration is None else duration
    sim = simulator or Simulator(airframe, integrator=integrator, timestep=timestep, ground=world_of(airframe, sc))
    setup = sc.build(airframe, p, dur)
    if setup.info.get("needs_ground") and not sim.contacts:
        raise InputError(f"scenario {sc.name!r} starts on the ground: it needs a world with the ground "
                         f"(the airframe {airframe.name!r} sets simulation.ground: false)")
    if on_start is not None:
        on_start()
    air = wind if wind is not None else setup.wind
    commands = setup.commands
    pack = None
    if battery and not isinstance(commands, HeldCommands) and airframe.battery is not None and airframe.power:
        commands = BatteryInLoop(commands, airframe)
        pack = commands.state
    check = None
    observers: list = []
    contacts = None
    if sim.contacts:  # a crash ends a closed-loop flight: an outcome, not a divergence
        contacts = ContactEvents(sim, setup.initial, stop_on_crash=sc.closed_loop)
        observers.append(contacts)
    if with_crosscheck:
        check = StreamingCrossCheck(
            sim, setup.initial, record_every=record_every if keep_analytic else None, max_seconds=crosscheck_seconds
        )
        observers.append(_Timed(check))
    t0 = time.perf_counter()
    traj = sim.run(
        commands, dur, setup.initial, setup.disturbance, record_every=record_every,
        meta={"scenario": sc.name, "params": p}, progress=progress, wind=air, observers=observers,
    )
    sim_time = time.perf_counter() - t0
    cc_time = sum(o.seconds for o in observers if isinstance(o, _Timed))
    cc = check.result() if check is not None else None
    analytic = check.analytic_trajectory() if check is not None and keep_analytic else None
    events = contacts.events if contacts is not None else []
    setup.info["contact_events"] = events
    metrics = sc.metrics(airframe, traj, setup, p) if sc.metrics else {}
    return FlightResult(
        airframe, sc, p, setup, traj, cc, metrics, time.perf_counter() - start, sim_time - cc_time, analytic, cc_time,
        air, pack, events, sim.stopped_at,
    )
