"""Can the airframe hover, and can it hold its yaw? Checked when an airframe loads.

The hover is the vehicle's own allocation, Omega = Gamma_B^+ [0 0 m g 0 0 0] (eq. 20): the command
the controller's allocator gives at rest. A layout is refused (with each reason naming the rotors)
when

* Gamma_B cannot set the collective thrust and the three torques independently (a flat frame
  of rank < 4: the controls it lacks cannot be held);
* the hover needs a rotor stopped (w_i below 0.1 % of its w_max: a propeller cannot push down,
  and a rotor at rest has no margin left either way), below its idle speed ``omega_min``, or
  beyond its ``omega_max``;
* on a flat frame, the spins leave yaw unbalanced: more rotors turn one way than the other and,
  at equal rotor speeds, their drag torques sum to more than :data:`YAW_IMBALANCE_LIMIT` of their
  magnitudes (sum P_i d_i against sum d_i), so that the hover cancels yaw only with uneven speeds
  and keeps little yaw and attitude authority one way (a rotor given the wrong spin). Equal
  counts with unequal propellers (a coaxial pair of two propellers) and unequal counts that the
  propellers balance (sum P_i d_i = 0) are not refused.

An airframe loaded with ``allow_infeasible=True`` flies anyway and carries these reasons
(``Airframe.infeasible``); every output then says so.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .gamma import ROW_LABELS, ROW_NAMES, allocate, cas_columns, independent_rows

STOPPED_FRACTION = 1e-3  # a hover speed below this fraction of w_max is a stopped rotor
YAW_IMBALANCE_LIMIT = 0.05  # |sum P_i d_i| / sum d_i at equal speeds beyond which yaw is unbalanced
REQUIRED = ("Fz", "Tphi", "Ttheta", "Tpsi")


class RotorArrays(Protocol):
    """What the check reads of an airframe (an :class:`~mjrotor.model.airframe.Airframe` has it)."""

    @property
    def positions(self) -> np.ndarray: ...
    @property
    def axes(self) -> np.ndarray: ...
    @property
    def spins(self) -> np.ndarray: ...
    @property
    def b(self) -> np.ndarray: ...
    @property
    def d(self) -> np.ndarray: ...
    @property
    def omega_max(self) -> np.ndarray: ...
    @property
    def weight(self) -> float: ...
    @property
    def is_flat(self) -> bool: ...


@dataclass(frozen=True)
class HoverCheck:
    """The hover command and what is wrong with it (``problems`` empty: it can hover)."""

    omega2: np.ndarray  # (N,) Gamma^+ [0 0 m g 0 0 0], rad^2/s^2 (may be < 0)
    problems: tuple[str, ...]

    @property
    def feasible(self) -> bool:
        return not self.problems

    @property
    def omega(self) -> np.ndarray:
        return np.sqrt(np.clip(self.omega2, 0.0, None))


def rotor_list(indices: Sequence[int], names: Sequence[str]) -> str:
    """``rotor 3 (rear_left)`` or ``rotors 1 (a), 2 (b) and 4 (d)`` (1-based numbers)."""
    named = len(indices) <= 4  # more than that: the numbers alone (a message stays one short line)
    items = [f"{i + 1} ({names[i]})" if named and names[i] != f"rotor{i + 1}" else f"{i + 1}" for i in indices]
    if len(items) > 8:
        items = [*items[:8], f"... ({len(indices)} in all)"]
    text = items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]
    return f"rotor{'s' if len(indices) > 1 else ''} {text}"


def spin_text(spins: np.ndarray, names: Sequence[str]) -> str:
    """``4 CCW (rotors 1, 2, 4 and 5) against 2 CW (rotors 3 and 6)``."""
    cw = [i for i, s in enumerate(spins) if s > 0]
    ccw = [i for i, s in enumerate(spins) if s < 0]
    more, fewer = (ccw, cw) if len(ccw) >= len(cw) else (cw, ccw)
    word = {id(cw): "CW", id(ccw): "CCW"}
    text = f"{len(more)} {word[id(more)]} ({rotor_list(more, names)})"
    return text + (f" against {len(fewer)} {word[id(fewer)]} ({rotor_list(fewer, names)})" if fewer else "")


def check_hover(airframe: RotorArrays, names: Sequence[str], omega_min: np.ndarray) -> HoverCheck:
    """The hover of ``airframe`` and every reason it cannot hold one (see the module docstring)."""
    gamma = cas_columns(airframe.positions, airframe.axes, airframe.spins, airframe.b, airframe.d)
    problems: list[str] = []
    rows = independent_rows(gamma)
    controls = {ROW_NAMES[r] for r in rows}
    missing = [n for n in REQUIRED if n not in controls]
    u = np.array([0.0, 0.0, airframe.weight, 0.0, 0.0, 0.0])
    if "Fz" in missing:
        return HoverCheck(np.zeros(len(names)), ("Gamma_B has no collective thrust: no rotor pushes upwards",))
    omega2 = allocate(gamma, u, rows).omega2
    if missing:
        lost = ", ".join(ROW_LABELS[m] for m in missing)
        problems.append(f"Gamma_B cannot set the {lost} independently of the others, so the controller cannot hold it")
    w_max = np.asarray(airframe.omega_max, dtype=float)
    w = np.sqrt(np.clip(omega2, 0.0, None))
    stopped = [i for i in range(len(w)) if w[i] <= STOPPED_FRACTION * w_max[i]]
    idle = [i for i in range(len(w)) if i not in stopped and w[i] < omega_min[i]]
    beyond = [i for i in range(len(w)) if w[i] > w_max[i] * (1 + 1e-12)]
    imbalance = yaw_imbalance(airframe)
    counts_differ = int(np.sum(airframe.spins > 0)) != int(np.sum(airframe.spins < 0))
    unbalanced = airframe.is_flat and counts_differ and imbalance > YAW_IMBALANCE_LIMIT and "Tpsi" not in missing
    if stopped:
        problems.append(f"the hover needs {rotor_list(stopped, names)} stopped (a propeller cannot push down)")
    if idle:
        problems.append(f"the hover needs {rotor_list(idle, names)} below the idle speed omega_min "
                        f"({_speeds(w, idle)} rad/s against {_speeds(omega_min, idle)})")
    if beyond:
        problems.append(f"the hover needs {rotor_list(beyond, names)} beyond omega_max "
                        f"({_speeds(w, beyond)} rad/s against {_speeds(w_max, beyond)})")
    if unbalanced:
        problems.append(
            f"the yaw is unbalanced, spins {spin_text(airframe.spins, names)}: at equal speeds the drag torques "
            f"leave {100 * imbalance:.0f} % of their sum as yaw, so the hover holds yaw only with uneven speeds "
            f"({_speed(float(w.min()))}-{_speed(float(w.max()))} rad/s)"
        )
    return HoverCheck(omega2, tuple(problems))


def yaw_imbalance(airframe: RotorArrays) -> float:
    """|sum P_i d_i| / sum d_i: the share of the drag torques left as yaw at equal rotor speeds."""
    d = np.asarray(airframe.d, dtype=float)
    total = float(np.sum(np.abs(d)))
    return abs(float(np.sum(airframe.spins * d))) / total if total > 0 else 0.0


def _speed(w: float) -> str:
    """A rotor speed as a message shows it: whole rad/s from 100 on, else 4 significant digits."""
    return f"{w:.0f}" if 100 <= abs(w) < 1e4 else f"{w:.4g}"


def _speeds(values: np.ndarray, indices: Sequence[int]) -> str:
    shown = sorted({_speed(float(values[i])) for i in indices}, key=float)
    return "/".join(shown) if len(shown) <= 3 else f"{shown[0]}-{shown[-1]}"


def refusal(problems: Sequence[str]) -> str:
    """The one line of an airframe refused on load."""
    return "cannot hold a hover: " + "; ".join(problems) + " (--allow-infeasible flies it anyway)"
