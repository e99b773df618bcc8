"""One flight assembly: what flies, what watches, and what comes back, built once for every caller.

A flight is an engine (free flight: one or a batch of vehicles, on the ground where the scenario
needs it; or a world), one command source per vehicle and the observers that watch it. Every
caller assembles it here: :func:`mjrotor.scenarios.flight.fly` (one vehicle), the sweeps' points
(one vehicle, or a batch of them flown together) and :func:`mjrotor.scenarios.in_world.fly_in_world`
(a world). So a sweep point flies exactly what ``mjrotor run`` flies.

Each vehicle's command source is its scenario's, wrapped as the hardware and the flight stack
would wrap it: flown on an estimator's estimate from its sensors (``estimator``), with the battery
in the loop (an airframe with ``battery`` and ``power``, a closed loop; ``battery=False`` turns it
off), in a world seen in its scenario's frame and disarmed when it crashes. The observers: the
sensors and the camera, the contact events (a ground with contacts: a crash ends a closed-loop
flight), the streaming cross-check against the analytic model, and the every-step metrics of a
flight that keeps only some of its steps.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..control.battery import BatteryInLoop, BatteryState
from ..estimation import EstimatedPolicy, fly_on_estimate
from ..model.airframe import Airframe
from ..model.paper import check_wind
from ..physics.contacts import ContactEvents
from ..physics.crosscheck import CrossCheck, StreamingCrossCheck
from ..physics.engine import MujocoEngine
from ..physics.wind import Wind
from ..sensors import SensorSuite
from ..sensors.camera import OnboardCamera, check_frame_memory, vehicle_rows
from ..types.commands import GroupedPolicy, HeldCommands, Policy
from ..types.state import VehicleState
from ..types.trajectory import Trajectory
from .everystep import EveryStepMetrics
from .registry import Scenario, ScenarioSetup


@dataclass
class FlightOptions:
    """How a flight is flown, besides what (the scenario) and where (the engine)."""

    record_every: int = 1  # keep every k-th step (FlightPlan.record_every)
    crosscheck: bool = True  # the analytic model flies beside it
    crosscheck_seconds: float | None = None  # over the first this many seconds (None: all of it)
    keep_analytic: bool = False  # keep the analytic model's states at the kept samples (a recording)
    battery: bool = True  # the battery in the loop (a closed loop of an airframe with a battery and a power train)
    estimator: str = "truth"  # what a closed loop flies on (mjrotor.estimation)
    seed: int = 0  # the sensors' noise
    wind: Wind | None = None  # overrides the scenario's own
    progress: Callable[[int, int], None] | None = None
    on_start: Callable[[], None] | None = None  # called once everything is built, just before MuJoCo steps
    meta: dict | None = None


class Timed:
    """An engine observer that times another (the cross-check's share of a run's wall time)."""

    def __init__(self, observer: StreamingCrossCheck) -> None:
        self.observer, self.seconds = observer, 0.0

    def on_chunk(self, chunk) -> None:
        t0 = time.perf_counter()
        self.observer.on_chunk(chunk)
        self.seconds += time.perf_counter() - t0


@dataclass
class Flown:
    """What an assembled flight gives back: the trajectory (the engine's: a vehicle axis for a batch
    or a world), the cross-check, each vehicle's sensor streams and battery, the contact events."""

    trajectory: Trajectory
    crosscheck: CrossCheck | None
    check: StreamingCrossCheck | None  # its observer (each vehicle's errors: check.result(b))
    analytic: Trajectory | None  # the analytic model at the kept samples (keep_analytic)
    streams: list[dict[str, np.ndarray]]  # per vehicle: sensor samples, the estimate, camera frames
    packs: list[BatteryState | None]  # per vehicle: the battery at the end (in the loop)
    events: list  # the free flight's contact events (a world's: the engine's collisions)
    sim_s: float  # wall time of the flight, the cross-check's share left out
    crosscheck_s: float
    ended_at: float | None  # when a crash ended the flight (None: it flew its duration)
    estimated: list[bool] = field(default_factory=list)  # per vehicle: flown on an estimate
    camera_render_s: float = 0.0


def command_chain(setup: ScenarioSetup, airframe: Airframe, suite: SensorSuite | None, options: FlightOptions,
                  frame: Callable[[Policy], Policy] | None = None) -> tuple[Any, EstimatedPolicy | None]:
    """One vehicle's command source: its scenario's, in a world seen in its scenario's frame
    (``frame``), flown on the estimate (where an estimator is asked for and it has sensors), with
    the battery in the loop. Open-loop commands are flown as given."""
    commands = setup.commands
    if isinstance(commands, HeldCommands):
        return commands, None
    if suite is not None and hasattr(commands, "use_sensors"):  # a policy that reads the sensors itself (firmware)
        commands.use_sensors(suite)
    policy: Any = commands
    if options.battery and airframe.battery is not None and airframe.power:
        policy = BatteryInLoop(policy, airframe)
    if frame is not None:
        policy = frame(policy)
    onboard = None
    if options.estimator != "truth" and suite is not None:
        onboard = fly_on_estimate(policy, suite, options.estimator, airframe, setup.initial)
        policy = onboard
    return policy, onboard


def battery_of(policy: Any) -> BatteryState | None:
    """The battery state of a command chain that has the battery in the loop (None: none)."""
    while policy is not None:
        if isinstance(policy, BatteryInLoop):
            return policy.state
        policy = getattr(policy, "policy", None) or getattr(policy, "controller", None)
    return None


def stack(states: Sequence[VehicleState]) -> VehicleState:
    """One batched state of one-vehicle states (the time of the first)."""
    return VehicleState(
        np.stack([s.position for s in states]), np.stack([s.quaternion for s in states]),
        np.stack([s.velocity for s in states]), np.stack([s.omega_body for s in states]),
        np.stack([s.rotor_omega2 for s in states]), float(states[0].time),
    )


class FreeFlight:
    """Vehicles in free flight (``engine``: a Simulator, or a BatchSimulator of one vehicle per
    setup), each flying its setup (its scenario built for its airframe)."""

    def __init__(self, engine: MujocoEngine, airframes: Sequence[Airframe], setups: Sequence[ScenarioSetup],
                 scenario: Scenario, params: dict, duration: float, options: FlightOptions,
                 every_step: EveryStepMetrics | None = None) -> None:
        self.engine, self.airframes, self.setups = engine, list(airframes), list(setups)
        self.scenario, self.params, self.duration, self.options = scenario, params, duration, options
        B = engine.B
        if len(self.setups) != B or len(self.airframes) != B:
            raise ValueError(f"{len(self.setups)} setups and {len(self.airframes)} airframes for {B} vehicles")
        self.suites: list[SensorSuite | None] = []
        self.cameras: list[OnboardCamera | None] = []
        chains, self.onboard = [], []
        models = engine._vehicle_models
        for b, (a, s) in enumerate(zip(self.airframes, self.setups, strict=True)):
            suite = None
            if a.sensors is not None and a.sensors.kinds():
                suite = SensorSuite(a, models[b], engine.dt, seed=options.seed, vehicle=b)
            self.suites.append(suite)
            camera = None
            if a.camera is not None:
                check_frame_memory(a, duration)
                camera = OnboardCamera(a, models[b], engine.dt, rows=vehicle_rows(b) if B > 1 else None)
            self.cameras.append(camera)
            chain, onboard = command_chain(s, a, suite, options)
            chains.append(chain)
            self.onboard.append(onboard)
        held = [isinstance(c, HeldCommands) for c in chains]
        if all(held):
            n = engine.n_rotors
            self.commands: Any = chains[0] if B == 1 else np.stack(
                [c.per_step(_steps(duration, engine.dt), engine.dt) for c in chains]).reshape(B, -1, n)
        elif not any(held):
            self.commands = chains[0] if not engine.batched else GroupedPolicy(
                chains, [[b] for b in range(B)], B, engine.n_rotors)
        else:
            raise ValueError("the vehicles of one flight fly either open-loop commands or policies, not both")
        self.packs = [battery_of(c) for c in chains]
        self.initial = self.setups[0].initial if B == 1 else stack([s.initial for s in self.setups])
        self.every_step = every_step

    def fly(self) -> Flown:
        e, o, sc = self.engine, self.options, self.scenario
        observers: list = [c for c in self.cameras if c is not None] + [s for s in self.suites if s is not None]
        check_wind(self.airframes, o.wind if o.wind is not None else self.setups[0].wind)
        if o.on_start is not None:  # everything checked and built: the flight starts now
            o.on_start()
        contacts = None
        if e.contacts:  # a crash ends a closed-loop flight: an outcome, not a divergence
            contacts = ContactEvents(e, self.initial, stop_on_crash=sc.closed_loop)
            observers.append(contacts)
        check = timed = None
        if o.crosscheck:
            check = StreamingCrossCheck(e, self.initial, record_every=o.record_every if o.keep_analytic else None,
                                        max_seconds=o.crosscheck_seconds)
            timed = Timed(check)
            observers.append(timed)
        if self.every_step is not None:
            observers.append(self.every_step)
        t0 = time.perf_counter()
        try:
            traj = e.run(
                self.commands, self.duration, self.initial, self.setups[0].disturbance, record_every=o.record_every,
                meta={"scenario": sc.name, "params": self.params, **(o.meta or {})}, progress=o.progress,
                wind=o.wind if o.wind is not None else self.setups[0].wind, observers=observers,
            )
        finally:
            for camera in self.cameras:
                if camera is not None:
                    camera.close()
        wall = time.perf_counter() - t0
        cc_s = timed.seconds if timed is not None else 0.0
        streams = []
        for suite, onboard, camera in zip(self.suites, self.onboard, self.cameras, strict=True):
            got: dict[str, np.ndarray] = {}
            for source in (suite, onboard, camera):
                if source is not None:
                    got.update(source.streams())
            streams.append(got)
        render = sum(c.render_seconds for c in self.cameras if c is not None)
        return Flown(
            traj, check.result() if check is not None else None, check,
            check.analytic_trajectory() if check is not None and o.keep_analytic else None, streams, self.packs,
            contacts.events if contacts is not None else [], wall - cc_s, cc_s, e.stopped_at,
            [x is not None for x in self.onboard], render,
        )


def _steps(duration: float, dt: float) -> int:
    from ..physics.checks import steps_for

    return steps_for(duration, dt)
