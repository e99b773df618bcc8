"""Airframe specification: dataclasses, YAML loading and validation.

One source of truth: every physical number of a vehicle (mass, inertia, rotor positions, axes
and spins, b, d, omega_max, motor time constant, rotor inertia J_TP) lives in a validated
:class:`Airframe`. Conventions: SI units, body frame FLU with its origin
at the centre of gravity, spin P_i = +1 for a rotor turning clockwise seen from above.
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ..propulsion.battery import LIPO_OCV, Battery
from ..propulsion.coax import COAX_MODELS, DEFAULT_COAX_MODEL, CoaxModel
from ..propulsion.database import get_propeller
from ..propulsion.powertrain import PowerTrain
from ..util.constants import GRAVITY
from ..util.errors import AirframeError
from ..util.suggest import suggest
from ..util.yamlio import Fields, LineMap, SpecError, check_vector, load_yaml
from .layouts import ALIASES, COAXIAL, LAYOUTS, cos_sin_deg, resolve_layout

INTEGRATORS = ("rk4", "euler", "implicitfast")
SPINS = {"cw": 1, "ccw": -1}
MIN_ROTOR_SEPARATION_M = 1e-6

TOP_KEYS = (
    "name",
    "description",
    "source",
    "mass",
    "inertia",
    "layout",
    "arm_length",
    "coax_spacing",
    "rotor_z",
    "rotors",
    "propulsion",
    "propulsion_bottom",
    "coax",
    "power",
    "battery",
    "simulation",
    "drag",
)
PROPULSION_KEYS = ("propeller", "b", "d", "omega_max", "motor_time_constant", "rotor_inertia")
ROTOR_KEYS = ("name", "position", "angle_deg", "arm", "z", "spin", "axis", "tilt_deg", "level", "propulsion")
LEVELS = ("mid", "top", "bottom")
# wake model of coaxial pairs when the spec has no 'coax' section: none, so that Gamma_B of a bare
# spec is the geometric (PX4) matrix; shipped coaxial airframes say 'coax: {model: momentum}', and a
# 'coax' section without a model uses DEFAULT_COAX_MODEL (momentum theory)
ABSENT_COAX_MODEL = "none"
COAX_KEYS = ("model", "thrust_factor", "torque_factor")
POWER_KEYS = ("motor_efficiency", "esc_efficiency", "avionics_power")
BATTERY_KEYS = (
    "cells",
    "capacity_mah",
    "usable_fraction",
    "cell_resistance",
    "cutoff_cell_voltage",
    "nominal_cell_voltage",
    "peukert_exponent",
    "peukert_reference_current",
    "ocv",
)


@dataclass(frozen=True, eq=False)
class Propulsion:
    """Per-rotor propulsion constants (eqs. 13-14): T = b w^2, Q = d w^2."""

    b: float  # thrust coefficient, N s^2 (N per (rad/s)^2)
    d: float  # drag-torque coefficient, N m s^2
    omega_max: float  # rad/s
    motor_time_constant: float = 0.0  # s; first-order lag on w^2 (0: none)
    rotor_inertia: float = 0.0  # J_TP, kg m^2, propeller + motor bell about the spin axis
    propeller: str | None = None  # name in the propeller database, when b, d came from there
    # coaxial lower rotor: b, d of the propeller in free air, before the wake penalty that b, d
    # above include (mjrotor.propulsion.coax); None when b, d are free-air values
    b_isolated: float | None = None
    d_isolated: float | None = None

    @property
    def free_air(self) -> tuple[float, float]:
        """(b, d) of the propeller in free air, without any coaxial wake penalty."""
        return (
            self.b if self.b_isolated is None else self.b_isolated,
            self.d if self.d_isolated is None else self.d_isolated,
        )


@dataclass(frozen=True, eq=False)
class Rotor:
    """One rotor: position relative to the COG (FLU, m), unit thrust axis, spin P_i."""

    name: str
    position: np.ndarray  # (3,)
    axis: np.ndarray  # (3,) unit
    spin: int  # +1 CW seen from above, -1 CCW
    propulsion: Propulsion
    level: str = "mid"  # coaxial pairs: "top"/"bottom"

    @property
    def is_flat(self) -> bool:
        return bool(np.allclose(self.axis, (0.0, 0.0, 1.0), atol=1e-12))


@dataclass(frozen=True, eq=False)
class SimSettings:
    timestep: float = 0.001  # s
    integrator: str = "rk4"  # rk4 | euler | implicitfast
    ground: bool = False  # add a visual ground plane to the MJCF


@dataclass(frozen=True, eq=False)
class BodyDrag:
    """Linear body drag in the body frame: F = -linear * v^B, T = -angular * w^B."""

    linear: np.ndarray = field(default_factory=lambda: np.zeros(3))  # N s/m
    angular: np.ndarray = field(default_factory=lambda: np.zeros(3))  # N m s/rad

    @property
    def active(self) -> bool:
        return bool(np.any(self.linear) or np.any(self.angular))


@dataclass(frozen=True, eq=False)
class Airframe:
    name: str
    mass: float  # kg
    inertia: np.ndarray  # (3, 3) kg m^2 about the COG, body frame
    rotors: tuple[Rotor, ...]
    simulation: SimSettings = field(default_factory=SimSettings)
    drag: BodyDrag = field(default_factory=BodyDrag)
    layout: str | None = None
    arm_length: float | None = None
    description: str = ""
    source: str = "<dict>"
    spec: dict = field(default_factory=dict)  # the mapping it was built from
    coax: CoaxModel | None = None  # wake penalty applied to the bottom rotors (None: no bottom rotors)
    power: PowerTrain | None = None  # motor/ESC efficiency, avionics power (None: not given)
    battery: Battery | None = None  # None: not given

    @property
    def n_rotors(self) -> int:
        return len(self.rotors)

    @cached_property
    def positions(self) -> np.ndarray:
        return np.array([r.position for r in self.rotors], dtype=float).reshape(-1, 3)

    @cached_property
    def axes(self) -> np.ndarray:
        return np.array([r.axis for r in self.rotors], dtype=float).reshape(-1, 3)

    @cached_property
    def spins(self) -> np.ndarray:
        return np.array([r.spin for r in self.rotors], dtype=float)

    def _prop(self, name: str) -> np.ndarray:
        return np.array([getattr(r.propulsion, name) for r in self.rotors], dtype=float)

    @cached_property
    def b(self) -> np.ndarray:
        return self._prop("b")

    @cached_property
    def d(self) -> np.ndarray:
        return self._prop("d")

    @cached_property
    def omega_max(self) -> np.ndarray:
        return self._prop("omega_max")

    @cached_property
    def b_isolated(self) -> np.ndarray:
        """Per-rotor b in free air (before the coaxial wake penalty of the bottom rotors)."""
        return np.array([r.propulsion.free_air[0] for r in self.rotors], dtype=float)

    @cached_property
    def d_isolated(self) -> np.ndarray:
        return np.array([r.propulsion.free_air[1] for r in self.rotors], dtype=float)

    @cached_property
    def time_constants(self) -> np.ndarray:
        return self._prop("motor_time_constant")

    @cached_property
    def rotor_inertias(self) -> np.ndarray:
        return self._prop("rotor_inertia")

    @cached_property
    def rotor_momentum_matrix(self) -> np.ndarray:
        """G (3 x N), read-only: the rotors' angular momentum in the body frame is h = G w (w_i in rad/s).

        Column i is J_i s_i a_i: the rotor inertia J_TP times s_i = -P_i, the spin about the rotor's
        own axis a_i (a CW rotor, P_i = +1, turns about -a_i). The rotors' gyroscopic torque, eq. (10)
        generalised to any axis, is tau = -omega^B x h."""
        matrix = (self.axes * (self.rotor_inertias * -self.spins)[:, None]).T.copy()
        matrix.setflags(write=False)
        return matrix

    @property
    def is_flat(self) -> bool:
        return all(r.is_flat for r in self.rotors)

    @property
    def weight(self) -> float:
        return self.mass * GRAVITY

    def with_rotors(self, rotors: tuple[Rotor, ...], name: str | None = None) -> Airframe:
        """A copy with another rotor set (e.g. a failed rotor removed)."""
        return replace(self, rotors=tuple(rotors), name=name or self.name)


# ---------------------------------------------------------------------------------------------
# loading


def shipped_airframe_dirs() -> list[Path]:
    dirs: list[Path] = []
    env = os.environ.get("MJROTOR_AIRFRAMES")
    if env:
        dirs.extend(Path(p) for p in env.split(os.pathsep) if p)
    package = Path(__file__).resolve().parents[1]  # mjrotor/
    dirs.extend([package.parent / "airframes", package / "data" / "airframes"])
    return [d for d in dirs if d.is_dir()]


def shipped_airframes() -> dict[str, Path]:
    """Shipped airframe names -> YAML paths."""
    found: dict[str, Path] = {}
    for d in shipped_airframe_dirs():
        for p in sorted(d.glob("*.yaml")):
            found.setdefault(p.stem, p)
    return found


def find_airframe_file(name_or_path: str | os.PathLike) -> Path:
    text = str(name_or_path)
    p = Path(text)
    if p.suffix.lower() in (".yaml", ".yml") or os.sep in text or p.is_file():
        if p.is_dir():
            raise AirframeError("is a directory; expected an airframe YAML file or a shipped name", source=text)
        if not p.is_file():
            raise AirframeError("no such file", source=text)
        return p
    shipped = shipped_airframes()
    if text in shipped:
        return shipped[text]
    if text.lower() in shipped:
        return shipped[text.lower()]
    raise AirframeError(
        f"unknown airframe {text!r}; known airframes: {', '.join(shipped) or '(none found)'}"
        " (or give a path to a YAML file)",
        source=text,
    )


def load_airframe(name_or_path: str | os.PathLike) -> Airframe:
    """Load a shipped airframe by name (``"h6"``) or a YAML file by path, validated."""
    path = find_airframe_file(name_or_path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise AirframeError("not a text (UTF-8) YAML file", source=source) from None
    except OSError as exc:
        raise AirframeError(f"cannot read: {exc.strerror}", source=source) from None
    return parse_airframe_text(text, source=source, default_name=path.stem)


def parse_airframe_text(text: str, source: str = "<string>", default_name: str | None = None) -> Airframe:
    try:
        data, lines = load_yaml(text)
    except SpecError as exc:
        raise AirframeError(exc.message, source=source, line=exc.line, path=exc.path) from None
    return parse_airframe(data, source=source, lines=lines, default_name=default_name)


def parse_airframe(
    data: Any, source: str = "<dict>", lines: LineMap | None = None, default_name: str | None = None
) -> Airframe:
    """Validate a spec mapping (as read from YAML) and build the Airframe."""
    try:
        return _build(data, source, lines or {}, default_name)
    except SpecError as exc:
        raise AirframeError(exc.message, source=source, line=exc.line, path=exc.path) from None


def _build(data: Any, source: str, lines: LineMap, default_name: str | None) -> Airframe:
    top = Fields(data, "", lines, what="a mapping of airframe fields (name, mass, inertia, ...)")
    top.done(TOP_KEYS)
    name = top.string("name", default_name) or "airframe"
    description = top.string("description", "") or ""
    top.string("source", "")
    mass = top.number("mass", required=True, positive=True, unit="kg")
    inertia = _inertia(top)
    base_prop = _propulsion(top, "propulsion", None, required=True)
    bottom_prop = _propulsion(top, "propulsion_bottom", base_prop, required=False)
    sim = _simulation(top)
    drag = _drag(top)
    power = _power(top)
    battery = _battery(top)

    has_layout, has_rotors = top.has("layout"), top.has("rotors")
    if has_layout and has_rotors:
        raise top.error("rotors", "give either 'layout' or an explicit 'rotors' list, not both")
    layout = None
    arm_length = None
    if has_layout:
        layout, arm_length, rotors = _layout_rotors(top, base_prop, bottom_prop)
    elif has_rotors:
        for key in ("arm_length", "coax_spacing", "rotor_z"):
            if top.has(key):
                raise top.error(key, f"'{key}' applies to a named 'layout'; explicit rotors give their own positions")
        rotors = _explicit_rotors(top, base_prop, bottom_prop)
    else:
        raise top.error(None, "no rotors: give 'layout' (e.g. hex_x) with 'arm_length', or a 'rotors' list")

    _check_separation(rotors, top)
    coax = _coax(top, rotors)
    rotors = [_in_wake(r, coax) if r.level == "bottom" and coax is not None else r for r in rotors]
    assert mass is not None
    return Airframe(
        name=name,
        mass=mass,
        inertia=inertia,
        rotors=tuple(rotors),
        simulation=sim,
        drag=drag,
        layout=layout,
        arm_length=arm_length,
        description=description,
        source=source,
        spec=copy.deepcopy(dict(data)),
        coax=coax,
        power=power,
        battery=battery,
    )


def _inertia(top: Fields) -> np.ndarray:
    value = top.require("inertia", "a list [Ixx, Iyy, Izz] or a symmetric 3x3 matrix (kg m^2)")
    what = "[Ixx, Iyy, Izz] or a 3x3 list of lists (kg m^2)"
    if isinstance(value, list) and len(value) == 3 and all(isinstance(v, list) for v in value):
        rows = [top_vector(top, "inertia", row, 3, what) for row in value]
        matrix = np.array(rows, dtype=float)
        if not np.allclose(matrix, matrix.T, rtol=0, atol=1e-12 * max(1.0, np.abs(matrix).max())):
            raise top.error("inertia", "the 3x3 inertia matrix must be symmetric")
        matrix = 0.5 * (matrix + matrix.T)
    else:
        diag = top.vector("inertia", 3, unit="kg m^2")
        matrix = np.diag(np.array(diag, dtype=float))
    eig = np.linalg.eigvalsh(matrix)
    if eig.min() <= 0:
        raise top.error("inertia", f"must be positive definite (principal moments {_fmt(eig)})")
    i1, i2, i3 = eig
    tol = 1e-9 * eig.max()
    if i1 + i2 < i3 - tol:
        raise top.error(
            "inertia",
            f"breaks the triangle inequality: principal moments {_fmt(eig)} need I1 + I2 >= I3 "
            "(Ixx + Iyy >= Izz for a diagonal tensor); no rigid body has such an inertia",
        )
    return matrix


def top_vector(top: Fields, key: str, value: Any, n: int, what: str) -> list[float]:
    return check_vector(value, n, what, err=lambda m: top.error(key, m))


def _fmt(values: Any) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def _propulsion(parent: Fields, key: str, base: Propulsion | None, *, required: bool) -> Propulsion | None:
    if not parent.has(key):
        if required:
            raise parent.error(
                key,
                "missing; expected a mapping with b, d, omega_max (and optionally motor_time_constant, rotor_inertia)",
            )
        parent.raw(key)
        return base
    f = Fields(parent.raw(key), parent.child(key), parent.lines)
    f.done(PROPULSION_KEYS)
    values: dict[str, Any] = {}
    if f.has("propeller"):
        values.update(_propeller_coefficients(f))
    for name, unit, positive in (
        ("b", "N s^2, thrust = b w^2", True),
        ("d", "N m s^2, drag torque = d w^2", False),
        ("omega_max", "rad/s", True),
        ("motor_time_constant", "s", False),
        ("rotor_inertia", "kg m^2", False),
    ):
        if f.has(name):
            values[name] = f.number(name, positive=positive, nonnegative=not positive, unit=unit)
        else:
            f.raw(name)
    merged: dict[str, Any] = (
        {}
        if base is None
        else {
            "b": base.b,
            "d": base.d,
            "omega_max": base.omega_max,
            "motor_time_constant": base.motor_time_constant,
            "rotor_inertia": base.rotor_inertia,
            "propeller": base.propeller,
        }
    )
    merged.update(values)
    for name in ("b", "d", "omega_max"):
        if name not in merged:
            raise f.error(
                name, "missing; expected a number" + (" (or name a 'propeller')" if name != "omega_max" else "")
            )
    return Propulsion(**merged)


def _propeller_coefficients(f: Fields) -> dict[str, Any]:
    """b and d of a named propeller from the propeller database (propulsion module)."""
    raw = f.raw("propeller")
    if isinstance(raw, bool) or not isinstance(raw, (str, int)):
        raise f.error("propeller", f"expected a propeller name such as 5030_2, got {raw!r}")
    try:
        prop = get_propeller(raw)  # an unquoted 5030_2 reaches here as the int 50302
    except KeyError as exc:
        raise f.error("propeller", str(exc.args[0]) if exc.args else f"unknown propeller {raw!r}") from None
    return {"b": prop.b, "d": prop.d, "propeller": prop.name}


def _in_wake(rotor: Rotor, coax: CoaxModel) -> Rotor:
    """The bottom rotor of a coaxial pair with the wake penalty on its b and d (mjrotor.propulsion.coax)."""
    p = rotor.propulsion
    b0, d0 = p.free_air
    prop = replace(p, b=b0 * coax.thrust_factor, d=d0 * coax.torque_factor, b_isolated=b0, d_isolated=d0)
    return replace(rotor, propulsion=prop)


def _coax(top: Fields, rotors: list[Rotor]) -> CoaxModel | None:
    has_bottom = any(r.level == "bottom" for r in rotors)
    for key in ("coax", "propulsion_bottom"):
        if top.has(key) and not has_bottom:
            raise top.error(key, "applies to coaxial pairs only: this airframe has no bottom rotors")
    if not has_bottom:
        top.raw("coax")
        return None
    if not top.has("coax"):
        top.raw("coax")
        return COAX_MODELS[ABSENT_COAX_MODEL]
    f = Fields(top.raw("coax"), "coax", top.lines, what="a mapping with model or thrust_factor/torque_factor")
    f.done(COAX_KEYS)
    name = f.string("model", None)
    base = COAX_MODELS[DEFAULT_COAX_MODEL]
    if name is not None:
        if name not in COAX_MODELS:
            hint = suggest(name, list(COAX_MODELS))
            raise f.error("model", f"unknown coax model {name!r}{hint}; expected one of {', '.join(COAX_MODELS)}")
        base = COAX_MODELS[name]
    kt = f.number("thrust_factor", None, positive=True, unit="lower-rotor b multiplier, <= 1")
    kq = f.number("torque_factor", None, positive=True, unit="lower-rotor d multiplier, <= 2")
    if kt is not None and kt > 1.0:
        raise f.error("thrust_factor", f"expected a factor in (0, 1] (the wake cannot add thrust), got {kt}")
    if kq is not None and kq > 2.0:
        raise f.error("torque_factor", f"expected a factor in (0, 2], got {kq}")
    if kt is None and kq is None:
        return base
    return CoaxModel(
        "custom" if name is None else f"{name} (custom factors)",
        base.thrust_factor if kt is None else kt,
        base.torque_factor if kq is None else kq,
        "given in the airframe's coax section",
    )


def _power(top: Fields) -> PowerTrain | None:
    if not top.has("power"):
        top.raw("power")
        return None
    f = Fields(top.raw("power"), "power", top.lines, what="a mapping with motor_efficiency, esc_efficiency")
    f.done(POWER_KEYS)
    eff = {}
    for key in ("motor_efficiency", "esc_efficiency"):
        value = f.number(key, required=True, positive=True, unit="fraction in (0, 1]")
        assert value is not None
        if value > 1.0:
            raise f.error(key, f"expected an efficiency in (0, 1], got {value}")
        eff[key] = value
    avionics = f.number("avionics_power", 0.0, nonnegative=True, unit="W") or 0.0
    return PowerTrain(eff["motor_efficiency"], eff["esc_efficiency"], avionics)


def _battery(top: Fields) -> Battery | None:
    if not top.has("battery"):
        top.raw("battery")
        return None
    f = Fields(top.raw("battery"), "battery", top.lines, what="a battery mapping (cells, capacity_mah, ...)")
    f.done(BATTERY_KEYS)
    cells = f.require("cells", "a whole number of cells in series >= 1")
    if isinstance(cells, bool) or not isinstance(cells, int) or cells < 1:
        raise f.error("cells", f"expected a whole number of cells in series >= 1, got {cells!r}")
    capacity = f.number("capacity_mah", required=True, positive=True, unit="mAh")
    usable = f.number("usable_fraction", 0.8, positive=True, unit="fraction of the capacity in (0, 1]")
    r_cell = f.number("cell_resistance", 0.0, nonnegative=True, unit="ohm per cell")
    cutoff = f.number("cutoff_cell_voltage", 3.3, positive=True, unit="V per cell, under load")
    nominal = f.number("nominal_cell_voltage", 3.7, positive=True, unit="V per cell, at which omega_max holds")
    peukert = f.number("peukert_exponent", 1.0, positive=True, unit="k >= 1")
    i_ref = f.number("peukert_reference_current", None, positive=True, unit="A")
    assert capacity is not None and usable is not None and r_cell is not None
    assert cutoff is not None and nominal is not None and peukert is not None
    if usable > 1.0:
        raise f.error("usable_fraction", f"expected a fraction in (0, 1], got {usable}")
    if not 1.0 <= peukert <= 1.5:
        raise f.error("peukert_exponent", f"expected a Peukert exponent in [1, 1.5], got {peukert}")
    soc, ocv = _ocv_table(f)
    if cutoff >= ocv[-1]:
        raise f.error("cutoff_cell_voltage", f"{cutoff} V is not below the full-charge cell voltage {ocv[-1]} V")
    return Battery(
        cells=cells,
        capacity=capacity * 3.6,
        usable_fraction=usable,
        cell_resistance=r_cell,
        cutoff_cell_voltage=cutoff,
        nominal_cell_voltage=nominal,
        peukert_exponent=peukert,
        peukert_reference_current=i_ref,
        ocv_soc=soc,
        ocv_cell=ocv,
    )


def _ocv_table(f: Fields) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The battery's open-circuit cell voltage table [[soc, V], ...] (default: typical LiPo)."""
    if not f.has("ocv"):
        f.raw("ocv")
        return tuple(p[0] for p in LIPO_OCV), tuple(p[1] for p in LIPO_OCV)
    what = "a list of [state_of_charge, cell_voltage] pairs, SOC rising from 0 to 1, voltage not falling"
    rows = f.raw("ocv")
    if not isinstance(rows, list) or len(rows) < 2:
        raise f.error("ocv", f"expected {what}")
    pairs = [top_vector(f, "ocv", row, 2, what) for row in rows]
    soc = tuple(p[0] for p in pairs)
    volts = tuple(p[1] for p in pairs)
    if soc[0] != 0.0 or soc[-1] != 1.0 or any(b <= a for a, b in zip(soc, soc[1:], strict=False)):
        raise f.error("ocv", f"state of charge must rise strictly from 0 to 1; got {list(soc)}")
    if min(volts) <= 0 or any(b < a for a, b in zip(volts, volts[1:], strict=False)):
        raise f.error("ocv", f"cell voltages must be positive and must not fall as SOC rises; got {list(volts)}")
    return soc, volts


def _simulation(top: Fields) -> SimSettings:
    if not top.has("simulation"):
        top.raw("simulation")
        return SimSettings()
    f = Fields(top.raw("simulation"), "simulation", top.lines)
    f.done(("timestep", "integrator", "ground"))
    timestep = f.number("timestep", 0.001, positive=True, unit="s")
    integrator = (f.string("integrator", "rk4") or "rk4").lower()
    if integrator not in INTEGRATORS:
        raise f.error("integrator", f"unknown integrator {integrator!r}; expected one of {', '.join(INTEGRATORS)}")
    assert timestep is not None
    if timestep > 0.1:
        raise f.error("timestep", f"{timestep} s is too long for a multirotor; expected at most 0.1 s")
    return SimSettings(timestep=timestep, integrator=integrator, ground=f.boolean("ground", False))


def _drag(top: Fields) -> BodyDrag:
    if not top.has("drag"):
        top.raw("drag")
        return BodyDrag()
    f = Fields(top.raw("drag"), "drag", top.lines)
    f.done(("linear", "angular"))
    lin = f.vector("linear", 3, [0.0, 0.0, 0.0], unit="N s/m, body frame")
    ang = f.vector("angular", 3, [0.0, 0.0, 0.0], unit="N m s/rad, body frame")
    for key, v in (("linear", lin), ("angular", ang)):
        if min(v) < 0:  # type: ignore[arg-type]
            raise f.error(key, "drag coefficients must be non-negative")
    return BodyDrag(np.array(lin, dtype=float), np.array(ang, dtype=float))


def _layout_rotors(
    top: Fields, prop: Propulsion | None, bottom_prop: Propulsion | None
) -> tuple[str, float, list[Rotor]]:
    raw = top.raw("layout")
    if not isinstance(raw, str):
        raise top.error("layout", "expected a layout name such as hex_x")
    layout = resolve_layout(raw)
    if layout is None:
        names = list(LAYOUTS) + list(ALIASES)
        raise top.error(
            "layout", f"unknown layout {raw!r}{suggest(raw.lower(), names)}; expected one of {', '.join(names)}"
        )
    arm = top.number("arm_length", required=True, positive=True, unit="m, rotor centre to COG")
    z0 = top.number("rotor_z", 0.0, unit="m, height of the rotor plane above the COG") or 0.0
    spacing = 0.0
    if layout in COAXIAL:
        spacing = (
            top.number("coax_spacing", required=True, positive=True, unit="m, vertical distance of a coaxial pair")
            or 0.0
        )
    elif top.has("coax_spacing"):
        raise top.error("coax_spacing", f"only coaxial layouts (hex_cox, octa_cox) have a coax_spacing, not {layout}")
    assert arm is not None and prop is not None
    rotors = []
    for lr in LAYOUTS[layout]:
        z = z0 + {"top": 0.5 * spacing, "bottom": -0.5 * spacing}.get(lr.level, 0.0)
        c, s = lr.unit_xy()
        pos = np.array([arm * c, arm * s, z])
        rprop = bottom_prop if lr.level == "bottom" and bottom_prop is not None else prop
        rotors.append(Rotor(lr.name, pos, np.array([0.0, 0.0, 1.0]), SPINS[lr.spin], rprop, lr.level))
    return layout, arm, rotors


def _explicit_rotors(top: Fields, prop: Propulsion | None, bottom_prop: Propulsion | None) -> list[Rotor]:
    items = top.raw("rotors")
    if not isinstance(items, list) or not items:
        raise top.error("rotors", "no rotors: expected a non-empty list of rotors")
    rotors = []
    for i, item in enumerate(items):
        f = Fields(item, f"rotors[{i}]", top.lines, what="a rotor mapping (position or angle_deg + arm, spin)")
        f.done(ROTOR_KEYS)
        name = f.string("name", f"rotor{i + 1}") or f"rotor{i + 1}"
        if f.has("position"):
            for k in ("angle_deg", "arm"):
                if f.has(k):
                    raise f.error(k, "give either 'position' or 'angle_deg' + 'arm', not both")
            pos = np.array(f.vector("position", 3, unit="m, FLU relative to the COG"), dtype=float)
        else:
            angle = f.number(
                "angle_deg", required=True, unit="deg, counter-clockwise from the nose (FLU), or give 'position'"
            )
            arm = f.number("arm", required=True, positive=True, unit="m")
            z = f.number("z", 0.0, unit="m") or 0.0
            assert angle is not None and arm is not None
            c, s = cos_sin_deg(angle)
            pos = np.array([arm * c, arm * s, z])
        spin_raw = f.require("spin", "cw or ccw")
        if not isinstance(spin_raw, str) or spin_raw.lower() not in SPINS:
            raise f.error("spin", f"expected cw or ccw, got {spin_raw!r}")
        axis = _rotor_axis(f, pos)
        level = f.string("level", "mid") or "mid"
        if level not in LEVELS:
            raise f.error("level", f"expected one of {', '.join(LEVELS)} (coaxial pairs: top/bottom), got {level!r}")
        base = bottom_prop if level == "bottom" and bottom_prop is not None else prop
        rprop = _propulsion(f, "propulsion", base, required=base is None)
        assert rprop is not None
        rotors.append(Rotor(name, pos, axis, SPINS[spin_raw.lower()], rprop, level))
    return rotors


def _rotor_axis(f: Fields, pos: np.ndarray) -> np.ndarray:
    if f.has("axis") and f.has("tilt_deg"):
        raise f.error("tilt_deg", "give either 'axis' or 'tilt_deg', not both")
    if f.has("axis"):
        axis = np.array(f.vector("axis", 3, unit="unit vector, FLU"), dtype=float)
        norm = float(np.linalg.norm(axis))
        if abs(norm - 1.0) > 1e-6:
            raise f.error("axis", f"expected a unit vector, got length {norm:.6g}")
        if axis[2] <= 0:
            raise f.error("axis", "the thrust axis must point upwards (positive z component)")
        return axis / norm
    tilt = f.number("tilt_deg", 0.0, unit="deg, rotation of the axis about the arm") or 0.0
    if tilt == 0.0:
        return np.array([0.0, 0.0, 1.0])
    if abs(tilt) >= 90:
        raise f.error("tilt_deg", f"expected |tilt_deg| < 90, got {tilt}")
    radial = np.array([pos[0], pos[1], 0.0])
    rn = float(np.linalg.norm(radial))
    if rn < 1e-9:
        raise f.error("tilt_deg", "a rotor at the centre has no arm to tilt about; give 'axis'")
    u = radial / rn
    t = math.radians(tilt)
    # Rodrigues: rotate e3 about the arm direction u by t -> cos t e3 + sin t (u x e3)
    return np.array([math.sin(t) * u[1], -math.sin(t) * u[0], math.cos(t)])


def _check_separation(rotors: list[Rotor], top: Fields) -> None:
    for i in range(len(rotors)):
        for j in range(i):
            if np.linalg.norm(rotors[i].position - rotors[j].position) < MIN_ROTOR_SEPARATION_M:
                path = f"rotors[{i}].position" if top.has("rotors") else "layout"
                raise SpecError(
                    f"rotors {j + 1} ({rotors[j].name}) and {i + 1} ({rotors[i].name}) are at the same place "
                    f"{_fmt(rotors[i].position)}",
                    path,
                    top.lines.get(path, top.lines.get(f"rotors[{i}]")),
                )
