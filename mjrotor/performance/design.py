"""Design analyses of an airframe: hover, power, autonomy, thrust-to-weight, payload, agility.

Everything is read from the validated :class:`~mjrotor.model.airframe.Airframe` (b and d of coaxial
bottom rotors already carry the wake penalty, :mod:`mjrotor.propulsion.coax`):

* hover: Omega = Gamma_B^+ [0 0 m g 0 0 0] (eq. 20, the vehicle's own allocator), w_i = sqrt(Omega_i),
  thrust b_i w_i^2 (eq. 13), shaft power d_i w_i^3 (eq. 14 with P = Q w), throttle w_i / w_max,i;
* electrical power P_el = sum P_shaft / (eta_motor eta_ESC) + P_avionics (:mod:`.propulsion.powertrain`);
* hover autonomy: constant-power discharge of the battery (:mod:`.propulsion.battery`), ending at
  the usable capacity, at the cut-off voltage, or when voltage sag lowers w_max(V) = w_max V / V_nom
  below the hover speed;
* thrust-to-weight sum b_i w_max,i^2 / (m g); payload at a minimum thrust-to-weight; the paper's
  Fig. 7 maximum vertical acceleration sum b_i w_max,i^2 / m - g;
* agility: the largest torque about each body axis reachable with 0 <= w_i <= w_max,i
  (:func:`mjrotor.model.cas.control_authority`, other axes free) times I^-1.

``omega_max`` is the airframe's, at the battery's nominal voltage, whatever the propeller.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.airframe import Airframe, parse_airframe
from ..model.cas import cas_matrix, control_authority, hover_allocation, independent_rows
from ..propulsion.battery import Discharge, constant_power_discharge
from ..propulsion.powertrain import GRAM_FORCE, grams_per_watt, shaft_power
from ..util.constants import GRAVITY, RPM_PER_RAD_S

DEFAULT_MIN_THRUST_TO_WEIGHT = 2.0


@dataclass(frozen=True)
class Hover:
    """The hover operating point (per rotor arrays, SI)."""

    omega2: np.ndarray  # rad^2/s^2, Gamma_B^+ [0 0 m g 0 0 0] (eq. 20); may be < 0 (needs_negative)
    omega: np.ndarray  # rad/s, sqrt(max(omega2, 0))
    thrust: np.ndarray  # N, b_i w_i^2
    shaft_power: np.ndarray  # W, d_i w_i^3
    throttle: np.ndarray  # w_i / w_max,i

    @property
    def shaft_power_total(self) -> float:
        return float(self.shaft_power.sum())

    @property
    def needs_negative(self) -> bool:
        """Some rotor would need w^2 < 0 (beyond rounding): these rotors cannot hold a hover."""
        return bool(np.any(self.omega2 < -1e-9 * np.abs(self.omega2).max()))

    @property
    def feasible(self) -> bool:
        """Every rotor within 0 <= w_i <= w_max,i."""
        return (
            not self.needs_negative
            and bool(np.all(self.throttle <= 1.0 + 1e-12) and np.all(np.isfinite(self.omega)))
        )


def hover_solution(airframe: Airframe) -> Hover:
    """Rotor speeds, thrusts, shaft powers and throttles at hover (eqs. 13, 14, 20), whatever the
    signs of Omega (see :attr:`Hover.needs_negative`; :func:`hover_point` refuses those)."""
    omega2 = hover_allocation(airframe).omega2
    omega = np.sqrt(np.clip(omega2, 0.0, None))
    return Hover(
        omega2=omega2,
        omega=omega,
        thrust=airframe.b * omega**2,
        shaft_power=shaft_power(airframe.d, omega),
        throttle=omega / airframe.omega_max,
    )


def hover_point(airframe: Airframe) -> Hover:
    """The hover operating point; ValueError when a rotor would need w^2 < 0."""
    hover = hover_solution(airframe)
    if hover.needs_negative:
        raise ValueError(f"{airframe.name}: hover needs a negative w^2 on some rotor: {hover.omega2}")
    return hover


def thrust_to_weight(airframe: Airframe) -> float:
    """sum b_i w_max,i^2 / (m g) (the collective thrust with every rotor at w_max)."""
    return control_authority(airframe).max_thrust_n / airframe.weight


def max_vertical_acceleration(airframe: Airframe) -> float:
    """The paper's Fig. 7: sum b_i w_max,i^2 / m - g (m/s^2), open loop at full thrust."""
    return control_authority(airframe).max_thrust_n / airframe.mass - GRAVITY


def payload(airframe: Airframe, min_thrust_to_weight: float = DEFAULT_MIN_THRUST_TO_WEIGHT) -> float:
    """Mass (kg) that can be added while keeping thrust-to-weight >= the minimum (negative: none)."""
    return control_authority(airframe).max_thrust_n / (GRAVITY * min_thrust_to_weight) - airframe.mass


def max_angular_acceleration(airframe: Airframe) -> np.ndarray:
    """(3,) rad/s^2 about body x, y, z: the axis's torque authority times (I^-1)_kk."""
    auth = control_authority(airframe)
    torque = np.array([auth.max_roll_torque_nm, auth.max_pitch_torque_nm, auth.max_yaw_torque_nm])
    return np.diag(np.linalg.inv(airframe.inertia)) * torque


@dataclass(frozen=True)
class HoverMargins:
    """Attitude and yaw authority left at hover: the torque about each body axis the allocator
    reaches from the hover command, each way, before some rotor hits 0 or w_max (N m), moving
    along that axis's column of the pseudo-inverse (the direction the allocator moves in)."""

    torque_nm: np.ndarray  # (3, 2) roll, pitch, yaw x (positive, negative) reach, N m
    angular_acceleration: np.ndarray  # (3,) rad/s^2 of the weaker way: min reach x (I^-1)_kk

    @property
    def weakest(self) -> float:
        """The smallest of the three weaker-way torques, N m."""
        return float(self.torque_nm.min())


def hover_margins(airframe: Airframe) -> HoverMargins:
    """The :class:`HoverMargins` of ``airframe`` (0 on an axis it cannot set, or at a hover at a bound)."""
    gamma = cas_matrix(airframe)
    rows = independent_rows(gamma)
    mix = np.zeros((airframe.n_rotors, 6))
    mix[:, list(rows)] = np.linalg.pinv(gamma[list(rows)])
    hover = np.clip(hover_allocation(airframe, gamma).omega2, 0.0, None)
    top = airframe.omega_max**2
    reach = np.zeros((3, 2))
    for k, row in enumerate((3, 4, 5)):
        if row not in rows:
            continue
        for j, sign in enumerate((1.0, -1.0)):
            step = sign * mix[:, row]
            up, down = step > 1e-300, step < -1e-300
            limits = np.concatenate([(top[up] - hover[up]) / step[up], (0.0 - hover[down]) / step[down]])
            reach[k, j] = max(float(limits.min()), 0.0) if limits.size else 0.0
    inv = np.diag(np.linalg.inv(airframe.inertia))
    return HoverMargins(reach, reach.min(axis=1) * inv)


@dataclass(frozen=True)
class Analysis:
    airframe: Airframe
    hover: Hover
    thrust_to_weight: float
    max_vertical_acceleration: float  # m/s^2
    min_thrust_to_weight: float
    payload: float  # kg at min_thrust_to_weight
    max_angular_acceleration: np.ndarray  # rad/s^2, body x y z
    electrical_power: float | None  # W, None without a power section
    autonomy: Discharge | None  # None without power and battery sections
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def autonomy_min(self) -> float | None:
        return None if self.autonomy is None else self.autonomy.time / 60.0

    @property
    def grams_per_watt(self) -> float | None:
        """Hover efficiency: vehicle mass in grams per electrical watt."""
        if self.electrical_power is None:
            return None
        return float(grams_per_watt(self.airframe.weight, self.electrical_power))

    @property
    def grams_per_shaft_watt(self) -> float:
        return float(grams_per_watt(self.airframe.weight, self.hover.shaft_power_total))

    def to_dict(self) -> dict[str, Any]:
        af, h = self.airframe, self.hover
        auto = self.autonomy
        return {
            "airframe": af.name,
            "n_rotors": af.n_rotors,
            "mass_kg": af.mass,
            "propellers": propeller_labels(af),
            "coax_model": af.coax.name if af.coax is not None else None,
            "hover": {
                "omega_rad_s": h.omega.tolist(),
                "rpm": (h.omega * RPM_PER_RAD_S).tolist(),
                "throttle": h.throttle.tolist(),
                "thrust_n": h.thrust.tolist(),
                "shaft_power_w": h.shaft_power.tolist(),
                "shaft_power_total_w": h.shaft_power_total,
                "feasible": h.feasible,
            },
            "electrical_power_w": self.electrical_power,
            "grams_per_watt": self.grams_per_watt,
            "grams_per_shaft_watt": self.grams_per_shaft_watt,
            "autonomy_s": None if auto is None else auto.time,
            "autonomy_min": self.autonomy_min,
            "autonomy_end": None if auto is None else auto.reason,
            "battery_current_a": None if auto is None else [auto.current_start, auto.current_end],
            "battery_voltage_v": None if auto is None else [auto.voltage_start, auto.voltage_end],
            "thrust_to_weight": self.thrust_to_weight,
            "min_thrust_to_weight": self.min_thrust_to_weight,
            "payload_kg": self.payload,
            "max_vertical_acceleration_m_s2": self.max_vertical_acceleration,
            "max_angular_acceleration_rad_s2": self.max_angular_acceleration.tolist(),
            # roll, pitch, yaw torque the allocator reaches from the hover command, the weaker way (N m)
            "hover_margins_nm": hover_margins(af).torque_nm.min(axis=1).tolist(),
            "notes": list(self.notes),
        }

    def describe(self) -> str:
        af, h = self.airframe, self.hover
        props = propeller_labels(af)
        prop_text = " / ".join(f"{lvl} {name}" for lvl, name in props.items()) if len(props) > 1 else next(
            iter(props.values())
        )
        lines = [f"{af.name}: {af.n_rotors} rotors, mass {af.mass:.3f} kg, propeller {prop_text}"]
        if af.coax is not None:
            lines.append(
                f"coaxial wake model: {af.coax.name} (bottom rotors b x {af.coax.thrust_factor:.3f}, "
                f"d x {af.coax.torque_factor:.3f}; pair power ratio {af.coax.pair_power_ratio:.3f})"
            )
        lines.append(
            f"hover: omega {_span(h.omega)} rad/s ({_span(h.omega * RPM_PER_RAD_S)} rpm), "
            f"throttle {100 * h.throttle.max():.1f} % of omega_max (max rotor), "
            f"thrust {_span(h.thrust / GRAM_FORCE)} gf per rotor"
        )
        power = f"power: shaft {h.shaft_power_total:.1f} W ({self.grams_per_shaft_watt:.2f} g/W)"
        if self.electrical_power is not None and af.power is not None:
            power += (
                f", electrical {self.electrical_power:.1f} W ({self.grams_per_watt:.2f} g/W; motor "
                f"{af.power.motor_efficiency:.2f} x ESC {af.power.esc_efficiency:.2f}, avionics "
                f"{af.power.avionics_power:.1f} W)"
            )
        lines.append(power)
        auto, bat = self.autonomy, af.battery
        if auto is not None and bat is not None:
            lines.append(
                f"hover autonomy: {auto.time / 60:.2f} min ({bat.cells}S {bat.capacity_mah:.0f} mAh, "
                f"{100 * bat.usable_fraction:.0f} % usable; ended by {auto.reason}; "
                f"{auto.current_start:.2f}-{auto.current_end:.2f} A, {auto.voltage_start:.2f}-{auto.voltage_end:.2f} V)"
            )
        lines.append(
            f"thrust-to-weight {self.thrust_to_weight:.2f}; payload {self.payload:.3f} kg at T/W >= "
            f"{self.min_thrust_to_weight:g}; max vertical acceleration {self.max_vertical_acceleration:.1f} m/s^2 "
            "(Fig. 7)"
        )
        a = self.max_angular_acceleration
        lines.append(f"max angular acceleration: roll {a[0]:.0f}, pitch {a[1]:.0f}, yaw {a[2]:.0f} rad/s^2")
        lines.extend(f"note: {n}" for n in self.notes)
        return "\n".join(lines)


def _span(values: np.ndarray) -> str:
    lo, hi = float(np.min(values)), float(np.max(values))
    return f"{lo:.0f}" if f"{lo:.0f}" == f"{hi:.0f}" else f"{lo:.0f}-{hi:.0f}"


def propeller_labels(airframe: Airframe) -> dict[str, str]:
    """Propeller name per rotor level ({'all': name} when every rotor has the same)."""
    by_level: dict[str, set[str]] = {}
    for r in airframe.rotors:
        by_level.setdefault(r.level, set()).add(r.propulsion.propeller or "(explicit b, d)")
    names = {n for s in by_level.values() for n in s}
    if len(names) == 1:
        return {"all": names.pop()}
    return {lvl: ", ".join(sorted(s)) for lvl, s in by_level.items()}


def analyze(airframe: Airframe, min_thrust_to_weight: float = DEFAULT_MIN_THRUST_TO_WEIGHT) -> Analysis:
    """Every analysis of the module for one airframe."""
    hover = hover_point(airframe)
    notes: list[str] = []
    p_el = None
    auto = None
    if not hover.feasible:
        notes.append(f"cannot hover: needs {100 * hover.throttle.max():.0f} % of omega_max")
    if airframe.power is None:
        notes.append("no 'power' section: electrical power and autonomy need motor and ESC efficiency")
    else:
        p_el = float(airframe.power.electrical_power(hover.shaft_power_total))
        if airframe.battery is None:
            notes.append("no 'battery' section: no autonomy")
        else:
            bat = airframe.battery
            auto = constant_power_discharge(bat, p_el, min_voltage=bat.nominal_voltage * float(hover.throttle.max()))
    if airframe.coax is not None and airframe.coax.name == "none":
        notes.append("coaxial pairs without a wake penalty (coax model none); try --coax momentum")
    return Analysis(
        airframe=airframe,
        hover=hover,
        thrust_to_weight=thrust_to_weight(airframe),
        max_vertical_acceleration=max_vertical_acceleration(airframe),
        min_thrust_to_weight=min_thrust_to_weight,
        payload=payload(airframe, min_thrust_to_weight),
        max_angular_acceleration=max_angular_acceleration(airframe),
        electrical_power=p_el,
        autonomy=auto,
        notes=tuple(notes),
    )


# ---------------------------------------------------------------------------------------------
# variants of an airframe, rebuilt from its spec (so that every derived number is recomputed)

_COEFFS = ("b", "d", "propeller")


def _strip(section: Any) -> dict:
    return {k: v for k, v in dict(section or {}).items() if k not in _COEFFS}


def with_propeller(airframe: Airframe, propeller: str, bottom: str | None = None) -> Airframe:
    """The airframe with ``propeller`` on every rotor (``bottom`` on the bottom rotors of coaxial
    pairs, if given); explicit b, d and per-rotor propellers are dropped. AirframeError if unknown."""
    spec = copy.deepcopy(airframe.spec)
    spec["propulsion"] = {**_strip(spec.get("propulsion")), "propeller": propeller}
    pb = _strip(spec.get("propulsion_bottom"))
    if bottom is not None:
        pb["propeller"] = bottom
    if pb:
        spec["propulsion_bottom"] = pb
    else:
        spec.pop("propulsion_bottom", None)
    for rotor in spec.get("rotors") or []:
        if isinstance(rotor, dict) and isinstance(rotor.get("propulsion"), dict):
            rotor["propulsion"] = _strip(rotor["propulsion"]) or None
    label = propeller if bottom is None else f"{propeller}/{bottom}"
    return parse_airframe(spec, source=f"{airframe.source} [propeller {label}]", allow_infeasible=True)


def with_coax(airframe: Airframe, model: str) -> Airframe:
    """The airframe with another coaxial wake model (a name of mjrotor.propulsion.coax.COAX_MODELS)."""
    spec = copy.deepcopy(airframe.spec)
    spec["coax"] = {"model": model}
    return parse_airframe(spec, source=f"{airframe.source} [coax {model}]", allow_infeasible=True)
