"""The layout stored in every recording: the 3D view beside the time series.

Left, large: the 3D scene (vehicle, path, thrust arrows) over the events and documents. Right:
position, attitude and rotor speeds stacked, and a tab set with the other series.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from . import entities as E

VIEW_3D_NAME = "3D"


def series_view(origin: str, name: str) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(origin=origin, name=name)


def make_blueprint(*, power: bool = True, crosscheck: bool = True, disturbance: bool = False) -> rrb.Blueprint:
    """The default blueprint; views for data a run did not log are left out."""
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
        rrb.Spatial3DView(origin=E.WORLD, name=VIEW_3D_NAME),
        rrb.Tabs(
            rrb.TextLogView(origin=E.EVENTS, name="events"),
            rrb.TextDocumentView(origin=E.DOC_SUMMARY, name="summary"),
            rrb.TextDocumentView(origin=E.DOC_RUN, name="run"),
            rrb.TextDocumentView(origin=E.DOC_AIRFRAME, name="airframe"),
            rrb.TextDocumentView(origin=E.DOC_CAS, name="Γ_B"),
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
        rrb.TimePanel(state="expanded", timeline=E.TIMELINE),
        collapse_panels=False,
    )
