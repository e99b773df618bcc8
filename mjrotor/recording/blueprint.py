"""The layout stored in every recording: the 3D view beside the time series.

Left, large: the 3D scene in the world frame (path, moving vehicle) beside the vehicle at its own
scale in its body frame (mesh, thrust arrows), over the events and documents. Right:
position, attitude and rotor speeds stacked, and a tab set with the other series.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from . import entities as E

VIEW_3D_NAME = "3D"  # the flight in the world frame
VIEW_BODY_NAME = "vehicle (body frame)"  # the vehicle and its thrust arrows, at its own scale


def world_eye(bounds, arm: float) -> dict:
    """Eye controls looking at the middle of the flight from behind-left and above, far enough
    back to see the whole flown path (and at least a few arm lengths)."""
    if bounds is None:
        return {}
    lo, hi = bounds
    centre = [0.5 * (a + b) for a, b in zip(lo, hi, strict=True)]
    extent = max(max(b - a for a, b in zip(lo, hi, strict=True)), 8.0 * arm)
    eye = (centre[0] - 1.1 * extent, centre[1] - 1.3 * extent, centre[2] + 0.8 * extent)
    return {"eye_controls": rrb.archetypes.EyeControls3D(position=eye, look_target=tuple(centre))}


def series_view(origin: str, name: str) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(origin=origin, name=name)


def make_blueprint(
    *,
    arm: float = 0.1,
    power: bool = True,
    crosscheck: bool = True,
    disturbance: bool = False,
    controller: bool = False,
    flight_bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None,
) -> rrb.Blueprint:
    """The default blueprint; views for data a run did not log are left out. ``arm`` (m, the
    rotors' distance from the COG) places the body-frame camera; ``flight_bounds`` (the corners
    of the box the flown path fills, m) places the world camera so that the whole flight is in view."""
    extra = [
        series_view(E.VELOCITY, "velocity (E)"),
        series_view(E.VELOCITY_BODY, "velocity (B)"),
        series_view(E.RATES, "body rates"),
        series_view(E.FORCE, "body force"),
        series_view(E.TORQUE, "body torque"),
    ]
    if power:
        extra.append(series_view(E.POWER, "power"))
    if crosscheck:
        extra.append(series_view(E.CROSSCHECK, "cross-check error"))
    if disturbance:
        extra.append(series_view(E.DISTURBANCE, "disturbance"))
    left = rrb.Vertical(
        rrb.Horizontal(
            rrb.Spatial3DView(origin=E.WORLD, name=VIEW_3D_NAME, **world_eye(flight_bounds, arm)),
            rrb.Spatial3DView(
                origin=E.VEHICLE,
                contents=["+ $origin/**", f"- /{E.VEHICLE_MARKER}"],
                name=VIEW_BODY_NAME,
                eye_controls=rrb.archetypes.EyeControls3D(
                    position=(-3.5 * arm, -3.5 * arm, 2.5 * arm), look_target=(0.0, 0.0, 0.4 * arm)
                ),
            ),
            column_shares=[3, 2],
        ),
        rrb.Tabs(
            rrb.TextLogView(origin=E.EVENTS, name="events"),
            rrb.TextDocumentView(origin=E.DOC_SUMMARY, name="summary"),
            rrb.TextDocumentView(origin=E.DOC_RUN, name="run"),
            rrb.TextDocumentView(origin=E.DOC_AIRFRAME, name="airframe"),
            rrb.TextDocumentView(origin=E.DOC_CAS, name="Γ_B"),
            *([rrb.TextDocumentView(origin=E.DOC_CONTROLLER, name="controller")] if controller else []),
        ),
        row_shares=[3, 1],
    )
    right = rrb.Vertical(
        series_view(E.POSITION, "position"),
        series_view(E.EULER, "attitude (Euler)"),
        series_view(E.ROTOR_SPEED, "rotor speeds"),
        rrb.Tabs(*extra),
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=E.TIMELINE),
        collapse_panels=False,
    )
