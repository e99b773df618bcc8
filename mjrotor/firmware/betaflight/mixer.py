"""Betaflight's mixer for an airframe, and mjrotor's rotors in Betaflight's motor order.

Betaflight mixes its PID sums into motors as ``motor_j = throttle + R_j roll + P_j pitch - Y_j yaw``
(``src/main/flight/mixer.c``; the yaw term changes sign with ``yaw_motors_reversed``), with a table
(R_j, P_j, Y_j) per named mixer (``mixer_init.c``). Its body axes are x forward, y left, z up, as
mjrotor's (FLU): a positive roll sum rolls right (+x), a positive pitch sum pitches the nose down
(+y), a positive yaw sum yaws the nose left (+z). So motor j's row points along the torque its rotor
makes: (R_j, P_j) along (T_phi, T_theta) of its column of Gamma_B, and -Y_j along its T_psi (its spin
P: a CW rotor's reaction yaws positive); with ``yaw_motors_reversed`` (props out) +Y_j.

:func:`choose_mixer` matches the airframe's rotors to each named table with as many motors: the
assignment of Betaflight's motors to rotors whose torque directions agree (within
:data:`DIRECTION_TOLERANCE_DEG` on roll-pitch, the same yaw sign), with the yaw sense as is or
reversed. A layout none fits (or ``mixer="custom"``) gets ``mixer CUSTOM`` with ``mmix`` rows from
Gamma_B: its torque rows' pseudo-inverse, each column scaled to a largest |value| of 1 (for the
regular layouts that is the named table again). An airframe Betaflight cannot mix is refused with
the reason: tilted rotors (the mixer drives thrust along body z only), more than 8 motors, rotors
that cannot make a roll, pitch or yaw torque.

The motor tables are Betaflight 4.6's, in its motor order (the comments are its motor names).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ...model.airframe import Airframe
from ...model.cas import cas_matrix, independent_rows
from ..errors import FirmwareSetupError

MAX_MOTORS = 8  # MAX_SUPPORTED_MOTORS of the SITL target
DIRECTION_TOLERANCE_DEG = 10.0

# name -> rows (R, P, Y) in Betaflight's motor order (mixer_init.c)
NAMED: dict[str, tuple[tuple[float, float, float], ...]] = {
    "QUADX": ((-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0), (1.0, 1.0, 1.0), (1.0, -1.0, -1.0)),  # RR FR RL FL
    "QUADP": ((0.0, 1.0, -1.0), (-1.0, 0.0, 1.0), (1.0, 0.0, 1.0), (0.0, -1.0, -1.0)),  # R Ri L F
    "HEX6X": ((-0.5, 0.866025, 1.0), (-0.5, -0.866025, 1.0), (0.5, 0.866025, -1.0), (0.5, -0.866025, -1.0),
              (-1.0, 0.0, -1.0), (1.0, 0.0, 1.0)),  # RR FR RL FL Ri L
    "HEX6": ((-0.866025, 0.5, 1.0), (-0.866025, -0.5, -1.0), (0.866025, 0.5, 1.0), (0.866025, -0.5, -1.0),
             (0.0, -1.0, 1.0), (0.0, 1.0, -1.0)),  # RR FR RL FL F R (hex plus)
    "Y6": ((0.0, 1.333333, 1.0), (-1.0, -0.666667, -1.0), (1.0, -0.666667, -1.0), (0.0, 1.333333, -1.0),
           (-1.0, -0.666667, 1.0), (1.0, -0.666667, 1.0)),  # R Ri L, under: R Ri L
    "OCTOX8": ((-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0), (1.0, 1.0, 1.0), (1.0, -1.0, -1.0),
               (-1.0, 1.0, 1.0), (-1.0, -1.0, -1.0), (1.0, 1.0, -1.0), (1.0, -1.0, 1.0)),  # RR FR RL FL, under: same
    "OCTOFLATP": ((0.707107, -0.707107, 1.0), (-0.707107, -0.707107, 1.0), (-0.707107, 0.707107, 1.0),
                  (0.707107, 0.707107, 1.0), (0.0, -1.0, -1.0), (-1.0, 0.0, -1.0), (0.0, 1.0, -1.0),
                  (1.0, 0.0, -1.0)),  # FL FR RR RL F Ri R L
    "OCTOFLATX": ((1.0, -0.414178, 1.0), (-0.414178, -1.0, 1.0), (-1.0, 0.414178, 1.0), (0.414178, 1.0, 1.0),
                  (0.414178, -1.0, -1.0), (-1.0, -0.414178, -1.0), (-0.414178, 1.0, -1.0),
                  (1.0, 0.414178, -1.0)),  # MFL FR MRR RL FL MFR RR MRL
}


@dataclass(frozen=True)
class MixerChoice:
    """What the firmware is told, and how its motors map onto the airframe's rotors."""

    name: str  # a named mixer, or CUSTOM
    yaw_reversed: bool  # Betaflight's yaw_motors_reversed (props out)
    rotor_of_motor: tuple[int, ...]  # Betaflight motor j drives mjrotor rotor rotor_of_motor[j] (0-based)
    rows: np.ndarray  # (N, 3) the table (R, P, Y) in Betaflight's motor order
    worst_deg: float = 0.0  # the largest roll-pitch direction mismatch of the match

    def cli(self) -> list[str]:
        """The CLI lines that set this mixer."""
        lines = [f"mixer {self.name}"]
        if self.name == "CUSTOM":
            lines.append("mmix reset")
            lines += [f"mmix {j} 1.000 {r:.4f} {p:.4f} {y:.4f}" for j, (r, p, y) in enumerate(self.rows)]
        lines.append(f"set yaw_motors_reversed = {'ON' if self.yaw_reversed else 'OFF'}")
        return lines

    def describe(self) -> str:
        order = ", ".join(f"{j + 1}->{i + 1}" for j, i in enumerate(self.rotor_of_motor))
        props = "props out (yaw_motors_reversed)" if self.yaw_reversed else "props in"
        return f"mixer {self.name}, {props}; Betaflight motor -> mjrotor rotor: {order}"


def torque_effects(airframe: Airframe) -> np.ndarray:
    """(N, 3) each rotor's torque per unit Omega (T_phi, T_theta, T_psi), body FLU; FirmwareSetupError
    for an airframe Betaflight cannot mix."""
    name = airframe.name
    n = airframe.n_rotors
    if n > MAX_MOTORS:
        raise FirmwareSetupError(f"{airframe.source}: Betaflight cannot mix {name}: it drives at most {MAX_MOTORS} "
                                 f"motors, the airframe has {n} rotors")
    if n < 3:
        raise FirmwareSetupError(f"{airframe.source}: Betaflight cannot mix {name}: {n} rotors cannot make roll, "
                                 "pitch and yaw torques by thrust and drag alone")
    axes = np.asarray(airframe.axes, dtype=float)
    tilted = np.flatnonzero(np.abs(axes[:, 2]) < 1.0 - 1e-9)
    if tilted.size:
        i = int(tilted[0])
        angle = float(np.degrees(np.arccos(np.clip(axes[i, 2], -1.0, 1.0))))
        raise FirmwareSetupError(
            f"{airframe.source}: Betaflight cannot mix {name}: its mixer drives rotors that thrust along the body's "
            f"z axis, and rotor {i + 1} is tilted {angle:.1f} deg from it"
        )
    gamma = cas_matrix(airframe)
    controls = independent_rows(gamma)
    for row, axis in ((3, "roll"), (4, "pitch"), (5, "yaw")):
        if row not in controls:
            spins = np.asarray(airframe.spins)
            why = ("they all spin the same way, so yaw moves with thrust" if axis == "yaw" and np.all(spins == spins[0])
                   else "it moves with the thrust or the other torques")
            raise FirmwareSetupError(f"{airframe.source}: Betaflight cannot mix {name}: its rotors cannot set a {axis} "
                                     f"torque of its own ({why})")
    return gamma[3:6].T.copy()  # (N, 3)


def _directions(rp: np.ndarray) -> np.ndarray:
    """Angle (rad) of each (roll, pitch) row."""
    return np.arctan2(rp[:, 1], rp[:, 0])


def match_named(name: str, torque: np.ndarray) -> MixerChoice | None:
    """The best assignment of the named table's motors to the rotors, or None when none agrees
    within the tolerance (roll-pitch direction, yaw sign)."""
    rows = np.asarray(NAMED[name], dtype=float)
    n = torque.shape[0]
    if rows.shape[0] != n:
        return None
    rotor_dir = _directions(torque[:, :2])
    motor_dir = _directions(rows[:, :2])
    diff = np.abs((motor_dir[:, None] - rotor_dir[None, :] + np.pi) % (2 * np.pi) - np.pi)  # (motor, rotor)
    best: MixerChoice | None = None
    perms = np.array(list(itertools.permutations(range(n))))
    for reversed_ in (False, True):
        want = np.sign(torque[:, 2]) * (1.0 if reversed_ else -1.0)  # the Y sign each rotor needs
        ok_yaw = np.sign(rows[:, 2])[:, None] == want[None, :]
        cost = np.where(ok_yaw, diff, np.inf)
        worst = cost[np.arange(n)[None, :], perms].max(axis=1)
        k = int(np.argmin(worst))
        if np.isfinite(worst[k]) and np.degrees(worst[k]) <= DIRECTION_TOLERANCE_DEG:
            choice = MixerChoice(name, reversed_, tuple(int(i) for i in perms[k]), rows, float(np.degrees(worst[k])))
            if best is None or choice.worst_deg < best.worst_deg - 1e-9:
                best = choice
    return best


def custom_rows(torque: np.ndarray) -> np.ndarray:
    """``mmix`` rows (R, P, Y) per rotor from the torque columns: the pseudo-inverse of [T_phi;
    T_theta; -T_psi] (the default yaw sense), each column scaled to a largest |value| of 1."""
    A = torque.T.copy()
    A[2] *= -1.0
    inv = np.linalg.pinv(A)  # (N, 3)
    return inv / np.max(np.abs(inv), axis=0, keepdims=True)


def choose_mixer(airframe: Airframe, mixer: str | None = None) -> MixerChoice:
    """The mixer for ``airframe``: ``mixer`` None picks the named table that fits (else CUSTOM);
    a name insists on that table; ``custom`` builds the table from Gamma_B."""
    torque = torque_effects(airframe)
    n = torque.shape[0]
    if mixer is not None and mixer.lower() == "custom":
        return MixerChoice("CUSTOM", False, tuple(range(n)), custom_rows(torque))
    if mixer is not None:
        key = mixer.upper()
        if key not in NAMED:
            raise FirmwareSetupError(f"--mixer {mixer!r}: expected custom or one of {', '.join(NAMED)}")
        got = match_named(key, torque)
        if got is None:
            count = len(NAMED[key])
            why = (f"{key} drives {count} motors, {airframe.name} has {n} rotors" if count != n else
                   f"its motors' positions or spins do not match {airframe.name}'s rotors")
            raise FirmwareSetupError(f"{airframe.source}: mixer {key} does not fit {airframe.name}: {why} "
                                     "(--mixer custom mixes any flat airframe)")
        return got
    fits = [c for c in (match_named(name, torque) for name in NAMED) if c is not None]
    if fits:
        return min(fits, key=lambda c: c.worst_deg)
    return MixerChoice("CUSTOM", False, tuple(range(n)), custom_rows(torque))


def expected_outputs(choice: MixerChoice, throttle: float, roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Motor outputs (Betaflight order) of the mix before limits: throttle + R roll + P pitch -/+ Y yaw."""
    sign = 1.0 if choice.yaw_reversed else -1.0
    return throttle + choice.rows[:, 0] * roll + choice.rows[:, 1] * pitch + sign * choice.rows[:, 2] * yaw
