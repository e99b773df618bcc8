"""Airframe: the typed runtime model of a vehicle, built from its validated spec.

One source of truth: every physical number of a vehicle (mass, inertia, rotor positions, axes
and spins, b, d, omega_max, motor time constant, rotor inertia J_TP) lives in a validated
:class:`Airframe`. The spec's schema (fields, ranges, units, defaults, documentation) is declared
once, in :mod:`mjrotor.model.schema`; this module reads YAML, validates it against that schema
and builds the Airframe (positions and axes from layouts or angles, propellers from the
database, the coaxial wake penalty). Conventions: SI units, body frame FLU with its origin at the
centre of gravity, spin P_i = +1 for a rotor turning clockwise seen from above.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ..propulsion.battery import Battery
from ..propulsion.coax import COAX_MODELS, DEFAULT_COAX_MODEL, CoaxModel
from ..propulsion.database import get_propeller
from ..propulsion.powertrain import PowerTrain
from ..util.constants import GRAVITY
from ..util.errors import AirframeError, UnknownAirframeError
from ..util.gcpause import gc_paused
from ..util.suggest import suggest
from ..util.validation import FieldProblem, field_names, fmt, validate
from ..util.yamlio import LineMap, SpecError, line_of, load_yaml, read_yaml_file
from .feasibility import check_hover, refusal
from .layouts import LAYOUTS, cos_sin_deg
from .schema import (
    INTEGRATORS,
    LEVELS,
    SPINS,
    AirframeSpec,
    BatterySection,
    CoaxSection,
    PowerSection,
    PropulsionSpec,
    RotorSpec,
    SimulationSection,
)
from .schema.landing_gear import LandingGearSection
from .schema.limits import MIN_ROTOR_SEPARATION_M
from .schema.propulsion import INHERITED as INHERITED_PROPULSION
from .schema.propulsion import REQUIRED as REQUIRED_PROPULSION
from .schema.sensors import SENSOR_KINDS, CameraSection, SensorsSection

__all__ = ["INTEGRATORS", "LEVELS", "SPINS"]

# the keys of each mapping, from the schema (mjrotor.model.schema)
TOP_KEYS = tuple(field_names(AirframeSpec))
PROPULSION_KEYS = tuple(field_names(PropulsionSpec))
ROTOR_KEYS = tuple(field_names(RotorSpec))
COAX_KEYS = tuple(field_names(CoaxSection))
POWER_KEYS = tuple(field_names(PowerSection))
BATTERY_KEYS = tuple(field_names(BatterySection))
# wake model of coaxial pairs when the spec has no 'coax' section: none, so that Gamma_B of a bare
# spec is the geometric (PX4) matrix; shipped coaxial airframes say 'coax: {model: momentum}', and a
# 'coax' section without a model uses DEFAULT_COAX_MODEL (momentum theory)
ABSENT_COAX_MODEL = "none"


@dataclass(frozen=True, eq=False)
class Propulsion:
    """Per-rotor propulsion constants (eqs. 13-14): T = b w^2, Q = d w^2."""

    b: float  # thrust coefficient, N s^2 (N per (rad/s)^2)
    d: float  # drag-torque coefficient, N m s^2
    omega_max: float  # rad/s
    motor_time_constant: float  # s; first-order motor lag (0: none); defaults of all fields: the schema
    rotor_inertia: float  # J_TP, kg m^2, propeller + motor bell about the spin axis
    # the motor: "omega" lags w (spin-up / spin-down constants, idle speed, slew limit) and adds the
    # reaction torque of accelerating the rotor; "omega2" is the paper's lag of w^2
    motor_model: str
    motor_time_constant_up: float | None  # s; None: motor_time_constant
    motor_time_constant_down: float | None  # s; None: motor_time_constant
    omega_min: float  # rad/s, idle speed of an armed motor (a command of 0 stops it)
    slew_rate: float  # rad/s^2, largest |d w/dt| (0: no limit)
    # rotor aerodynamics (RotorPy's names and units), from the hub's air-relative velocity
    k_d: float  # rotor drag (H-force), N per (m/s) per (rad/s)
    k_z: float  # induced-inflow (axial) drag, N per (m/s) per (rad/s)
    k_h: float  # translational lift, N per (m/s)^2
    k_flap: float  # blade-flapping moment, N m per (m/s) per (rad/s)
    radius: float | None  # m, propeller radius (ground effect); None: from the propeller or the drawn disc
    propeller: str | None = None  # name in the propeller database, when b, d came from there
    # coaxial lower rotor: b, d of the propeller in free air, before the wake penalty that b, d
    # above include (mjrotor.propulsion.coax); None when b, d are free-air values
    b_isolated: float | None = None
    d_isolated: float | None = None

    @property
    def tau_up(self) -> float:
        """Spin-up time constant, s."""
        return self.motor_time_constant if self.motor_time_constant_up is None else self.motor_time_constant_up

    @property
    def tau_down(self) -> float:
        """Spin-down time constant, s."""
        return self.motor_time_constant if self.motor_time_constant_down is None else self.motor_time_constant_down

    @property
    def lagged(self) -> bool:
        return self.tau_up > 0 or self.tau_down > 0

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
    """MuJoCo settings (defaults and ranges: mjrotor.model.schema.SimulationSection)."""

    timestep: float  # s
    integrator: str  # rk4 | euler | implicitfast
    ground: bool  # the world has a ground plane at z = 0 with contacts (False: free flight)

    @classmethod
    def default(cls) -> SimSettings:
        return _simulation(SimulationSection())


@dataclass(frozen=True, eq=False)
class BodyDrag:
    """Body drag against the air, body frame: F = -(linear + |v_a| quadratic) v_a, T = -angular w^B.

    v_a = R^T (xi_dot - wind) is the air-relative velocity; ``quadratic`` is RotorPy's parasitic
    drag [c_Dx, c_Dy, c_Dz]."""

    linear: np.ndarray = field(default_factory=lambda: np.zeros(3))  # N s/m
    angular: np.ndarray = field(default_factory=lambda: np.zeros(3))  # N m s/rad
    quadratic: np.ndarray = field(default_factory=lambda: np.zeros(3))  # N s^2/m^2

    @property
    def active(self) -> bool:
        return bool(np.any(self.linear) or np.any(self.angular) or np.any(self.quadratic))


@dataclass(frozen=True, eq=False)
class Airframe:
    name: str
    mass: float  # kg
    inertia: np.ndarray  # (3, 3) kg m^2 about the COG, body frame
    rotors: tuple[Rotor, ...]
    simulation: SimSettings = field(default_factory=lambda: SimSettings.default())
    drag: BodyDrag = field(default_factory=BodyDrag)
    layout: str | None = None
    arm_length: float | None = None
    description: str = ""
    source: str = "<dict>"
    spec: dict = field(default_factory=dict)  # the mapping it was built from
    coax: CoaxModel | None = None  # wake penalty applied to the bottom rotors (None: no bottom rotors)
    power: PowerTrain | None = None  # motor/ESC efficiency, avionics power (None: not given)
    battery: Battery | None = None  # None: not given
    landing_gear: LandingGearSection = field(default_factory=LandingGearSection)  # collision geometry
    sensors: SensorsSection | None = None  # the validated ``sensors`` section (mjrotor.sensors builds from it)
    camera: CameraSection | None = None  # the validated ``camera`` section
    # why it cannot hover (mjrotor.model.feasibility), when loaded with allow_infeasible=True; () if it can
    infeasible: tuple[str, ...] = ()
    model: str = "full"  # the force model in force: "full" (aerodynamics) or "paper" (mjrotor.model.paper.paper_model)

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

    @property
    def is_flat(self) -> bool:
        return all(r.is_flat for r in self.rotors)

    @property
    def motor_model(self) -> str:
        """"omega" (lag on w, the default) or "omega2" (the paper's lag on w^2): one per airframe."""
        return self.rotors[0].propulsion.motor_model

    @property
    def weight(self) -> float:
        return self.mass * GRAVITY

    @cached_property
    def rotor_momentum_matrix(self) -> np.ndarray:
        """G (3 x N), read-only: the rotors' angular momentum in the body frame is h = G w (w_i in rad/s).

        Column i is J_i s_i a_i: the rotor inertia J_TP times s_i = -P_i, the spin about the rotor's
        own axis a_i (a CW rotor, P_i = +1, turns about -a_i). The rotors' gyroscopic torque, eq. (10)
        generalised to any axis, is tau = -omega^B x h."""
        matrix = (self.axes * (self.rotor_inertias * -self.spins)[:, None]).T.copy()
        matrix.setflags(write=False)
        return matrix

    def with_rotors(self, rotors: tuple[Rotor, ...], name: str | None = None) -> Airframe:
        """A copy with another rotor set (e.g. a failed rotor removed; not checked for a hover)."""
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
    raise UnknownAirframeError(
        text,
        f"unknown airframe {text!r}{suggest(text, shipped)}; known airframes: {', '.join(shipped) or '(none found)'}"
        " (or give a path to a YAML file)",
    )


def load_airframe(name_or_path: str | os.PathLike, *, allow_infeasible: bool = False) -> Airframe:
    """Load a shipped airframe by name (``"h6"``) or a YAML file by path, validated.

    An airframe that cannot hover or hold its yaw (:mod:`mjrotor.model.feasibility`) is refused
    (AirframeError naming the rotors) unless ``allow_infeasible``: then it loads with the reasons
    in ``Airframe.infeasible``."""
    path = find_airframe_file(name_or_path)
    source = str(path)
    try:
        data, lines = read_yaml_file(path)
    except SpecError as exc:
        raise AirframeError(exc.message, source=source, line=exc.line, path=exc.path) from None
    except OSError as exc:
        raise AirframeError(f"cannot read: {exc.strerror}", source=source) from None
    return parse_airframe(data, source=source, lines=lines, default_name=path.stem, allow_infeasible=allow_infeasible)


def parse_airframe_text(
    text: str, source: str = "<string>", default_name: str | None = None, *, allow_infeasible: bool = False
) -> Airframe:
    try:
        data, lines = load_yaml(text)
    except SpecError as exc:
        raise AirframeError(exc.message, source=source, line=exc.line, path=exc.path) from None
    return parse_airframe(data, source=source, lines=lines, default_name=default_name,
                          allow_infeasible=allow_infeasible)


def parse_airframe(
    data: Any, source: str = "<dict>", lines: LineMap | None = None, default_name: str | None = None, *,
    allow_infeasible: bool = False,
) -> Airframe:
    """Validate a spec mapping (as read from YAML) against the schema and build the Airframe (the
    garbage collector paused meanwhile: linear time for many rotors, :mod:`mjrotor.util.gcpause`);
    then check that it can hover (:func:`check_feasible`)."""
    lines = lines or {}
    try:
        with gc_paused():
            spec = validate(AirframeSpec, data)
            airframe = build_airframe(spec, data, source=source, default_name=default_name)
    except FieldProblem as exc:
        raise AirframeError(exc.message, source=source, line=line_of(lines, exc.path), path=exc.path) from None
    return check_feasible(airframe, allow_infeasible=allow_infeasible)


def check_feasible(airframe: Airframe, *, allow_infeasible: bool = False) -> Airframe:
    """The airframe, refused (AirframeError, one line naming the rotors) when it cannot hover or
    hold its yaw (:mod:`mjrotor.model.feasibility`); with ``allow_infeasible`` the airframe with
    the reasons in ``infeasible``."""
    names = [r.name for r in airframe.rotors]
    omega_min = np.array([r.propulsion.omega_min for r in airframe.rotors], dtype=float)
    problems = check_hover(airframe, names, omega_min).problems
    if not problems:
        return replace(airframe, infeasible=()) if airframe.infeasible else airframe
    if not allow_infeasible:
        raise AirframeError(refusal(problems), source=airframe.source)
    return replace(airframe, infeasible=problems)




# ---------------------------------------------------------------------------------------------
# building the runtime objects from the validated spec


def build_airframe(spec: AirframeSpec, data: Any, *, source: str, default_name: str | None) -> Airframe:
    """The Airframe of a validated spec; FieldProblem for what needs more than one field's
    value (propulsion inheritance, rotor names, rotor separation)."""
    base = _propulsion(spec.propulsion, None, "propulsion")
    bottom = _propulsion(spec.propulsion_bottom, base, "propulsion_bottom") if spec.propulsion_bottom else base
    if spec.rotors is not None:
        rotors = _explicit_rotors(spec.rotors, base, bottom)
    else:
        rotors = _layout_rotors(spec, base, bottom)
    _check_separation(rotors, explicit=spec.rotors is not None)
    _check_motors(rotors, spec.simulation.timestep)
    _check_sensor_rates(spec)
    coax = _coax(spec)
    if coax is not None:
        rotors = [_in_wake(r, coax) if r.level == "bottom" else r for r in rotors]
    return Airframe(
        name=spec.name or default_name or "airframe",
        mass=spec.mass,
        inertia=np.array(spec.inertia, dtype=float),
        rotors=tuple(rotors),
        simulation=_simulation(spec.simulation),
        landing_gear=spec.landing_gear,
        drag=BodyDrag(
            np.array(spec.drag.linear, dtype=float),
            np.array(spec.drag.angular, dtype=float),
            np.array([spec.drag.c_Dx, spec.drag.c_Dy, spec.drag.c_Dz], dtype=float),
        ),
        layout=spec.layout_name,
        arm_length=spec.arm_length if spec.rotors is None else None,
        description=spec.description,
        source=source,
        spec=copy.deepcopy(dict(data)),
        coax=coax,
        power=_power(spec.power),
        battery=_battery(spec.battery),
        sensors=spec.sensors,
        camera=spec.camera,
    )


def _propulsion(section: PropulsionSpec, base: Propulsion | None, path: str) -> Propulsion:
    """A propulsion section over the one it inherits from (``base``); only the fields it gives
    replace the base's, a named propeller giving b and d."""
    values: dict[str, Any] = {}
    if base is not None:
        values = {k: getattr(base, k) for k in INHERITED_PROPULSION}
        values["propeller"] = base.propeller
    if section.propeller is not None:
        prop = get_propeller(section.propeller)
        values.update(b=prop.b, d=prop.d, propeller=prop.name)
    for name in INHERITED_PROPULSION:
        if base is None or section.given(name):
            value = getattr(section, name)
            if value is not None or name not in REQUIRED_PROPULSION:
                values[name] = value
    for name in REQUIRED_PROPULSION:
        if values.get(name) is None:
            hint = " (or name a 'propeller')" if name != "omega_max" else ""
            raise FieldProblem(f"missing; expected a number{hint}", f"{path}.{name}")
    if values["omega_min"] >= values["omega_max"]:
        raise FieldProblem(
            f"idle speed {values['omega_min']:g} rad/s must be below omega_max {values['omega_max']:g} rad/s",
            f"{path}.omega_min",
        )
    return Propulsion(**values)


MOTOR_STEPS_PER_TAU = 2.0  # the timestep must be at most tau / 2 (explicit integration is unstable beyond 2 tau)


def sensor_rate_problem(rate: float, timestep: float) -> str | None:
    """Why a sensor's ``rate`` cannot sample on a ``timestep`` grid (None when it can: its period
    is a whole number of physics steps)."""
    steps = 1.0 / (rate * timestep)
    if steps < 1.0 - 1e-9:
        return f"{rate:g} Hz is faster than the physics step ({1.0 / timestep:g} Hz)"
    if abs(steps - round(steps)) > 1e-6 * steps:
        return f"{rate:g} Hz is not a whole number of {timestep:g} s physics steps per sample ({steps:.6g})"
    return None


def _check_sensor_rates(spec: AirframeSpec) -> None:
    dt = spec.simulation.timestep
    sections = [(f"sensors.{k}", getattr(spec.sensors, k)) for k in SENSOR_KINDS] if spec.sensors else []
    sections.append(("camera", spec.camera))
    for path, section in sections:
        if section is not None:
            why = sensor_rate_problem(section.rate, dt)
            if why is not None:
                raise FieldProblem(why, f"{path}.rate")


def check_timestep_for_motors(rotors: Sequence[Rotor], timestep: float) -> str | None:
    """Why ``timestep`` is too coarse for the fastest motor time constant, or None."""
    taus = [t for r in rotors for t in (r.propulsion.tau_up, r.propulsion.tau_down) if t > 0]
    if taus and timestep > min(taus) / MOTOR_STEPS_PER_TAU:
        return (
            f"timestep {timestep:g} s is too coarse for the motor time constant {min(taus):g} s: the motor lag needs "
            f"timestep <= tau / {MOTOR_STEPS_PER_TAU:g} = {min(taus) / MOTOR_STEPS_PER_TAU:g} s (its explicit "
            "integration is unstable beyond 2 tau and inaccurate well before)"
        )
    return None


def _check_motors(rotors: list[Rotor], timestep: float) -> None:
    models = {r.propulsion.motor_model for r in rotors}
    if len(models) > 1:
        raise FieldProblem(f"every rotor must use one motor_model, got {sorted(models)}", "propulsion.motor_model")
    if len({r.propulsion.lagged for r in rotors}) > 1:
        raise FieldProblem(
            "either every rotor's motor lags (a time constant > 0) or none does", "propulsion.motor_time_constant"
        )
    why = check_timestep_for_motors(rotors, timestep)
    if why is not None:
        raise FieldProblem(why, "simulation.timestep")


def _in_wake(rotor: Rotor, coax: CoaxModel) -> Rotor:
    """The bottom rotor of a coaxial pair with the wake penalty on its b and d (mjrotor.propulsion.coax)."""
    p = rotor.propulsion
    b0, d0 = p.free_air
    prop = replace(p, b=b0 * coax.thrust_factor, d=d0 * coax.torque_factor, b_isolated=b0, d_isolated=d0)
    return replace(rotor, propulsion=prop)


def _coax(spec: AirframeSpec) -> CoaxModel | None:
    if not spec.has_bottom_rotors:
        return None
    section = spec.coax
    if section is None:
        return COAX_MODELS[ABSENT_COAX_MODEL]
    base = COAX_MODELS[section.model or DEFAULT_COAX_MODEL]
    kt, kq = section.thrust_factor, section.torque_factor
    if kt is None and kq is None:
        return base
    return CoaxModel(
        "custom" if section.model is None else f"{section.model} (custom factors)",
        base.thrust_factor if kt is None else kt,
        base.torque_factor if kq is None else kq,
        "given in the airframe's coax section",
    )


def _power(section: PowerSection | None) -> PowerTrain | None:
    if section is None:
        return None
    return PowerTrain(section.motor_efficiency, section.esc_efficiency, section.avionics_power)


def _battery(section: BatterySection | None) -> Battery | None:
    if section is None:
        return None
    return Battery(
        cells=section.cells,
        capacity=section.capacity_mah * 3.6,
        usable_fraction=section.usable_fraction,
        cell_resistance=section.cell_resistance,
        cutoff_cell_voltage=section.cutoff_cell_voltage,
        nominal_cell_voltage=section.nominal_cell_voltage,
        peukert_exponent=section.peukert_exponent,
        peukert_reference_current=section.peukert_reference_current,
        ocv_soc=tuple(p[0] for p in section.ocv),
        ocv_cell=tuple(p[1] for p in section.ocv),
    )


def _simulation(section: SimulationSection) -> SimSettings:
    return SimSettings(timestep=section.timestep, integrator=section.integrator, ground=section.ground)


def _layout_rotors(spec: AirframeSpec, prop: Propulsion, bottom_prop: Propulsion) -> list[Rotor]:
    layout = spec.layout_name
    assert layout is not None and spec.arm_length is not None  # the schema requires them together
    arm, z0, spacing = spec.arm_length, spec.rotor_z, spec.coax_spacing or 0.0
    rotors = []
    up = np.array([0.0, 0.0, 1.0])
    for lr in LAYOUTS[layout]:
        z = z0 + {"top": 0.5 * spacing, "bottom": -0.5 * spacing}.get(lr.level, 0.0)
        c, s = lr.unit_xy()
        rprop = bottom_prop if lr.level == "bottom" else prop
        rotors.append(Rotor(lr.name, np.array([arm * c, arm * s, z]), up, SPINS[lr.spin], rprop, lr.level))
    return rotors


def _explicit_rotors(items: list[RotorSpec], prop: Propulsion, bottom_prop: Propulsion) -> list[Rotor]:
    rotors = []
    owner: dict[str, int] = {}
    for i, r in enumerate(items):
        name = r.name or f"rotor{i + 1}"
        if name in owner:
            j = owner[name]
            where = f"rotors[{i}].name" if r.name is not None else f"rotors[{i}]"
            raise FieldProblem(
                f"repeated rotor name {name!r} (rotors[{j}] has it{'' if items[j].name else ' by default'}); "
                "rotor names must differ",
                where,
            )
        owner[name] = i
        if r.position is not None:
            pos = np.array(r.position, dtype=float)
        else:
            assert r.angle_deg is not None and r.arm is not None  # RotorSpec requires them without a position
            c, s = cos_sin_deg(r.angle_deg)
            pos = np.array([r.arm * c, r.arm * s, r.z])
        base = bottom_prop if r.level == "bottom" else prop
        rprop = _propulsion(r.propulsion, base, f"rotors[{i}].propulsion") if r.propulsion is not None else base
        rotors.append(Rotor(name, pos, _rotor_axis(r, pos, i), SPINS[r.spin], rprop, r.level))
    return rotors


def _rotor_axis(r: RotorSpec, pos: np.ndarray, i: int) -> np.ndarray:
    if r.axis is not None:
        axis = np.array(r.axis, dtype=float)
        return axis / float(np.linalg.norm(axis))
    if r.tilt_deg == 0.0:
        return np.array([0.0, 0.0, 1.0])
    radial = np.array([pos[0], pos[1], 0.0])
    rn = float(np.linalg.norm(radial))
    if rn < 1e-9:
        raise FieldProblem("a rotor at the centre has no arm to tilt about; give 'axis'", f"rotors[{i}].tilt_deg")
    u = radial / rn
    t = math.radians(r.tilt_deg)
    # Rodrigues: rotate e3 about the arm direction u by t -> cos t e3 + sin t (u x e3)
    return np.array([math.sin(t) * u[1], -math.sin(t) * u[0], math.cos(t)])


def _check_separation(rotors: list[Rotor], *, explicit: bool) -> None:
    """No two rotors closer than MIN_ROTOR_SEPARATION_M: a spatial hash of cells that size, each
    rotor compared with those in its 27 neighbouring cells only (linear in the number of rotors)."""
    cell = MIN_ROTOR_SEPARATION_M
    grid: dict[tuple[int, int, int], list[int]] = {}
    for i, rotor in enumerate(rotors):
        key = tuple(int(math.floor(c / cell)) for c in rotor.position)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for j in grid.get((key[0] + dx, key[1] + dy, key[2] + dz), ()):
                        if np.linalg.norm(rotor.position - rotors[j].position) < cell:
                            raise FieldProblem(
                                f"rotors {j + 1} ({rotors[j].name}) and {i + 1} ({rotor.name}) are at the same place "
                                f"{fmt(rotor.position)}",
                                f"rotors[{i}].position" if explicit else "layout",
                            )
        grid.setdefault(key, []).append(i)  # type: ignore[arg-type]
