"""The battery in the loop: the reachable rotor speed follows the pack's loaded voltage.

:class:`BatteryInLoop` wraps any closed-loop policy (one vehicle or a batch). Every ``period`` it
updates the battery from the rotor speeds the simulator reports: shaft power sum d_i w_i^3 (eq. 14),
electrical power P_el = P_shaft / (eta_motor eta_ESC) + P_avionics, pack current and loaded voltage
from the internal-resistance model, charge drawn at the Peukert rate over the next period. Voltage
sag lowers the reachable rotor speed, w_max(V) = w_max V / V_nominal, which caps every command. The
first update where the usable capacity is spent, the loaded voltage is under the cut-off, the pack
cannot deliver the power, or a command asks for more than w_max(V), ends the battery's flight: the
reason and time are kept (``ended``, ``end_time``); the commands stay capped after it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.airframe import Airframe
from ..propulsion.battery import END_CUTOFF, END_POWER, END_THRUST, END_USABLE, Battery
from ..propulsion.powertrain import PowerTrain, shaft_power
from ..types.commands import Policy
from ..types.state import VehicleState
from ..util.errors import InputError
from .loop import O_THRUST, CompiledLoop, Pilot

TICK_TOLERANCE = 1e-9  # s


@dataclass
class BatteryState:
    """The pack during a flight (arrays (B,) for a batch, scalars' shape () for one vehicle)."""

    charge: np.ndarray  # C drawn (Peukert-corrected)
    rate: np.ndarray  # A, the drain rate held until the next update
    scale: np.ndarray  # w_max(V) / w_max
    last_update: float | None = None
    next_update: float = 0.0
    ended: str | None = None  # why the battery's flight ended (the first vehicle to end it)
    end_time: float | None = None
    log: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, P_el, I, V (vehicle 0)


class BatteryInLoop:
    """``policy`` with the battery of ``airframe`` in the loop (module docstring)."""

    def __init__(self, policy: Policy, airframe: Airframe, *, period: float = 0.1) -> None:
        if airframe.battery is None or airframe.power is None:
            raise InputError(f"{airframe.source}: the battery in the loop needs the airframe's 'battery' and 'power'")
        if not period > 0:
            raise InputError(f"the battery update period must be positive, got {period!r}")
        self.policy = policy
        self.period = policy.period
        self.battery: Battery = airframe.battery
        self.power: PowerTrain = airframe.power
        self.d = airframe.d
        self.omega2_max = airframe.omega_max**2
        self.battery_period = float(period)
        self.state = BatteryState(np.zeros(()), np.zeros(()), np.ones(()))

    def _update(self, t: float, rotor_omega2: np.ndarray) -> None:
        s, bat = self.state, self.battery
        if s.last_update is not None:
            s.charge = s.charge + s.rate * (t - s.last_update)  # the rate held since the last update
        s.last_update = t
        soc = 1.0 - s.charge / bat.capacity
        omega = np.sqrt(np.maximum(rotor_omega2, 0.0))
        p_el = np.asarray(self.power.electrical_power(shaft_power(self.d, omega).sum(axis=-1)), dtype=float)
        current = np.asarray(bat.current(p_el, soc), dtype=float)
        good = np.isfinite(current)
        volts = np.where(good, bat.open_circuit_voltage(soc) - current * bat.resistance, np.nan)  # NaN: quietly
        s.log.append((t, float(p_el.flat[0]), float(current.flat[0]), float(volts.flat[0])))
        if s.ended is None:
            if not good.all():
                s.ended = END_POWER
            elif (s.charge >= bat.usable_fraction * bat.capacity).any():
                s.ended = END_USABLE
            elif (volts < bat.cutoff_voltage).any():
                s.ended = END_CUTOFF
            if s.ended is not None:
                s.end_time = t
        s.rate = np.where(good, bat.drain_current(np.where(good, current, 0.0)), s.rate)
        s.scale = np.where(good, bat.speed_scale(np.where(good, volts, bat.nominal_voltage)), s.scale)
        s.next_update = t + self.battery_period

    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        s = self.state
        if t >= s.next_update - TICK_TOLERANCE:
            self._update(t, state.rotor_omega2)
        cmd = np.asarray(self.policy(t, state), dtype=float)
        cap = self.omega2_max * np.asarray(s.scale)[..., None] ** 2
        if s.ended is None and np.any(cmd > cap * (1.0 + 1e-12)):
            s.ended, s.end_time = END_THRUST, t
        return np.where(cmd < 0.0, cmd, np.minimum(cmd, cap))  # a motor switched off stays off

    # -- flown compiled (mjrotor.control.loop) --------------------------------------------------
    def pilot(self, engine: Any, vehicles: list[int] | None = None, one: bool | None = None) -> Pilot | None:
        make = getattr(self.policy, "pilot", None)
        if type(self).__call__ is not BatteryInLoop.__call__ or make is None:
            return None
        p = make(engine, vehicles, one)
        return None if p is None else p.wrap(_Pack(self))

    def compiled_loop(self, engine: Any) -> CompiledLoop | None:
        p = self.pilot(engine)
        return None if p is None else p.loop(engine, [p])


class _Pack:
    """What a :class:`BatteryInLoop` does in a compiled loop: its update every ``battery_period``
    (an event), the cap on the commands and the "w_max too low" check between updates."""

    def __init__(self, battery: BatteryInLoop) -> None:
        self.b = battery

    def next_event(self, t: float) -> float:
        return self.b.state.next_update

    def at(self, t: float, rotor_omega2: np.ndarray) -> None:
        if t >= self.b.state.next_update - TICK_TOLERANCE:
            self.b._update(t, rotor_omega2)

    def prepare(self, pilot: Pilot, t: float) -> None:
        s = self.b.state
        pilot.cap = self.b.omega2_max * np.asarray(s.scale)[..., None] ** 2
        pilot.cap_on = s.ended is None

    def finish(self, pilot: Pilot, ticks: np.ndarray, out: np.ndarray, watch: np.ndarray) -> None:
        s = self.b.state
        hit = out[:, O_THRUST]
        if s.ended is None and (hit >= 0).any():
            s.ended, s.end_time = END_THRUST, float(ticks[int(hit[hit >= 0].min())])

