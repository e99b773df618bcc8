"""The fitted airframe of an identification (:mod:`.identify`): BASE with the fitted values, its
``identified`` section, and a comment naming the log, the split, the residuals and every value
with its standard error; written so that it loads (validated on the way out)."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..model.airframe import Airframe, parse_airframe_text
from ..types.telemetry import FlightLog
from ..util.errors import AirframeError, InputError
from .regressors import d_is_scaled


@dataclass
class Value:
    name: str
    label: str
    unit: str
    value: float
    se: float  # standard error (nan where not fitted)
    status: str  # fitted | dropped | base (kept from the base: the log cannot tell it)
    note: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"value": self.value, "standard_error": None if math.isnan(self.se) else self.se, "unit": self.unit,
                "status": self.status, "note": self.note}


def round_value(x: float) -> float:
    return float(f"{x:.9g}")


# ---------------------------------------------------------------------------------------------
# the fitted airframe's YAML


def _scaled(section: dict, key: str, factor: float, fallback: float) -> None:
    if key in section and isinstance(section[key], (int, float)):
        section[key] = round_value(float(section[key]) * factor)
    else:
        section[key] = round_value(fallback * factor)


def fitted_airframe(base: Airframe, values: dict[str, Value], coef: dict[str, float], ident: dict[str, Any],
                     name: str | None, log: FlightLog, split: dict[str, Any], delay: float,
                     actuation: str) -> tuple[Airframe, str]:
    spec = copy.deepcopy(base.spec) if base.spec else {}
    if not spec:
        raise InputError(f"{base.source}: the base airframe has no spec mapping to write the fitted airframe from")
    spec.pop("identified", None)
    spec["name"] = name or f"{base.name}_fitted"
    spec["description"] = f"{base.name} with values identified from the flight log {ident['log']}"
    prop = spec.setdefault("propulsion", {})
    b0 = float(base.rotors[0].propulsion.free_air[0])
    d0 = float(base.rotors[0].propulsion.free_air[1])
    sections = [prop]
    if isinstance(spec.get("propulsion_bottom"), dict):
        sections.append(spec["propulsion_bottom"])
    for r in spec.get("rotors") or []:
        if isinstance(r, dict) and isinstance(r.get("propulsion"), dict):
            sections.append(r["propulsion"])
    for i, sec in enumerate(sections):
        if i == 0 or "b" in sec:
            _scaled(sec, "b", coef["b"], b0)
        if values["d"].status == "fitted":
            if d_is_scaled(base):
                if i == 0 or "d" in sec:
                    _scaled(sec, "d", coef["d"], d0)
            elif i == 0:
                sec["d"] = round_value(coef["d"])
        for key in ("k_d", "k_z", "k_h", "k_flap"):
            if values[key].status != "base":
                if i == 0:
                    sec[key] = round_value(values[key].value)
                else:
                    sec.pop(key, None)
    if values["tau_up"].status == "fitted" or values["tau_down"].status == "fitted":
        up, down = values["tau_up"].value, values["tau_down"].value
        if base.motor_model == "omega2":
            prop["motor_time_constant"] = round_value(0.5 * (up + down))
        else:
            prop["motor_time_constant"] = round_value(0.5 * (up + down))
            prop["motor_time_constant_up"] = round_value(up)
            prop["motor_time_constant_down"] = round_value(down)
    if values["omega_max"].status == "fitted":
        prop["omega_max"] = round_value(values["omega_max"].value)
    if all(values[f"I_{a}{a}"].status == "fitted" for a in "xyz"):
        I = np.array(base.inertia, dtype=float)
        for k, a in enumerate("xyz"):
            I[k, k] = values[f"I_{a}{a}"].value
        off = I - np.diag(np.diag(I))
        spec["inertia"] = ([round_value(x) for x in np.diag(I)] if not np.any(off)
                           else [[round_value(x) for x in row] for row in I])
    given = spec.get("drag")
    drag: dict[str, Any] = dict(given) if isinstance(given, dict) else {}
    drag["linear"] = [round_value(values[f"c_lin_{a}"].value) for a in "xyz"]
    for a in "xyz":
        drag[f"c_D{a}"] = round_value(values[f"c_quad_{a}"].value)
    if all(values[f"c_ang_{a}"].status != "base" for a in "xyz"):
        drag["angular"] = [round_value(values[f"c_ang_{a}"].value) for a in "xyz"]
    spec["drag"] = drag
    spec["identified"] = ident
    header = _header(base, values, log, split, delay, actuation)
    body = yaml.dump(spec, Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=110)
    text = header + body
    if coef["b"] <= 0:
        raise InputError(f"{log.source}: the fit gives a thrust coefficient of {coef['b'] * b0:.3g} N s^2 (not > 0): "
                         "the logged specific force does not follow the logged actuation (check the frames and units)")
    try:
        fitted = parse_airframe_text(text, source=f"<fitted {spec['name']}>", default_name=spec["name"])
    except AirframeError as exc:
        raise InputError(f"{log.source}: the fitted values make no valid airframe: {exc.path or ''} {exc.detail}")\
            from None
    return fitted, text


class _Dumper(yaml.SafeDumper):
    """Block mappings, lists of numbers in flow style ([1, 2, 3]), as the shipped airframes are written."""


def _flow_numbers(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _flow_numbers)


def _header(base: Airframe, values: dict[str, Value], log: FlightLog, split: dict[str, Any], delay: float,
            actuation: str) -> str:
    lines = [
        f"# {base.name} fitted to the flight log {Path(log.source).name} by mjrotor identify ({actuation}).",
        f"# Training: {describe_split(split)}.",
        f"# The actuation is logged {delay * 1e3:.3g} ms late against the IMU (read that much ahead).",
        "# Values (standard errors from a blocked jackknife):",
    ]
    for v in values.values():
        se = "" if math.isnan(v.se) else f" +- {v.se:.3g}"
        status = {"fitted": "fitted", "dropped": "set to 0", "base": "the base's"}[v.status]
        lines.append(f"#   {v.name:<10} {v.value:.6g}{se} {v.unit}  ({status})")
    return "\n".join(lines) + "\n"


def describe_split(split: dict[str, Any]) -> str:
    if "fraction" in split:
        a, b = split["training_s"]
        c, d = split["validation_s"]
        return f"t = {a:.3g} to {b:.4g} s ({split['fraction']:g} of the log); validation: t = {c:.4g} to {d:.4g} s"
    return f"{split['training']}; validation: {split['validation']}"


def with_residuals(text: str, residuals: dict[str, dict[str, Any]], split: dict[str, Any]) -> str:
    lines = ["# Residuals (one-step specific force against the raw IMU, m/s^2; fitted / nominal):"]
    for part, figs in residuals.items():
        f, n = figs["fitted"].get("specific_force_rmse_m_s2"), figs["nominal"].get("specific_force_rmse_m_s2")
        if f is None:
            continue
        lines.append(f"#   {part}: horizontal {f['horizontal']:.4g} / {n['horizontal']:.4g}, z {f['z']:.4g} / "
                     f"{n['z']:.4g}")
    head, _, rest = text.partition("# Values")
    return head + "\n".join(lines) + "\n# Values" + rest
