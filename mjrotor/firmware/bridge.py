"""The bridge: a firmware flies mjrotor's physics, one firmware loop per engine tick.

:class:`FirmwareInTheLoop` is the engine's :class:`~mjrotor.types.commands.Policy`, called once per
firmware loop (``period`` = the firmware's loop, 125 us for Betaflight's 8 kHz; the physics steps at
that period too, one RK4 step per loop: no sub-stepping). At loop k, with the state s_k:

1. the IMU sample of s_k from mjrotor's sensor models (:class:`~mjrotor.sensors.SensorSuite`: noise,
   bias, rate and latency as the airframe's ``sensors.imu`` says; a held sample between samples of
   a slower IMU), the attitude, velocity, position and the static pressure make the
   :class:`~mjrotor.firmware.link.SensorFrame`, the RC script gives the channels of t_k;
2. lock step, pipelined (the default): the bridge takes the firmware's answer to loop k-1, sends
   loop k's frame, and returns that answer as the command over [t_k, t_k+1] -- the firmware computes
   loop k while MuJoCo steps, and its output reaches the motors one loop (125 us) after the
   sample it was computed from, as a real flight controller's does (gyro sample, PID, ESC frame).
   The order of everything is fixed, so the same flight gives the same trajectory.
   ``pipeline=False`` waits for loop k's answer before stepping: no loop of latency, the round trip
   and the physics then add up instead of overlapping;
3. the answer, motor outputs u in [0, 1] in rotor order, becomes the rotor speed command w = u w_max
   (Omega = w^2) of the airframe's motor model (its lag, idle and slew as configured; an ESC whose
   speed follows its throttle, ``u`` the fraction of full speed).

Real time (a link that is not lock step): the bridge sends each loop's frame, takes the newest
outputs the firmware sent, and waits when simulated time runs ahead of the wall clock.

Events: ``armed`` / ``disarmed`` when the motor outputs leave or return to zero (a disarmed
Betaflight outputs exactly 1000 us); ``mode`` and ``arm_switch`` when the RC script moves its
switches. A script that turns the arm switch on without the firmware arming within
:data:`ARM_WAIT_S` ends the flight with a FirmwareError that names the firmware's arming blockers.
Metrics: ``max_tilt_deg`` over the script's hover phase, ``max_roll_rate_deg_s`` over the flight,
``realtime_factor``: simulated over wall seconds from the first to the last state packet.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..model.airframe import Airframe
from ..types.state import VehicleState
from ..util.constants import GRAVITY
from .errors import FirmwareError
from .link import FirmwareLink, SensorFrame
from .rc import ARM, MODE, MODES, THROTTLE, Script

ARM_WAIT_S = 1.0  # the firmware must arm this long after the script's arm switch goes on
# the pilot of a `hold H` throttle: stick = hover + PILOT_KP (H - h) - PILOT_KD dh/dt (h: the height above
# the take-off point); about 3.5 % of the weight per 0.01 of stick near hover: a damped, unhurried pilot
PILOT_KP = 0.05  # stick per m
PILOT_KD = 0.1  # stick per m/s
ARMED_OUTPUT = 0.02  # a motor output above this is an armed motor spinning
MAX_LOG_ROWS = 100_000  # the RC and motor logs keep at most this many rows (every k-th loop)


def isa_pressure(altitude_m: float) -> float:
    """ISA troposphere static pressure (Pa) at an altitude above sea level."""
    return 101325.0 * (1.0 - 2.25577e-5 * altitude_m) ** 5.25588


class FirmwareInTheLoop:
    """The firmware behind ``link`` flying ``airframe`` on ``script`` (see the module docstring)."""

    def __init__(self, link: FirmwareLink, airframe: Airframe, script: Script, *, pipeline: bool = True,
                 duration: float | None = None) -> None:
        self.link = link
        self.airframe = airframe
        self.script = script
        self.pipeline = pipeline and link.lockstep
        self.period = link.period
        self.omega_max = np.asarray(airframe.omega_max, dtype=float)
        self.n = airframe.n_rotors
        self.suite: Any = None
        self.frame = SensorFrame()
        self._cmd = np.zeros(self.n)
        self._u = np.zeros(self.n)
        self._pending = False
        self._rest_gyro = np.zeros(3)
        self._rest_accel = np.array([0.0, 0.0, GRAVITY])
        self._have_imu = False
        self._baro_altitude: float | None = None
        self.ticks = 0
        self.events: list[dict] = []
        self._armed = False
        self._arm_on_at: float | None = None
        self._switch: tuple[bool | None, int | None] = (None, None)
        self._hover_stick = link.hover_throttle()
        self._z0: float | None = None  # the take-off point's height
        hover = getattr(script, "hover", None)
        self.hover_phase: tuple[float, float] | None = hover
        self.max_tilt_deg = 0.0
        self._min_cos_tilt = 1.0
        self.max_roll_rate = 0.0
        # timing (perf_counter seconds)
        self.wall_first: float | None = None
        self.wall_last: float | None = None
        self.t_first = 0.0
        self.t_last = 0.0
        self.wait_s = 0.0  # waiting for the firmware's answers
        self.bridge_s = 0.0  # this policy's own work
        self.engine_s = 0.0  # between calls: MuJoCo's step, the sensors, the engine's bookkeeping
        self._returned: float | None = None
        self._log_every = 1
        self._rc_log: np.ndarray | None = None
        self._u_log: np.ndarray | None = None
        self._t_log: np.ndarray | None = None
        self._rows = 0
        if duration is not None:
            self.prepare(duration)

    # --- set-up ---------------------------------------------------------------------------------
    def prepare(self, duration: float) -> None:
        """Size the RC and motor logs for a flight of ``duration`` s (every k-th loop, at most MAX_LOG_ROWS)."""
        loops = int(math.ceil(duration / self.period)) + 2
        self._log_every = max(1, -(-loops // MAX_LOG_ROWS))
        rows = loops // self._log_every + 2
        self._t_log = np.zeros(rows)
        self._rc_log = np.zeros((rows, 6), dtype=np.float32)
        self._u_log = np.zeros((rows, self.n), dtype=np.float32)

    def use_sensors(self, suite) -> None:
        """Read the IMU (and a barometer) from ``suite``, the engine's sensor observer of this flight."""
        self.suite = suite
        suite.live = True
        if "imu" not in suite.kinds:
            raise FirmwareError(f"{self.airframe.source}: a firmware in the loop needs an IMU (sensors.imu)")

    # --- each loop ------------------------------------------------------------------------------
    def __call__(self, t: float, state: VehicleState) -> np.ndarray:
        start = time.perf_counter()
        if self._returned is not None:
            self.engine_s += start - self._returned
        frame = self.frame
        self._read_sensors(t, state, frame)
        rc = self.script.at(t)
        if self._z0 is None:
            self._z0 = float(state.position[2])
        held = self.script.hold_at()
        if held == held:  # a pilot holds the height with the throttle
            h, climb = float(state.position[2]) - self._z0, float(state.velocity[2])
            stick = self._hover_stick + PILOT_KP * (held - h) - PILOT_KD * climb
            rc = rc.copy()
            rc[THROTTLE] = min(max(stick, 0.0), 1.0)
        link = self.link
        if self.wall_first is None:
            self.wall_first, self.t_first = start, t
        waited = 0.0
        if self.pipeline:
            if self._pending:
                w0 = time.perf_counter()
                u = link.receive()
                waited = time.perf_counter() - w0
            else:
                u = None
            link.send(frame, rc)
            self._pending = True
        elif link.lockstep:
            link.send(frame, rc)
            w0 = time.perf_counter()
            u = link.receive()
            waited = time.perf_counter() - w0
        else:
            self._pace(t, start)
            link.send(frame, rc)
            u = link.receive()
        self.wall_last, self.t_last = time.perf_counter(), t
        if u is not None:
            self._u[:] = u
            np.multiply(self._u, self.omega_max, out=self._cmd)
            np.multiply(self._cmd, self._cmd, out=self._cmd)
        self._watch(t, state, rc)
        self.ticks += 1
        end = time.perf_counter()
        self.wait_s += waited
        self.bridge_s += end - start - waited
        self._returned = end
        return self._cmd

    def _read_sensors(self, t: float, state: VehicleState, frame: SensorFrame) -> None:
        if self.suite is not None:
            for s in self.suite.take(t):
                if s.kind == "imu":
                    frame.gyro = s.values["gyro"]
                    frame.specific_force = s.values["accel"]
                    self._have_imu = True
                elif s.kind == "barometer":
                    self._baro_altitude = float(s.values["altitude"][0])
        if not self._have_imu:  # before the first sample: the IMU at rest
            frame.gyro, frame.specific_force = self._rest_gyro, self._rest_accel
        frame.time = t
        frame.quaternion = state.quaternion
        frame.velocity = state.velocity
        frame.position = state.position
        altitude = self._baro_altitude if self._baro_altitude is not None else float(state.position[2])
        frame.pressure = isa_pressure(altitude)

    def _pace(self, t: float, now: float) -> None:
        """Real time: wait until the wall clock has caught up with simulated time."""
        assert self.wall_first is not None
        ahead = (t - self.t_first) - (now - self.wall_first)
        if ahead > 0.002:
            time.sleep(ahead - 0.001)
        while (t - self.t_first) > (time.perf_counter() - self.wall_first):
            pass

    def _watch(self, t: float, state: VehicleState, rc: np.ndarray) -> None:
        """Events, the metrics' running extremes and the logs, once per loop."""
        q = state.quaternion
        p = abs(float(state.omega_body[0]))
        if p > self.max_roll_rate:
            self.max_roll_rate = p
        hp = self.hover_phase
        if hp is not None and hp[0] <= t <= hp[1]:
            c = 1.0 - 2.0 * (float(q[1]) ** 2 + float(q[2]) ** 2)
            if c < self._min_cos_tilt:
                self._min_cos_tilt = c
        armed = float(self._u.max()) > ARMED_OUTPUT
        if armed != self._armed:
            self._armed = armed
            self.events.append({"time_s": t, "kind": "armed" if armed else "disarmed",
                                "detail": "motors spinning" if armed else "motors stopped"})
        switch = (rc[ARM] > 0.5, int(rc[MODE]))
        if switch != self._switch:
            if switch[0] != self._switch[0]:
                self.events.append({"time_s": t, "kind": "arm_switch", "detail": "on" if switch[0] else "off"})
                self._arm_on_at = t if switch[0] else None
            if switch[1] != self._switch[1]:
                self.events.append({"time_s": t, "kind": "mode", "detail": MODES[switch[1]]})
            self._switch = switch
        if self._arm_on_at is not None and not self._armed and t - self._arm_on_at > ARM_WAIT_S:
            self._refused_to_arm(t)
        if self._t_log is not None and self.ticks % self._log_every == 0 and self._rows < len(self._t_log):
            assert self._rc_log is not None and self._u_log is not None
            r = self._rows
            self._t_log[r] = t
            self._rc_log[r] = rc
            self._u_log[r] = self._u
            self._rows = r + 1

    def _refused_to_arm(self, t: float) -> None:
        assert self._arm_on_at is not None
        why = ""
        diagnose = getattr(self.link, "arming_blockers", None)
        if diagnose is not None:
            if self._pending:
                self.link.receive()
                self._pending = False
            try:
                why = diagnose(t)
            except Exception as exc:  # the diagnosis is a courtesy: the error below stands anyway
                why = f"(its arming flags could not be read: {exc})"
        raise FirmwareError(
            f"{self.link.name} did not arm: the RC script put the arm switch on at t = {self._arm_on_at:g} s and "
            f"the motors were still stopped {ARM_WAIT_S:g} s later; {why or 'its arming flags are unknown'}",
            time=t,
        )

    # --- results --------------------------------------------------------------------------------
    def finish(self) -> None:
        """Take the answer still owed by a pipelined run (the firmware stays in step)."""
        if self._pending:
            self.link.receive()
            self._pending = False

    @property
    def realtime_factor(self) -> float:
        if self.wall_first is None or self.wall_last is None or self.wall_last <= self.wall_first:
            return float("nan")
        return (self.t_last - self.t_first) / (self.wall_last - self.wall_first)

    def metrics(self) -> dict[str, float]:
        out = {
            "max_roll_rate_deg_s": math.degrees(self.max_roll_rate),
            "realtime_factor": self.realtime_factor,
        }
        if self.hover_phase is not None:  # NaN when the flight ended before the hover phase
            seen = self.t_last >= self.hover_phase[0]
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, self._min_cos_tilt))))
            out["max_tilt_deg"] = tilt if seen else float("nan")
        return out

    def timing(self) -> dict[str, float]:
        """Wall time per loop (us): MuJoCo and the sensors, waiting for the firmware, the bridge's own."""
        n = max(self.ticks, 1)
        return {"loops": self.ticks, "engine_us": 1e6 * self.engine_s / n, "firmware_wait_us": 1e6 * self.wait_s / n,
                "bridge_us": 1e6 * self.bridge_s / n, "pipelined": self.pipeline}

    def streams(self) -> dict[str, np.ndarray]:
        """The RC channels (neutral order) and motor outputs (rotor order) the flight saw, every k-th loop."""
        if self._t_log is None:
            return {}
        assert self._rc_log is not None and self._u_log is not None
        r = self._rows
        return {"rc.time": self._t_log[:r].copy(), "rc.channels": self._rc_log[:r].astype(float),
                "motors.time": self._t_log[:r].copy(), "motors.output": self._u_log[:r].astype(float)}
