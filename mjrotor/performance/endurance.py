"""Hover endurance in the simulator: fly a hover in MuJoCo while the battery discharges.

The vehicle hovers under an altitude hold (collective thrust from a PD loop on height, allocated
along the hover command Gamma_B^+ [0 0 m g 0 0 0], eq. 20, so no torque is commanded), with the
battery in the loop (:class:`mjrotor.control.battery.BatteryInLoop`: updated every
``battery_period`` from the rotor speeds the simulator reports; voltage sag caps w_max). The
flight ends at the first battery update where the usable capacity is spent, the loaded voltage is
below the cut-off, the pack cannot deliver the power, or the altitude hold needs more than w_max(V).
MuJoCo steps at the airframe's own timestep (RK4 by default); the battery at the coarse period.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..control.battery import BatteryInLoop, BatteryState
from ..model.airframe import Airframe
from ..model.cas import hover_allocation
from ..physics.checks import MAX_STEPS
from ..physics.engine import Simulator
from ..propulsion.battery import Discharge, constant_power_discharge
from ..types.state import VehicleState
from ..util.constants import GRAVITY
from ..util.errors import InputError
from .design import hover_point


class AltitudeHold:
    """Closed-loop policy (:class:`mjrotor.types.commands.Policy`): a PD altitude hold allocated
    along the hover command, which keeps the height error while the battery's flight lasts."""

    def __init__(
        self,
        airframe: Airframe,
        *,
        altitude: float,
        control_period: float,
        natural_frequency: float = 4.0,  # rad/s of the height loop (critically damped)
    ) -> None:
        self.period = control_period
        self.altitude = altitude
        self.kp, self.kd = natural_frequency**2, 2.0 * natural_frequency
        self.hover_omega2 = hover_allocation(airframe).omega2
        self.battery: BatteryState | None = None  # set by simulate_hover_endurance
        self.max_altitude_error = 0.0  # m, |height error| while the flight lasts
        self.altitude_error = 0.0  # m, at the last control tick of the flight

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        err = self.altitude - float(state.position[2])
        if self.battery is None or self.battery.ended is None:
            self.max_altitude_error = max(self.max_altitude_error, abs(err))
            self.altitude_error = err
        accel = self.kp * err - self.kd * float(state.velocity[2])
        tilt = float(state.rotation[2, 2])  # cos(phi) cos(theta)
        collective = (GRAVITY + accel) / (GRAVITY * max(tilt, 0.5))
        return self.hover_omega2 * max(collective, 0.0)


@dataclass(frozen=True)
class EnduranceResult:
    time: float  # s, the simulated flight time
    reason: str
    analytic: Discharge  # the constant-power discharge of the analysis, for comparison
    times: np.ndarray  # battery update times, s
    electrical_power: np.ndarray  # W at each update
    current: np.ndarray  # A
    voltage: np.ndarray  # V, loaded
    max_altitude_error: float  # m, during the flight
    altitude_error_end: float  # m, at the end of the flight
    physics_steps: int

    @property
    def relative_difference(self) -> float:
        """(simulated - analytic) / analytic flight time."""
        return (self.time - self.analytic.time) / self.analytic.time


def simulate_hover_endurance(
    airframe: Airframe,
    *,
    battery_period: float = 0.1,
    control_period: float = 0.01,
    chunk: float = 10.0,
    max_time: float | None = None,
    start_below: float = 0.0,
    progress: Callable[[float, float], None] | None = None,
) -> EnduranceResult:
    """Hover at 1 m in MuJoCo from full charge until the battery ends the flight (module doc).

    ``start_below`` (m) starts the vehicle that far under the hover height, rotors at hover
    speed, so that the altitude hold has to climb first. MuJoCo steps in chunks of ``chunk``
    seconds until the battery ends the flight (the last chunk runs on past the end).
    ``progress(flown, expected)`` is called after each chunk with the simulated seconds flown and
    the analytic autonomy (s), the flight's expected length (a long call: ~10 s for x4)."""
    bat, pt = airframe.battery, airframe.power
    if bat is None or pt is None:
        raise InputError(f"{airframe.source}: endurance needs the airframe's 'battery' and 'power' sections")
    hover = hover_point(airframe)
    p_el = float(pt.electrical_power(hover.shaft_power_total))
    analytic = constant_power_discharge(bat, p_el, min_voltage=bat.nominal_voltage * float(hover.throttle.max()))
    limit = max_time if max_time is not None else 2.0 * analytic.time + 10.0 * battery_period
    dt = airframe.simulation.timestep
    if not (math.isfinite(limit) and limit / dt <= MAX_STEPS):
        raise InputError(
            f"{airframe.source}: battery: simulating the hover until the battery ends it would fly up to {limit:.4g} s "
            f"(twice the analytic autonomy of {analytic.time / 3600:.4g} h), {limit / dt:.3g} physics steps, more than "
            f"the {MAX_STEPS:.0e} one run may take; check capacity_mah, or analyze without --simulate"
        )
    hold = AltitudeHold(airframe, altitude=1.0, control_period=control_period)
    policy = BatteryInLoop(hold, airframe, period=battery_period)
    hold.battery = policy.state
    sim = Simulator(airframe)
    state = VehicleState.at_rest(
        airframe.n_rotors, position=(0.0, 0.0, 1.0 - start_below), rotor_omega2=hold.hover_omega2
    )
    steps = 0
    while policy.state.ended is None and state.time < limit:
        duration = min(chunk, limit - state.time)
        sim.run(policy, duration, initial=state, record_every=max(1, int(round(duration / sim.dt))))
        steps += int(round(duration / sim.dt))
        state = sim.get_state()
        if progress is not None:
            progress(float(state.time), float(analytic.time))
    s = policy.state
    log = np.array(s.log, dtype=float).reshape(-1, 4)
    return EnduranceResult(
        time=float(s.end_time if s.end_time is not None else state.time),
        reason=s.ended or "time limit",
        analytic=analytic,
        times=log[:, 0],
        electrical_power=log[:, 1],
        current=log[:, 2],
        voltage=log[:, 3],
        max_altitude_error=hold.max_altitude_error,
        altitude_error_end=hold.altitude_error,
        physics_steps=steps,
    )
