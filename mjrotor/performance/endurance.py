"""Hover endurance in the simulator: fly a hover in MuJoCo while the battery discharges.

The vehicle hovers under an altitude hold (collective thrust from a PD loop on height, allocated
along the hover command Gamma_B^+ [0 0 m g 0 0 0], eq. 20, so no torque is commanded). Every
``battery_period`` the battery is updated from the rotor speeds the simulator reports (the
lagged w_i of the motor model): shaft power sum d_i w_i^3 (eq. 14), electrical power
P_el = P_shaft / (eta_motor eta_ESC) + P_avionics, pack current and loaded voltage from the
internal-resistance model, charge drawn at the Peukert rate over the next period. Voltage sag lowers
the reachable rotor speed w_max(V) = w_max V / V_nominal, which caps the commands. The flight ends
at the first battery update where the usable capacity is spent, the loaded voltage is below the
cut-off, the pack cannot deliver the power, or the altitude hold needs more than w_max(V).
MuJoCo steps at the airframe's own timestep (RK4 by default); the battery at the coarse period.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..model.airframe import Airframe
from ..model.cas import hover_allocation
from ..physics.simulator import Simulator
from ..physics.state import VehicleState
from ..propulsion.battery import (
    END_CUTOFF,
    END_POWER,
    END_THRUST,
    END_USABLE,
    Battery,
    Discharge,
    constant_power_discharge,
)
from ..propulsion.powertrain import PowerTrain, shaft_power
from ..util.constants import GRAVITY
from ..util.errors import InputError
from .design import hover_point


@dataclass
class _BatteryState:
    battery: Battery
    power: PowerTrain
    d: np.ndarray
    charge: float = 0.0  # C drawn (Peukert-corrected)
    last_update: float | None = None
    next_update: float = 0.0
    rate: float = 0.0  # A, drain rate held until the next update
    scale: float = 1.0  # w_max(V) / w_max
    ended: str | None = None
    end_time: float | None = None
    log: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, P_el, I, V


class HoverWithBattery:
    """Closed-loop policy (:class:`mjrotor.physics.commands.Policy`): altitude hold + battery bookkeeping."""

    def __init__(
        self,
        airframe: Airframe,
        *,
        altitude: float,
        control_period: float,
        battery_period: float,
        natural_frequency: float = 4.0,  # rad/s of the height loop (critically damped)
    ) -> None:
        if airframe.battery is None or airframe.power is None:
            raise InputError(f"{airframe.source}: endurance needs the airframe's 'battery' and 'power' sections")
        self.period = control_period
        self.airframe = airframe
        self.altitude = altitude
        self.kp, self.kd = natural_frequency**2, 2.0 * natural_frequency
        self.hover_omega2 = hover_allocation(airframe).omega2
        self.omega_max2 = airframe.omega_max**2
        self.battery_period = battery_period
        self.state = _BatteryState(airframe.battery, airframe.power, airframe.d)
        self.max_altitude_error = 0.0  # m, |height error| while the flight lasts
        self.altitude_error = 0.0  # m, at the last control tick of the flight

    def _update_battery(self, t: float, rotor_omega2: np.ndarray) -> None:
        s = self.state
        if s.last_update is not None:
            s.charge += s.rate * (t - s.last_update)  # the rate held since the last update
        s.last_update = t
        bat = s.battery
        soc = 1.0 - s.charge / bat.capacity
        p_el = float(s.power.electrical_power(shaft_power(s.d, np.sqrt(np.clip(rotor_omega2, 0.0, None))).sum()))
        current = float(bat.current(p_el, soc))
        volts = float(bat.open_circuit_voltage(soc)) - current * bat.resistance if np.isfinite(current) else np.nan
        s.log.append((t, p_el, current, volts))
        if not np.isfinite(current):
            s.ended = END_POWER
        elif s.charge >= bat.usable_fraction * bat.capacity:
            s.ended = END_USABLE
        elif volts < bat.cutoff_voltage:
            s.ended = END_CUTOFF
        if s.ended is not None:
            s.end_time = t
            return
        s.rate = float(bat.drain_current(current))
        s.scale = float(bat.speed_scale(volts))
        s.next_update = t + self.battery_period

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        s = self.state
        if s.ended is None and t >= s.next_update - 1e-9:
            self._update_battery(t, state.rotor_omega2)
        err = self.altitude - float(state.position[2])
        if s.ended is None:
            self.max_altitude_error = max(self.max_altitude_error, abs(err))
            self.altitude_error = err
        accel = self.kp * err - self.kd * float(state.velocity[2])
        tilt = float(state.rotation[2, 2])  # cos(phi) cos(theta)
        collective = (GRAVITY + accel) / (GRAVITY * max(tilt, 0.5))
        cmd = self.hover_omega2 * max(collective, 0.0)
        cap = self.omega_max2 * s.scale**2
        if s.ended is None and np.any(cmd > cap * (1.0 + 1e-12)):
            s.ended, s.end_time = END_THRUST, t
        return np.minimum(cmd, cap)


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
    policy = HoverWithBattery(airframe, altitude=1.0, control_period=control_period, battery_period=battery_period)
    sim = Simulator(airframe)
    state = VehicleState.at_rest(
        airframe.n_rotors, position=(0.0, 0.0, 1.0 - start_below), rotor_omega2=policy.hover_omega2
    )
    limit = max_time if max_time is not None else 2.0 * analytic.time + 10.0 * battery_period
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
        max_altitude_error=policy.max_altitude_error,
        altitude_error_end=policy.altitude_error,
        physics_steps=steps,
    )
