"""A flight with a firmware in the loop, as a scenario of mjrotor's own.

:func:`fly_firmware` makes the flight a :class:`~mjrotor.scenarios.registry.Scenario` whose policy
is the bridge (:class:`~mjrotor.firmware.bridge.FirmwareInTheLoop`) and flies it with
:func:`mjrotor.scenarios.flight.fly` (or, in a scene, :func:`~mjrotor.scenarios.in_world.fly_in_world`)
at the firmware's loop period. So everything a flight has applies: the ground and its contacts
(take-off, touch-down, crash events; a crash ends the flight), the sensors, wind, the recording. The
vehicle starts standing on its landing gear, rotors stopped. The battery is not in the loop by
default: mjrotor's battery model caps the rotor speed at the sagging voltage, while a firmware's
output is a throttle fraction of whatever the pack gives (``battery=True`` flies with the cap anyway).

An airframe without an IMU gets one at the firmware's loop rate (``sensors: {imu: {rate: 8000}}``:
a flight controller's gyro, every other sensor default); one with an IMU flies on it as configured.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

from ..model.airframe import Airframe
from ..model.schema.sensors import SensorsSection
from ..physics.wind import Wind
from ..scenarios.closed_loop import on_the_ground
from ..scenarios.flight import FlightResult, fly
from ..scenarios.registry import Scenario, ScenarioSetup
from ..types.trajectory import Trajectory
from .bridge import FirmwareInTheLoop
from .link import FirmwareLink
from .rc import Script


@dataclass
class FirmwareFlight:
    """The flight (what :func:`~mjrotor.scenarios.flight.fly` returns) and the bridge that flew it."""

    result: FlightResult
    bridge: FirmwareInTheLoop

    @property
    def trajectory(self) -> Trajectory:
        return self.result.trajectory

    def events(self) -> list[dict]:
        """The firmware's and the script's events with the contact events, in time order (each with ``kind``)."""
        contact = [e.as_dict() for e in self.result.events]
        if self.result.world is not None:
            contact = [e.as_dict() for e in self.result.world.events]
        return sorted([*self.bridge.events, *contact], key=lambda e: e["time_s"])


def with_imu(airframe: Airframe, rate_hz: float) -> Airframe:
    """``airframe`` with an IMU at ``rate_hz`` when it has none (its other sensors kept)."""
    sensors = airframe.sensors
    if sensors is not None and getattr(sensors, "imu", None) is not None:
        return airframe
    data = {} if sensors is None else sensors.model_dump(exclude_none=True)
    data["imu"] = {"rate": rate_hz}
    return replace(airframe, sensors=SensorsSection.model_validate(data))


def scenario_for(bridge: FirmwareInTheLoop, script: Script) -> Scenario:
    def build(airframe: Airframe, params: dict, duration: float) -> ScenarioSetup:
        bridge.prepare(duration)
        return ScenarioSetup(on_the_ground(airframe), bridge, None, {"firmware": bridge, "needs_ground": True})

    def metrics(airframe: Airframe, traj: Trajectory, setup: ScenarioSetup, params: dict) -> dict:
        return bridge.metrics()

    return Scenario(
        name=f"sitl_{script.name}",
        description=f"{bridge.link.name}: RC script {script.name} ({script.description})",
        duration=script.duration,
        build=build,
        metrics=metrics,
        closed_loop=True,
        every_step=lambda airframe, setup, params: {},  # the bridge sees every loop: thinning loses no metric
        on_ground=True,
    )


def fly_firmware(
    airframe: Airframe,
    link: FirmwareLink,
    script: Script,
    *,
    duration: float | None = None,
    scene: str | None = None,
    spawn: str | None = None,
    wind: Wind | None = None,
    seed: int = 0,
    record_every: int | None = None,
    crosscheck: bool = False,
    pipeline: bool = True,
    battery: bool = False,
    progress: Callable[[int, int], None] | None = None,
    on_start: Callable[[], None] | None = None,
) -> FirmwareFlight:
    """Fly ``airframe`` with the firmware behind ``link`` (started, configured) on the RC ``script``."""
    airframe = with_imu(airframe, 1.0 / link.period)
    script = script.resolved(link.hover_throttle())
    dur = duration if duration is not None else script.duration
    bridge = FirmwareInTheLoop(link, airframe, script, pipeline=pipeline)
    sc = scenario_for(bridge, script)
    common = dict(duration=dur, timestep=link.period, with_crosscheck=crosscheck, wind=wind, record_every=record_every,
                  seed=seed, battery=battery, progress=progress, on_start=on_start)
    if scene is not None:
        from ..scenarios.in_world import fly_in_world
        from ..world.scene import default_spawn, parse_spawn

        where = parse_spawn(spawn) if spawn is not None else default_spawn(scene)
        result = fly_in_world(scene, [airframe], [where], sc, **common)  # type: ignore[arg-type]
    else:
        result = fly(airframe, sc, **common)  # type: ignore[arg-type]
    bridge.finish()
    result.trajectory.streams.update(bridge.streams())
    result.trajectory.meta["firmware"] = {**link.describe(), "events": bridge.events, "timing": bridge.timing()}
    return FirmwareFlight(result, bridge)
