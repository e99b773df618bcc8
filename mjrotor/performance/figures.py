"""What a run says about an airframe and a flight: the figures of the summary, as data and as text.

:func:`airframe_figures` gathers the design figures (CAS rank and authority, hover rotor speed,
power, max vertical acceleration) from :mod:`mjrotor.performance.design`. :func:`report` builds
the run's report (the ``--json`` object) and :func:`format_summary` the short text a person reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._version import __version__
from ..model.airframe import Airframe
from ..model.cas import CasSummary, summarize
from ..model.paper import model_summary
from ..types.trajectory import Trajectory
from ..util.constants import RPM_PER_RAD_S
from ..util.jsonable import jsonable
from .demand import electrical_power_series as electrical_power_series
from .design import HoverMargins, analyze, hover_margins, hover_solution, max_vertical_acceleration, thrust_to_weight


@dataclass(frozen=True)
class AirframeFigures:
    """Design figures of an airframe, from Gamma_B, w_max and (when given) its power train."""

    cas: CasSummary
    hover_omega: np.ndarray  # (N,) rad/s, from Omega = Gamma^+ [0 0 m g 0 0 0] (eq. 20)
    hover_feasible: bool  # 0 <= w_i <= w_max,i for every rotor
    max_vertical_accel: float  # m/s^2: sum b_i w_max,i^2 / m - g (Fz row of Gamma_B)
    thrust_to_weight: float
    hover_shaft_power_w: float  # sum d_i w_i^3 at hover
    hover_electrical_power_w: float | None  # None without a power train
    hover_autonomy_min: float | None  # None without power train and battery
    notes: tuple[str, ...] = field(default_factory=tuple)
    margins: HoverMargins | None = None  # attitude and yaw authority left at hover


def airframe_figures(airframe: Airframe) -> AirframeFigures:
    """The design figures of the summary, from :mod:`mjrotor.performance.design`.

    An airframe whose hover needs a negative w^2 on some rotor gets the figures that need no
    hover (CAS, authority, thrust-to-weight) and that note; no power or autonomy."""
    cas = summarize(airframe)
    hover = hover_solution(airframe)
    margins = hover_margins(airframe)
    if hover.needs_negative:
        return AirframeFigures(
            cas=cas,
            hover_omega=hover.omega,
            hover_feasible=False,
            max_vertical_accel=max_vertical_acceleration(airframe),
            thrust_to_weight=thrust_to_weight(airframe),
            hover_shaft_power_w=hover.shaft_power_total,
            hover_electrical_power_w=(
                None if airframe.power is None else float(airframe.power.electrical_power(hover.shaft_power_total))
            ),
            hover_autonomy_min=None,
            notes=("hover needs a negative w^2 on some rotor",),
            margins=margins,
        )
    a = analyze(airframe)
    return AirframeFigures(
        cas=cas,
        hover_omega=np.asarray(a.hover.omega, dtype=float),
        hover_feasible=bool(a.hover.feasible),
        max_vertical_accel=float(a.max_vertical_acceleration),
        thrust_to_weight=float(a.thrust_to_weight),
        hover_shaft_power_w=float(a.hover.shaft_power_total),
        hover_electrical_power_w=None if a.electrical_power is None else float(a.electrical_power),
        hover_autonomy_min=None if a.autonomy_min is None else float(a.autonomy_min),
        notes=tuple(a.notes),
        margins=margins,
    )


def flown_duration(traj: Trajectory) -> float:
    """Seconds flown: steps x timestep when the trajectory says both (no round-off), else the span."""
    meta = traj.meta
    if "n_steps" in meta and "timestep" in meta:
        return float(meta["n_steps"]) * float(meta["timestep"])
    return float(traj.time[-1] - traj.time[0])


def final_state(traj: Trajectory) -> dict[str, list[float]]:
    return {
        "time_s": float(traj.time[-1]),
        "position": traj.position[-1].tolist(),
        "velocity": traj.velocity[-1].tolist(),
        "euler": traj.euler[-1].tolist(),
        "omega_body": traj.omega_body[-1].tolist(),
    }


def report(
    *,
    airframe: Airframe,
    figures: AirframeFigures,
    scenario: str,
    params: dict,
    traj: Trajectory,
    crosscheck: dict | None,
    metrics: dict,
    recording: str | None,
    timings: dict[str, float],
    run: dict,
) -> dict[str, Any]:
    """The run's report: every figure of the summary, JSON-ready (the ``--json`` object)."""
    meta = traj.meta
    cas = figures.cas
    a = cas.authority
    return jsonable(
        {
            "mjrotor_version": __version__,
            "model": model_summary(airframe),
            "infeasible": list(airframe.infeasible),  # why it cannot hover, when flown with allow_infeasible
            "airframe": airframe.name,
            "airframe_source": airframe.source,
            "n_rotors": airframe.n_rotors,
            "mass_kg": airframe.mass,
            "scenario": scenario,
            "params": params,
            "duration_s": flown_duration(traj),
            "steps": int(meta.get("n_steps", traj.n_samples - 1)),
            "timestep_s": meta.get("timestep"),
            "integrator": meta.get("integrator"),
            "ground_z_m": meta.get("ground"),  # the world's ground plane (None: free flight)
            "contacts": bool(meta.get("contacts", False)),
            "seed": run.get("seed"),
            "wind": run.get("wind", "still air"),
            "battery": run.get("battery"),
            "estimator": run.get("estimator", "truth"),
            "sensors": list(airframe.sensors.kinds()) if airframe.sensors is not None else [],
            "cas_rank": cas.rank,
            "cas_controls": list(cas.controls),
            "cas_missing": list(cas.missing),
            "authority": {
                "max_thrust_n": a.max_thrust_n,
                "max_roll_torque_nm": a.max_roll_torque_nm,
                "max_pitch_torque_nm": a.max_pitch_torque_nm,
                "max_yaw_torque_nm": a.max_yaw_torque_nm,
            },
            "hover_omega_rad_s": float(np.mean(figures.hover_omega)),
            "hover_omega_per_rotor_rad_s": figures.hover_omega,
            "hover_feasible": figures.hover_feasible,
            "hover_throttle": float(np.max(figures.hover_omega / airframe.omega_max)),
            "hover_shaft_power_w": figures.hover_shaft_power_w,
            "hover_electrical_power_w": figures.hover_electrical_power_w,
            "hover_autonomy_min": figures.hover_autonomy_min,
            "hover_margins": None if figures.margins is None else {
                "roll_torque_nm": figures.margins.torque_nm[0].tolist(),  # [positive, negative] reach from hover
                "pitch_torque_nm": figures.margins.torque_nm[1].tolist(),
                "yaw_torque_nm": figures.margins.torque_nm[2].tolist(),
                "angular_acceleration_rad_s2": figures.margins.angular_acceleration.tolist(),  # the weaker way
            },
            "max_vertical_accel_m_s2": figures.max_vertical_accel,
            "thrust_to_weight": figures.thrust_to_weight,
            "final_state": final_state(traj),
            "crosscheck": crosscheck,
            "metrics": metrics,
            "recording": recording,
            "wall_time_s": timings.get("total"),
            "timings_s": timings,
            "notes": list(figures.notes),
        }
    )


def _vec(values: list[float] | None, digits: int = 3) -> str:
    if values is None:
        return "-"
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def _num(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    if isinstance(value, int):
        return str(value)
    return f"{value:.4g}"


def format_metrics(metrics: dict) -> str:
    parts = []
    for key, value in metrics.items():
        if isinstance(value, list) and all(isinstance(v, (int, float)) for v in value):
            parts.append(f"{key} [{', '.join(_num(v) for v in value)}]")
        else:
            parts.append(f"{key} {_num(value)}")
    return ", ".join(parts) or "none"


MAX_EVENT_LINES = 5  # collision events listed in a summary (the rest are counted; --json has them all)


def world_lines(world: dict[str, Any], events: list[dict[str, Any]]) -> list[str]:
    """The summary's lines of a flight in a world: the scene, the vehicles, the crashes, the collisions."""
    vehicles = world["vehicles"]
    names = ", ".join(v["name"] for v in vehicles[:8]) + (" ..." if len(vehicles) > 8 else "")
    lines = [f"world: scene {world['scene']} ({world['scene_source']}), {len(vehicles)} vehicle"
             f"{'s' if len(vehicles) != 1 else ''} ({names})"]
    lifted = [v for v in vehicles if v.get("lift_m")]
    if lifted:  # a free-flight start below the gear's height, lifted clear of the spawn surface
        most = max(v["lift_m"] for v in lifted)
        upto = "up to " if len({round(v["lift_m"], 9) for v in lifted}) > 1 else ""
        who = "" if len(vehicles) == 1 else f" ({len(lifted)} of {len(vehicles)} vehicles)"
        lines.append(f"start: the scenario's origin lifted {upto}{most * 100:.3g} cm above the spawn{who}, so that the "
                     "hover it starts in clears the surface (landing gear 1 cm above it)")
    if len(vehicles) > 1:
        errs = [v["metrics"].get("final_position_error_m") for v in vehicles]
        errs = [e for e in errs if isinstance(e, (int, float)) and math.isfinite(e)]
        if errs:
            lines.append(f"vehicles: final position error max {max(errs):.3g} m over the {len(vehicles)} vehicles")
    crashes = [e for e in events if e["kind"] == "crash"]
    for e in crashes[:MAX_EVENT_LINES]:
        who = vehicles[e["vehicle"]]["name"] if 0 <= e.get("vehicle", -1) < len(vehicles) else e["bodies"][0]
        lines.append(f"crash: {who} at t = {e['time_s']:.3f} s ({e['cause']}): {' hit '.join(e['bodies'])} "
                     f"at {e['speed_m_s']:.3g} m/s")
    if world.get("ended_at_s") is not None:
        lines.append(f"the flight ended at t = {world['ended_at_s']:.3f} s: every vehicle had crashed")
    hits = [e for e in events if e["kind"] != "crash"]
    if not hits:
        lines.append("collisions: none")
        return lines
    lines.append(f"collisions: {len(hits)}")
    for e in hits[:MAX_EVENT_LINES]:
        lines.append(f"  t = {e['time_s']:.3f} s: {' hit '.join(e['bodies'])} at {e['speed_m_s']:.3g} m/s"
                     + (f" ({', '.join(e['parts'])})" if e.get("parts") else ""))
    if len(hits) > MAX_EVENT_LINES:
        lines.append(f"  ... and {len(hits) - MAX_EVENT_LINES} more (--json lists them all)")
    return lines


def contact_note(cc: dict[str, Any]) -> str:
    """The cross-check's note on the contacts: where they made it inapplicable (the analytic model
    flies in free air), and over how many seconds in the air it compared."""
    spans = cc.get("contact_intervals") or []
    if not spans:
        return ""
    shown = ", ".join(f"{a:.3f}-{b:.3f} s" for a, b in spans[:MAX_EVENT_LINES])
    more = f" and {len(spans) - MAX_EVENT_LINES} more" if len(spans) > MAX_EVENT_LINES else ""
    return (f" (over the {cc['seconds']:.3f} s in the air; not applicable in contact: {shown}{more}:"
            " the analytic model has no contacts)")


def event_lines(events: list[dict[str, Any]]) -> list[str]:
    """The summary's lines of the contact events of a flight on the ground (touch-down, lift-off, crash)."""
    if not events:
        return []
    parts = []
    for e in events[:MAX_EVENT_LINES]:
        text = f"{e['kind']} at {e['time_s']:.3f} s"
        if e["kind"] == "touchdown":
            text += f" ({-e.get('vertical_speed_m_s', 0.0):.3g} m/s down)"
        elif e["kind"] in ("crash", "collision"):
            cause = f", {e['cause']}" if e.get("cause") else ""
            text += f" ({' hit '.join(e['bodies'])}, {e['speed_m_s']:.3g} m/s{cause})"
        parts.append(text)
    extra = len(events) - MAX_EVENT_LINES
    more = f", ... and {extra} more (--json lists them all)" if extra > 0 else ""
    return [f"events: {', '.join(parts)}{more}"]


def model_lines(rep: dict[str, Any]) -> list[str]:
    """The summary's line on the model that made the figures (and, for an airframe flown with
    allow_infeasible, the warning that it cannot hover)."""
    model = rep.get("model") or {}
    text = f"{model.get('description', '?')} [--model {model.get('name', '?')}]"
    if model.get("name") == "full" and not model.get("air_acts", True):
        text = "full, but this airframe has no aerodynamic coefficients: the air does not act on it"
    lines = [f"model: {text}; mjrotor {rep.get('mjrotor_version', '?')}"]
    if rep.get("infeasible"):
        lines.append(f"WARNING: this airframe cannot hold a hover, flown anyway (allow_infeasible): "
                     f"{'; '.join(rep['infeasible'])}")
    return lines


def format_summary(rep: dict[str, Any], open_command: str | None = None, *, timings: bool = True) -> str:
    """The short text summary of a run's report (``timings=False``: without the wall-time line,
    as stored in a recording, which must not depend on the machine's speed)."""
    lines = [
        f"{rep['airframe']}: {rep['n_rotors']} rotors, {rep['mass_kg']:.3f} kg ({rep['airframe_source']})",
        *model_lines(rep),
        f"flight: scenario {rep['scenario']}, {rep['duration_s']:.3f} s, {rep['steps']} steps of "
        f"{rep['timestep_s']} s ({rep['integrator']}), {rep.get('wind', 'still air')}"
        + (f", ground at z = {rep['ground_z_m']:g} m (contacts on)"
           if rep.get("ground_z_m") is not None and rep.get("contacts") and not rep.get("world") else ""),
    ]
    if rep.get("battery"):
        b = rep["battery"]
        ended = f"; it ended the flight: {b['ended']}" if b["ended"] else ""
        lines.append(
            f"battery in the loop: {b['used_fraction']:.1%} of the capacity drawn, loaded voltage "
            f"{b['voltage_v']:.2f} V at the end, so w_max was x {b['speed_scale']:.3f} of the airframe's (which holds "
            f"at the nominal voltage; w_max scales with the loaded voltage){ended}"
        )
    if rep.get("sensors"):
        on = "the true state" if rep.get("estimator", "truth") == "truth" else f"the {rep['estimator']} estimate"
        lines.append(f"sensors: {', '.join(rep['sensors'])}; the controller flew on {on}")
    controls = ", ".join(rep["cas_controls"]) or "none"
    cas = f"CAS: Gamma_B 6 x {rep['n_rotors']}, rank {rep['cas_rank']}; independent controls {controls}"
    if rep["cas_missing"]:
        cas += f"; cannot set {', '.join(rep['cas_missing'])}"
    lines.append(cas)
    a = rep["authority"]
    lines.append(
        f"authority: max thrust {a['max_thrust_n']:.2f} N, |Tphi| {a['max_roll_torque_nm']:.3f}, "
        f"|Ttheta| {a['max_pitch_torque_nm']:.3f}, |Tpsi| {a['max_yaw_torque_nm']:.3f} N m"
    )
    w = rep["hover_omega_per_rotor_rad_s"]
    w_text = f"{min(w):.0f}" if max(w) - min(w) <= 1e-9 * max(max(w), 1.0) else f"{min(w):.0f}-{max(w):.0f}"
    rpm = min(w) * RPM_PER_RAD_S
    hover = f"hover: omega {w_text} rad/s ({rpm:.0f} rpm, {100 * rep['hover_throttle']:.0f} % of omega_max)"
    if not rep["hover_feasible"]:
        hover += " - NOT FEASIBLE within omega_max"
    hover += f", shaft power {rep['hover_shaft_power_w']:.1f} W"
    if rep["hover_electrical_power_w"] is not None:
        hover += f", electrical power {rep['hover_electrical_power_w']:.1f} W"
    if rep["hover_autonomy_min"] is not None:
        hover += f", hover autonomy {rep['hover_autonomy_min']:.1f} min"
    lines.append(hover)
    lines.append(
        f"max vertical acceleration: {rep['max_vertical_accel_m_s2']:.2f} m/s^2 "
        f"(sum b w_max^2 / m - g; thrust-to-weight {rep['thrust_to_weight']:.2f})"
    )
    m = rep.get("hover_margins")
    if m is not None:
        acc = m["angular_acceleration_rad_s2"]
        lines.append(
            f"margins at hover (the allocator's reach before a rotor saturates, the weaker way): roll "
            f"{min(m['roll_torque_nm']):.3f}, pitch {min(m['pitch_torque_nm']):.3f}, yaw "
            f"{min(m['yaw_torque_nm']):.4f} N m ({acc[0]:.0f}, {acc[1]:.0f}, {acc[2]:.1f} rad/s^2)"
        )
    fs = rep["final_state"]
    lines.append(
        f"final state: position {_vec(fs['position'])} m, velocity {_vec(fs['velocity'])} m/s, "
        f"euler {_vec([math.degrees(x) for x in fs['euler']], 2)} deg"
    )
    lines.append(f"metrics: {format_metrics(rep['metrics'])}")
    if rep.get("gust_response"):
        g = rep["gust_response"]
        lines.append(f"gust response: max position error {g['max_position_error_m']:.4g} m, max tilt "
                     f"{g['max_tilt_deg']:.3g} deg under {g['gust']}")
    if rep.get("tracking_note"):
        lines.append(rep["tracking_note"])
    reasons: dict[str, list[str]] = {}
    for path, why in rep.get("null_reasons", {}).items():
        reasons.setdefault(why, []).append(path.rsplit(".", 1)[-1])
    lines.extend(f"  None: {', '.join(keys)}: {why}" for why, keys in reasons.items())
    if rep.get("camera"):
        c = rep["camera"]
        lines.append(f"camera: {c['frames']} frames of {c['width']} x {c['height']} at {c['rate_hz']:g} Hz (colour"
                     f"{' and depth' if c['depth'] else ''}){' in the recording' if c['in_recording'] else ''}")
    if rep.get("world"):
        lines.extend(world_lines(rep["world"], rep.get("events", [])))
    else:
        lines.extend(event_lines(rep.get("events", [])))
    cc = rep["crosscheck"]
    if cc is None:
        lines.append("cross-check: off")
    else:
        note = ""
        if rep.get("integrator") not in (None, "rk4"):
            note = f" (MuJoCo {rep['integrator']} is first order; the analytic model is RK4, so expect O(dt) here)"
        note += contact_note(cc)
        lines.append(
            f"cross-check vs the analytic model: max position error {cc['max_position_error_m']:.2e} m, "
            f"max attitude error {cc['max_attitude_error_rad']:.2e} rad{note}"
        )
    if timings:
        t = rep["timings_s"]
        parts = [f"{k} {v:.2f} s" for k, v in t.items() if k != "total" and v is not None]
        lines.append(f"wall time: {t['total']:.2f} s ({', '.join(parts)})")
    lines.extend(f"note: {n}" for n in rep.get("notes", []))
    if rep["recording"] is None:
        lines.append("recording: off")
    else:
        lines.append(f"recording: {rep['recording']}")
        if open_command:
            lines.append(f"open it: {open_command}")
    return "\n".join(lines)
