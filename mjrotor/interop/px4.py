"""PX4's control-allocation geometry to and from mjrotor airframes.

PX4 (v1.13 and later) describes a multicopter with the parameters ``CA_AIRFRAME`` (0 = multirotor),
``CA_ROTOR_COUNT`` and, for rotor ``i`` = 0 … N−1 (PX4's motor i+1, mjrotor's rotor i+1):

* ``CA_ROTORi_PX/PY/PZ`` — position relative to the centre of gravity, m, body frame **FRD**
  (x forward, y right, z down);
* ``CA_ROTORi_AX/AY/AZ`` — thrust axis, FRD, normalised by PX4 (``0, 0, -1`` points up);
* ``CA_ROTORi_CT`` — thrust = CT·u², u the normalised motor command in [0, 1];
* ``CA_ROTORi_KM`` — moment ratio, drag torque = KM·thrust; "positive for a rotor with CCW rotation,
  negative for CW" (PX4's parameter documentation, control_allocator/module.yaml).

PX4's effectiveness column (``ActuatorEffectivenessRotors::computeEffectivenessMatrix``), rows
[Mx My Mz Fx Fy Fz] in FRD, with â the normalised axis::

    moment = CT (p × â) − CT·KM·â        thrust = CT·â

mjrotor's Γ_B column (eqs. 13–16), rows [Fx Fy Fz Tφ Tθ Tψ] in FLU, per ω²::

    force = b a                          torque = b (r × a) + P d a

The frames differ by S = diag(1, −1, −1), a rotation by π about x (det S = +1, so
S(p × â) = (S p) × (S â)): r = S p, a = S â. With PX4's u = ω/ω_max, CT·u² = b ω² gives
**b = CT/ω_max²**, and S·moment/ω_max² = b (r × a) − b·KM·a equals mjrotor's torque when
P d = −KM b, that is **d = |KM|·b and P = −sign(KM)**: KM > 0 → P = −1 → CCW seen from above,
KM < 0 → P = +1 → CW, the same spin PX4's documentation gives. The rows map as
Fx = Fx, Fy = −Fy, Fz = −Fz, Tφ = Mx, Tθ = −My, Tψ = −Mz.

So ``Γ_B · diag(ω_max²)`` of an imported airframe is PX4's own effectiveness matrix with its rows
re-expressed in FLU (tests/test_interop_px4.py checks this on hand-derived matrices and on a real
PX4 log). PX4 keeps its parameters as 32-bit floats; the files written here carry full doubles so
that mjrotor → PX4 → mjrotor gives Γ_B back to rounding.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..model.airframe import Airframe, find_airframe_file, parse_airframe, parse_airframe_text
from ..model.layouts import COAXIAL, LAYOUTS
from ..util.errors import AirframeError, InputError
from ..util.yamlio import LineMap, SpecError, load_yaml
from . import yamltext as yt
from .parameter_files import (
    ParameterSet,
    display_path,
    parameters_from_mapping,
    px4_startup_file,
    qgc_parameter_file,
    read_parameters,
)

MULTIROTOR = 0
MAX_ROTORS = 12  # ActuatorEffectivenessRotors::NUM_ROTORS_MAX
ROTOR_FIELDS = ("PX", "PY", "PZ", "AX", "AY", "AZ", "CT", "KM")
CA_AIRFRAME_NAMES = {
    0: "multirotor", 1: "fixed-wing", 2: "standard VTOL", 3: "tiltrotor VTOL", 4: "tailsitter VTOL",
    5: "rover (Ackermann)", 6: "rover (differential)", 7: "motors (6DOF)", 8: "multirotor with tilt", 9: "custom",
}  # fmt: skip
FRD_TO_FLU = np.array([1.0, -1.0, -1.0])  # the diagonal of S; S is its own inverse
ROTOR_PARAM = re.compile(r"CA_ROTOR(\d+)_([A-Z]+)\Z")
SAME_PLACE_M = 1e-6  # rotors whose xy differ by less are a coaxial pair
# what PX4's parameters do not hold, and the one-line unit each takes
NOT_IN_PX4 = {"mass": "kg", "inertia": "kg m^2", "omega_max": "rad/s"}
# geometry and propeller keys of a base airframe that the PX4 geometry replaces
REPLACED_BY_PX4 = ("layout", "arm_length", "coax_spacing", "rotor_z", "rotors", "propulsion_bottom", "coax")
COPIED_FROM_BASE = ("power", "battery", "simulation", "drag")
# PX4 airframe-file @type for mjrotor's named layouts (metadata for PX4's airframe reference only)
PX4_AIRFRAME_TYPES = {
    "quad_x": "Quadrotor x", "quad_plus": "Quadrotor +", "hex_x": "Hexarotor x", "hex_plus": "Hexarotor +",
    "octa_x": "Octorotor x", "octa_plus": "Octorotor +", "hex_cox": "Hexarotor Coaxial",
    "octa_cox": "Octorotor Coaxial",
}  # fmt: skip


@dataclass(frozen=True)
class Px4Rotor:
    """One rotor as PX4's parameters give it (FRD, PX4's CT and KM)."""

    index: int  # i of CA_ROTORi; PX4 motor i + 1
    position: np.ndarray  # (3,) m, FRD
    axis: np.ndarray  # (3,) FRD, as given (PX4 normalises it)
    ct: float  # thrust at full command u = 1, N (thrust = CT u^2)
    km: float  # drag torque / thrust, m; > 0 CCW, < 0 CW

    @property
    def spin(self) -> int:
        """mjrotor's P_i: +1 CW seen from above (KM < 0), -1 CCW (KM > 0)."""
        return 1 if self.km < 0 else -1

    @property
    def position_flu(self) -> np.ndarray:
        return self.position * FRD_TO_FLU

    @property
    def axis_flu(self) -> np.ndarray:
        return self.axis * FRD_TO_FLU / float(np.linalg.norm(self.axis))

    @property
    def is_flat(self) -> bool:
        return self.axis[0] == 0.0 and self.axis[1] == 0.0 and self.axis[2] < 0.0


# ---------------------------------------------------------------------------------------------
# PX4 parameters -> rotors


def px4_rotors(params: ParameterSet) -> tuple[list[Px4Rotor], list[int]]:
    """The rotors that CA_ROTOR_COUNT asks for, validated; and the indices of rotor parameter sets
    beyond the count (PX4 ignores them, as this does)."""
    if not any(name.startswith("CA_") for name in params.values):
        what = "a ULog without them was logged by a PX4 older than v1.13 (mixer files), or not by PX4"
        if params.kind != "ULog initial parameters":
            what = "expected PX4 v1.13+ control-allocation parameters"
        raise params.error(None, f"no CA_ parameters (CA_AIRFRAME, CA_ROTOR_COUNT, CA_ROTORn_*): {what}")
    airframe = _whole(params, "CA_AIRFRAME")
    if airframe != MULTIROTOR:
        kind = CA_AIRFRAME_NAMES.get(airframe, "not a value PX4 documents")
        raise params.error(
            "CA_AIRFRAME", f"is {airframe} ({kind}); only multicopters can be imported (CA_AIRFRAME 0, multirotor)"
        )
    count = _whole(params, "CA_ROTOR_COUNT")
    if not 1 <= count <= MAX_ROTORS:
        raise params.error("CA_ROTOR_COUNT", f"is {count}; expected 1 to {MAX_ROTORS} rotors")
    given: dict[int, set[str]] = {}
    for name in params.values:
        m = ROTOR_PARAM.match(name)
        if m:
            given.setdefault(int(m.group(1)), set()).add(m.group(2))
    for i in range(count):
        if i in given:
            continue
        if not any(j in given for j in range(i, count)):
            described = f"only rotors 0-{i - 1} ({i} rotors)" if i else "no rotor at all"
            raise params.error(
                "CA_ROTOR_COUNT",
                f"is {count} but the parameters describe {described}: "
                + (f"no CA_ROTOR{i}_*" if i == count - 1 else f"no CA_ROTOR{i}_* to CA_ROTOR{count - 1}_*"),
            )
        raise params.error(
            None,
            f"rotor {i} (PX4 motor {i + 1}) is missing: no CA_ROTOR{i}_* parameters, though CA_ROTOR_COUNT is {count}",
        )
    rotors = [_rotor(params, i, given[i]) for i in range(count)]
    ignored = sorted(i for i in given if i >= count)
    return rotors, ignored


def _whole(params: ParameterSet, name: str) -> int:
    if name not in params.values:
        raise params.error(name, "missing; a PX4 multicopter's parameters have it")
    value = params.values[name]
    if float(value) != int(value):
        raise params.error(name, f"expected a whole number, got {value!r}")
    return int(value)


def _rotor(params: ParameterSet, i: int, fields: set[str]) -> Px4Rotor:
    missing = [f"CA_ROTOR{i}_{f}" for f in ROTOR_FIELDS if f not in fields]
    if missing:
        raise params.error(
            None,
            f"rotor {i} (PX4 motor {i + 1}): missing {', '.join(missing)} (each rotor needs {'/'.join(ROTOR_FIELDS)})",
        )
    v = {f: float(params.values[f"CA_ROTOR{i}_{f}"]) for f in ROTOR_FIELDS}
    axis = np.array([v["AX"], v["AY"], v["AZ"]])
    norm = float(np.linalg.norm(axis))
    if norm < np.finfo(np.float32).eps:  # PX4 skips such a rotor (FLT_EPSILON)
        raise params.error(f"CA_ROTOR{i}_AX", "the thrust axis (AX, AY, AZ) is zero; expected a direction")
    if axis[2] / norm >= 0.0:
        raise params.error(
            f"CA_ROTOR{i}_AZ",
            f"the thrust axis ({v['AX']:g}, {v['AY']:g}, {v['AZ']:g}) does not point up; up is -z in PX4's FRD "
            "frame (AZ < 0), and mjrotor's rotors lift",
        )
    if not v["CT"] > 0.0:
        raise params.error(f"CA_ROTOR{i}_CT", f"is {v['CT']:g}; expected a thrust coefficient > 0 (N at full command)")
    if v["KM"] == 0.0:
        raise params.error(
            f"CA_ROTOR{i}_KM",
            "is 0: the spin is read from the sign of KM (> 0 CCW, < 0 CW) and d = |KM| b;"
            " give the rotor's moment ratio",
        )
    return Px4Rotor(i, np.array([v["PX"], v["PY"], v["PZ"]]), axis, v["CT"], v["KM"])


# ---------------------------------------------------------------------------------------------
# PX4 parameters -> airframe


@dataclass(frozen=True)
class OptionNames:
    """How a caller names what PX4 lacks, for messages: the API's keywords or the CLI's flags."""

    mass: str = "mass="
    inertia: str = "inertia="
    omega_max: str = "omega_max="
    base: str = "base="

    def of(self, key: str) -> str:
        return getattr(self, key)


CLI_OPTION_NAMES = OptionNames("--mass", "--inertia", "--omega-max", "--with")


@dataclass
class _Origin:
    """Where a value came from: its label for comments and messages, and YAML lines when from a file."""

    label: str
    lines: LineMap = field(default_factory=dict)
    source: str | None = None  # a file, for AirframeError
    text: str = ""  # for comments: "from --mass" / "from base.yaml"


@dataclass
class _Base:
    data: dict[str, Any]
    lines: LineMap
    source: str


def _read_base(base: str | os.PathLike | Airframe) -> _Base:
    if isinstance(base, Airframe):
        return _Base(dict(base.spec), {}, base.source)
    path = find_airframe_file(base)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise AirframeError("not a text (UTF-8) YAML file", source=source) from None
    except OSError as exc:
        raise AirframeError(f"cannot read: {exc.strerror}", source=source) from None
    try:
        data, lines = load_yaml(text)
    except SpecError as exc:
        raise AirframeError(exc.message, source=source, line=exc.line, path=exc.path) from None
    if not isinstance(data, dict):
        raise AirframeError("expected a mapping of airframe fields (mass, inertia, propulsion, ...)", source=source)
    return _Base(data, lines, source)


@dataclass
class Px4Import:
    """A PX4 geometry with what PX4 lacks filled in: the airframe mapping and each value's origin."""

    params: ParameterSet
    rotors: list[Px4Rotor]
    ignored: list[int]
    data: dict[str, Any]
    origins: dict[str, _Origin]
    layout: tuple[str, float] | None  # named mjrotor layout the geometry matches, with its arm length
    base_ignored: list[str]


def prepare_import(
    source: str | os.PathLike | Mapping[str, Any] | ParameterSet,
    *,
    omega_max: float | None = None,
    mass: float | None = None,
    inertia: Sequence[float] | Sequence[Sequence[float]] | None = None,
    base: str | os.PathLike | Airframe | None = None,
    name: str | None = None,
    names: OptionNames = OptionNames(),
) -> Px4Import:
    """Read and check the PX4 parameters and merge in what they lack (options first, then ``base``)."""
    params = _parameter_set(source)
    rotors, ignored = px4_rotors(params)
    base_spec = _read_base(base) if base is not None else None
    given = {"mass": mass, "inertia": inertia, "omega_max": omega_max}
    values: dict[str, Any] = {}
    origins: dict[str, _Origin] = {}
    for key, value in given.items():
        if value is not None:
            values[key] = value.tolist() if isinstance(value, np.ndarray) else value
            origins[key] = _Origin(names.of(key), text=f"from {names.of(key)}")
            continue
        if base_spec is None:
            continue
        raw, path = _base_value(base_spec.data, key)
        if raw is not None:
            values[key] = raw
            origins[key] = _Origin(path, base_spec.lines, base_spec.source, f"from {Path(base_spec.source).name}")
    missing = [k for k in NOT_IN_PX4 if k not in values]
    if missing:
        options = ", ".join(names.of(k) for k in missing)
        raise params.error(
            None,
            f"PX4's parameters do not hold {', '.join(missing)}; give {options}, or {names.base} an airframe YAML "
            "that has them",
        )
    origins["propulsion.omega_max"] = origins["omega_max"]
    w = values["omega_max"]
    if isinstance(w, bool) or not isinstance(w, (int, float)) or not np.isfinite(w) or w <= 0:
        raise _origin_error(origins["omega_max"], "propulsion.omega_max", f"expected a speed > 0 in rad/s, got {w!r}")
    omega = float(w)
    data: dict[str, Any] = {
        "name": name or (base_spec.data.get("name") if base_spec else None) or _stem(params.source),
        "description": f"imported from PX4 parameters ({params.kind}) of {Path(params.source).name}",
        "source": params.source,
        "mass": values["mass"],
        "inertia": values["inertia"],
    }
    layout = _match_layout(rotors)
    propulsion, per_rotor = _propulsion(rotors, omega, base_spec)
    data["propulsion"] = propulsion
    data["rotors"] = _rotor_entries(rotors, layout, per_rotor)
    if any(r.get("level") == "bottom" for r in data["rotors"]):
        data["coax"] = {"model": "none"}
    base_ignored: list[str] = []
    if base_spec is not None:
        for key in COPIED_FROM_BASE:
            if key in base_spec.data:
                data[key] = base_spec.data[key]
                origins[key] = _Origin(key, base_spec.lines, base_spec.source, f"from {Path(base_spec.source).name}")
        base_ignored = [k for k in REPLACED_BY_PX4 if k in base_spec.data]
        base_ignored += [
            f"propulsion.{k}" for k in ("propeller", "b", "d") if k in _mapping(base_spec.data, "propulsion")
        ]
        for key in ("motor_time_constant", "rotor_inertia"):
            if key in propulsion:
                origins[f"propulsion.{key}"] = _Origin(
                    f"propulsion.{key}", base_spec.lines, base_spec.source, f"from {Path(base_spec.source).name}"
                )
    imp = Px4Import(params, rotors, ignored, data, origins, layout, base_ignored)
    _validate(imp)
    return imp


def _parameter_set(source: str | os.PathLike | Mapping[str, Any] | ParameterSet) -> ParameterSet:
    if isinstance(source, ParameterSet):
        return source
    if isinstance(source, Mapping):
        return parameters_from_mapping(source)
    if isinstance(source, (str, os.PathLike)):
        return read_parameters(source)
    raise InputError(f"expected a PX4 parameter file, a ULog or a mapping of parameters, got {type(source).__name__}")


def _stem(source: str) -> str:
    stem = Path(source).stem if source != "<dict>" else "px4_import"
    return re.sub(r"[^A-Za-z0-9_.-]", "_", stem) or "px4_import"


def _mapping(data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = data.get(key)
    return value if isinstance(value, Mapping) else {}


def _base_value(data: Mapping[str, Any], key: str) -> tuple[Any, str]:
    if key == "omega_max":
        return _mapping(data, "propulsion").get("omega_max"), "propulsion.omega_max"
    return data.get(key), key


def _origin_error(origin: _Origin, path: str, message: str) -> Exception:
    if origin.source is not None:
        return AirframeError(message, source=origin.source, line=origin.lines.get(path), path=path)
    return InputError(f"{origin.label}: {message}")


def _propulsion(
    rotors: list[Px4Rotor], omega_max: float, base: _Base | None
) -> tuple[dict[str, Any], list[dict[str, float] | None]]:
    """Top-level propulsion from rotor 0 (b = CT/omega_max^2, d = |KM| b), and each rotor's own b, d
    where they differ from it."""
    bd = [(r.ct / omega_max**2, abs(r.km) * (r.ct / omega_max**2)) for r in rotors]
    propulsion: dict[str, Any] = {"b": bd[0][0], "d": bd[0][1], "omega_max": omega_max}
    if base is not None:
        for key in ("motor_time_constant", "rotor_inertia"):
            value = _mapping(base.data, "propulsion").get(key)
            if value is not None:
                propulsion[key] = value
    per_rotor: list[dict[str, float] | None] = [None if x == bd[0] else {"b": x[0], "d": x[1]} for x in bd]
    return propulsion, per_rotor


def _match_layout(rotors: list[Px4Rotor]) -> tuple[str, float] | None:
    """The named mjrotor layout (motor order, azimuths, spins, coaxial levels) that the PX4 geometry is,
    and its arm length; None if it is none of them (to 1e-6 of the arm)."""
    pos = np.array([r.position_flu for r in rotors])
    spins = [r.spin for r in rotors]
    if not all(r.is_flat for r in rotors):
        return None
    radius = np.hypot(pos[:, 0], pos[:, 1])
    arm = float(radius.mean())
    if arm <= 0:
        return None
    tol = 1e-6 * arm
    for name, lrotors in LAYOUTS.items():
        if len(lrotors) != len(rotors) or [1 if lr.spin == "cw" else -1 for lr in lrotors] != spins:
            continue
        unit = np.array([lr.unit_xy() for lr in lrotors])
        if np.max(np.abs(pos[:, :2] - arm * unit)) > tol:
            continue
        z = pos[:, 2]
        if name in COAXIAL:
            tops = [k for k, lr in enumerate(lrotors) if lr.level == "top"]
            pairs = [
                (k, j)
                for k in tops
                for j, lr in enumerate(lrotors)
                if lr.level == "bottom" and np.allclose(unit[k], unit[j])
            ]
            if not all(z[k] > z[j] for k, j in pairs):
                continue
        elif np.ptp(z) > tol:
            continue
        return name, arm
    return None


def _levels(rotors: list[Px4Rotor], layout: tuple[str, float] | None) -> list[str]:
    if layout is not None:
        return [lr.level for lr in LAYOUTS[layout[0]]]
    pos = np.array([r.position_flu for r in rotors])
    levels = ["mid"] * len(rotors)
    for i in range(len(rotors)):
        for j in range(len(rotors)):
            if i != j and np.linalg.norm(pos[i, :2] - pos[j, :2]) < SAME_PLACE_M and pos[i, 2] != pos[j, 2]:
                levels[i] = "top" if pos[i, 2] > pos[j, 2] else "bottom"
    return levels


def _rotor_entries(
    rotors: list[Px4Rotor], layout: tuple[str, float] | None, per_rotor: list[dict[str, float] | None]
) -> list[dict[str, Any]]:
    levels = _levels(rotors, layout)
    names = [lr.name for lr in LAYOUTS[layout[0]]] if layout else [f"motor{r.index + 1}" for r in rotors]
    entries = []
    for r, level, rname, prop in zip(rotors, levels, names, per_rotor, strict=True):
        entry: dict[str, Any] = {
            "name": rname,
            "position": r.position_flu.tolist(),
            "spin": "cw" if r.spin > 0 else "ccw",
        }
        if not r.is_flat:
            entry["axis"] = r.axis_flu.tolist()
        if level != "mid":
            entry["level"] = level
        if prop is not None:
            entry["propulsion"] = prop
        entries.append(entry)
    return entries


def _validate(imp: Px4Import) -> None:
    """Build the airframe once; a bad value is reported against the file or option it came from."""
    try:
        parse_airframe(imp.data, source=imp.params.source, allow_infeasible=True)  # the fields; flying checks the hover
    except AirframeError as exc:
        path = exc.path or ""
        top = path.split(".")[0].split("[")[0]
        origin = imp.origins.get(path) or imp.origins.get(top)
        if origin is not None:
            raise _origin_error(origin, path, exc.detail) from None
        raise imp.params.error(None, f"{path + ': ' if path else ''}{exc.detail}") from None


# ---------------------------------------------------------------------------------------------
# the YAML an import writes


def airframe_yaml(imp: Px4Import) -> str:
    """The imported airframe as commented YAML: a normal airframe that ``load_airframe`` reads."""
    d = imp.data
    prop = d["propulsion"]
    r0 = imp.rotors[0]
    out = yt.comment_block(_header(imp))
    out.append(yt.line(f"name: {yt.flow(d['name'])}"))
    out.append(f"description: {yt.flow(d['description'])}")
    out.append(f"source: {yt.flow(d['source'])}")
    out.append(yt.line(f"mass: {yt.flow(d['mass'])}", f"kg, {imp.origins['mass'].text}"))
    out.append(
        yt.line(f"inertia: {yt.flow(d['inertia'])}", f"kg m^2 about the COG, FLU, {imp.origins['inertia'].text}")
    )
    out.append("propulsion:                                 # per rotor (rotor 1's; others differ where they say)")
    out.append(
        yt.line(
            f"  b: {yt.flow(prop['b'])}",
            f"N s^2 = CA_ROTOR0_CT / omega_max^2 = {r0.ct:.7g} / {prop['omega_max']:.7g}^2",
        )
    )
    out.append(yt.line(f"  d: {yt.flow(prop['d'])}", f"N m s^2 = |CA_ROTOR0_KM| b = {abs(r0.km):.7g} b"))
    out.append(
        yt.line(f"  omega_max: {yt.flow(prop['omega_max'])}", f"rad/s (u = 1 in PX4), {imp.origins['omega_max'].text}")
    )
    for key, unit in (("motor_time_constant", "s"), ("rotor_inertia", "kg m^2")):
        if key in prop:
            out.append(yt.line(f"  {key}: {yt.flow(prop[key])}", f"{unit}, {imp.origins[f'propulsion.{key}'].text}"))
    out.append("rotors:                                     # PX4 motor n = CA_ROTOR(n-1); FLU = (PX, -PY, -PZ)")
    for r, entry in zip(imp.rotors, d["rotors"], strict=True):
        where = f"CA_ROTOR{r.index}: P {_g(r.position)}"
        if not r.is_flat:
            where += f", A {_g(r.axis)}"
        where += f", CT {r.ct:.7g}, KM {r.km:+.7g} ({entry['spin']})"
        out.append(yt.line(f"  - {yt.flow(entry)}", where))
    if "coax" in d:
        out.append(yt.line("coax: {model: none}", "PX4's CT of each rotor is its thrust; no further wake penalty"))
    for key in COPIED_FROM_BASE:
        if key in d:
            out.append(f"# {key}: {imp.origins[key].text}")
            out.extend(yt.block(key, d[key]))
    return "\n".join(out) + "\n"


def _g(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.7g}" for x in v) + ")"


def _header(imp: Px4Import) -> list[str]:
    p = imp.params
    n = len(imp.rotors)
    src = f"{display_path(p.source)} ({p.kind}"
    if p.info.get("ver_sw"):
        src += f"; {p.info.get('sys_name', 'PX4')} {p.info['ver_sw'][:12]}"
    if p.info.get("ver_hw"):
        src += f" on {p.info['ver_hw']}"
    if "SYS_AUTOSTART" in p.values:
        src += f"; SYS_AUTOSTART {p.values['SYS_AUTOSTART']}"
    src += ")"
    lines = [
        f"{imp.data['name']}: PX4 multicopter with {n} rotors, imported by `mjrotor import px4`"
        f" (mjrotor {__version__}).",
        f"PX4 parameters: {src}.",
        "From PX4: CA_AIRFRAME 0, CA_ROTOR_COUNT and each rotor's CA_ROTORn_PX/PY/PZ, AX/AY/AZ, CT, KM.",
        "Conventions (mjrotor/interop/px4.py): PX4's body frame FRD -> mjrotor's FLU negates y and z of positions",
        "  and axes; spin from the sign of KM (> 0 CCW, < 0 CW, seen from above); with PX4's command u = omega /",
        "  omega_max, thrust CT u^2 = b omega^2 gives b = CT / omega_max^2, drag torque |KM| CT u^2 = d omega^2",
        "  gives d = |KM| b.",
        "Not in PX4's parameters: " + "; ".join(f"{k} {imp.origins[k].text}" for k in NOT_IN_PX4) + ".",
    ]
    if imp.ignored:
        lines.append(
            f"Ignored, as PX4 ignores them: CA_ROTOR{imp.ignored[0]}..{imp.ignored[-1]}_* (CA_ROTOR_COUNT is {n})."
        )
    if imp.base_ignored:
        lines.append(f"Not taken from the base airframe (PX4 gives them): {', '.join(imp.base_ignored)}.")
    if imp.layout is not None:
        lines.append(
            f"The geometry is mjrotor's layout {imp.layout[0]} with arm_length {imp.layout[1]:.7g} m "
            "(motor order and spins as PX4's)."
        )
    return lines


def px4_airframe_yaml(source: str | os.PathLike | Mapping[str, Any], **options: Any) -> str:
    """The commented airframe YAML for a PX4 parameter file, ULog or mapping (see :func:`from_px4`)."""
    return airframe_yaml(prepare_import(source, **options))


def from_px4(
    source: str | os.PathLike | Mapping[str, Any],
    *,
    omega_max: float | None = None,
    mass: float | None = None,
    inertia: Sequence[float] | Sequence[Sequence[float]] | None = None,
    base: str | os.PathLike | Airframe | None = None,
    name: str | None = None,
    allow_infeasible: bool = False,
) -> Airframe:
    """An mjrotor Airframe from PX4's control-allocation parameters (``allow_infeasible``: see
    :func:`mjrotor.model.airframe.load_airframe`).

    ``source`` is a QGroundControl ``.params`` file, a ULog (its initial parameters; needs the
    ``[px4]`` extra, pyulog) or a mapping ``{"CA_ROTOR0_PX": 0.15, ...}``. Only multicopters
    (``CA_AIRFRAME`` 0). PX4's parameters hold the geometry, b and d but not ``mass`` (kg),
    ``inertia`` ([Ixx, Iyy, Izz] or 3x3, kg m^2) nor ``omega_max`` (rad/s, the speed at PX4's full
    command): give them, or ``base``, an airframe YAML (or Airframe) to take them — and its
    motor_time_constant, rotor_inertia, power, battery, simulation, drag — from. Options win over
    ``base``. The conventions are in this module's docstring. The result is the airframe that the
    YAML of :func:`px4_airframe_yaml` describes.
    """
    imp = prepare_import(source, omega_max=omega_max, mass=mass, inertia=inertia, base=base, name=name)
    return parse_airframe_text(airframe_yaml(imp), source=imp.params.source, default_name=imp.data["name"],
                               allow_infeasible=allow_infeasible)


# ---------------------------------------------------------------------------------------------
# airframe -> PX4 parameters


def airframe_px4_rotors(airframe: Airframe) -> list[Px4Rotor]:
    """PX4's CA_ROTORn values of an airframe: FRD position and axis, CT = b omega_max^2, KM = -P d / b."""
    if airframe.n_rotors > MAX_ROTORS:
        raise InputError(
            f"{airframe.source}: {airframe.n_rotors} rotors; PX4's control allocation takes at most {MAX_ROTORS}"
        )
    out = []
    for i, r in enumerate(airframe.rotors):
        p = r.propulsion
        out.append(Px4Rotor(i, r.position * FRD_TO_FLU, r.axis * FRD_TO_FLU, p.b * p.omega_max**2, -r.spin * p.d / p.b))
    return out


def px4_parameters(airframe: Airframe) -> list[tuple[str, float | int]]:
    """CA_AIRFRAME, CA_ROTOR_COUNT and every rotor's CA_ROTORn_PX/PY/PZ/AX/AY/AZ/CT/KM, in rotor order."""
    rotors = airframe_px4_rotors(airframe)
    out: list[tuple[str, float | int]] = [("CA_AIRFRAME", MULTIROTOR), ("CA_ROTOR_COUNT", len(rotors))]
    for r in rotors:
        values = (*r.position, *r.axis, r.ct, r.km)
        out += [(f"CA_ROTOR{r.index}_{f}", float(v) + 0.0) for f, v in zip(ROTOR_FIELDS, values, strict=True)]
    return out


def _export_comments(airframe: Airframe, command: str) -> list[str]:
    where = f"mjrotor airframe {airframe.name}" + (f" ({display_path(airframe.source)})" if airframe.source else "")
    lines = [
        f"{where}: its control-allocation geometry,",
        f"written by `{command}` (mjrotor {__version__}).",
        "CA_ROTORn is PX4's motor n+1 and mjrotor's rotor n+1. Body frame FRD: (PX, PY, PZ) and (AX, AY, AZ) are",
        "mjrotor's FLU position and thrust axis with y and z negated; CT = b omega_max^2 (N at full command u = 1,",
        "thrust = CT u^2 with u = omega / omega_max); KM = d / b, > 0 for a CCW rotor and < 0 for CW.",
        "PX4 keeps these as 32-bit floats; mass, inertia and omega_max have no PX4 parameter here.",
    ]
    if airframe.layout:
        lines.append(f"Layout {airframe.layout}: motor order and spins as PX4's {airframe.layout}.")
    zero = [i + 1 for i, r in enumerate(airframe.rotors) if r.propulsion.d == 0]
    if zero:
        lines.append(f"Rotors {zero} have d = 0: their KM is 0, which tells PX4 no yaw torque and no spin.")
    big = [i + 1 for i, r in enumerate(airframe_px4_rotors(airframe)) if r.ct > 100]
    if big:
        lines.append(f"Rotors {big} have CT above 100, the top of the range in PX4's parameter metadata.")
    return lines


def to_px4_params(airframe: Airframe, *, vehicle_id: int = 1) -> str:
    """A QGroundControl parameter file with the airframe's CA_* parameters."""
    return qgc_parameter_file(
        px4_parameters(airframe), _export_comments(airframe, "mjrotor export px4"), vehicle_id=vehicle_id
    )


def to_px4_init(airframe: Airframe) -> str:
    """A PX4 airframe start-up file (``param set-default`` lines) with the airframe's CA_* parameters."""
    comments = _export_comments(airframe, "mjrotor export px4 --format init")
    comments += [
        "Install: put this file in PX4's ROMFS/px4fmu_common/init.d/airframes/ named <ID>_<name> with an unused",
        "ID, rebuild, and set SYS_AUTOSTART to the ID.",
    ]
    kind = PX4_AIRFRAME_TYPES.get(airframe.layout or "", "Multirotor")
    return px4_startup_file(
        px4_parameters(airframe), name=f"mjrotor {airframe.name}", airframe_type=kind, comments=comments
    )
