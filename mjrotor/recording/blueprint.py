"""The layout stored in every recording: the 3D view beside the time series.

Left, large: the 3D scene in the world frame (the flown path up to the time cursor, the target,
the moving vehicle) beside the vehicle at its own scale in its body frame (mesh, thrust arrows),
over the events and documents. Right: position, attitude and rotor speeds stacked, and a tab set
with the other series. Each plot's y range and legend corner come from its data
(:mod:`.framing`), so that no legend covers a line.
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from . import entities as E
from .series import Plot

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
    eye = (centre[0] - 0.9 * extent, centre[1] - 1.05 * extent, centre[2] + 0.65 * extent)
    return {"eye_controls": rrb.archetypes.EyeControls3D(position=eye, look_target=tuple(centre))}


def follow_view(entity: str, name: str, start: Sequence[float], arm: float) -> rrb.Spatial3DView:
    """A 3D view of the world whose camera follows ``entity`` (a vehicle), from behind-left and
    above at a few arm lengths (at least 0.6 m), wherever it flies."""
    back = max(6.0 * arm, 0.6)
    x, y, z = (float(c) for c in start)
    eye = rrb.archetypes.EyeControls3D(position=(x - back, y - back, z + 0.7 * back), look_target=(x, y, z),
                                       tracking_entity=entity)
    return rrb.Spatial3DView(origin=E.WORLD, name=f"follow {name}", eye_controls=eye,
                             overrides={E.PATH: up_to_cursor()})


def up_to_cursor() -> rrb.VisibleTimeRanges:
    """Everything from the start of ``sim_time`` up to the time cursor (the growing flown path)."""
    return rrb.VisibleTimeRanges(
        rrb.VisibleTimeRange(
            E.TIMELINE, start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.cursor_relative()
        )
    )


def series_view(plot: Plot) -> rrb.TimeSeriesView:
    legend = rrb.Corner2D.auto(plot.layout.legend) if plot.layout.legend else None
    return rrb.TimeSeriesView(
        origin=plot.origin,
        name=plot.name,
        axis_y=rrb.ScalarAxis(range=plot.layout.y_range, zoom_lock=False),
        plot_legend=rrb.PlotLegend(corner=legend, visible=True) if legend else rrb.PlotLegend(visible=False),
    )


def events_view() -> rrb.TextLogView:
    """The events: time, level and text (the entity path column says nothing here)."""
    columns = rrb.TextLogColumns(
        text_log_columns=[
            rrb.encodings.TextLogColumn("LogLevel"),
            rrb.encodings.TextLogColumn("Body"),
            rrb.encodings.TextLogColumn("EntityPath", visible=False),
        ]
    )
    return rrb.TextLogView(origin=E.EVENTS, name="events", columns=columns)


def make_blueprint(
    main: Sequence[Plot],
    tabs: Sequence[Plot],
    *,
    arm: float = 0.1,
    controller: bool = False,
    flight_bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None,
    growing_paths: Sequence[str] = (),
    camera_views: Sequence[tuple[str, str]] = (),
    follow: Sequence[tuple[str, str, Sequence[float]]] = (),
) -> rrb.Blueprint:
    """The default blueprint: one view per plot of :func:`.series.flight_plots`. ``arm`` (m, the
    rotors' distance from the COG) places the body-frame camera; ``flight_bounds`` (the corners
    of the box the flown path fills, m) places the world camera so that the whole flight is in view;
    ``growing_paths`` are more flown paths (other vehicles') shown, like the first, up to the cursor;
    ``camera_views`` (entity, name) the onboard camera's frames, first among the tabs under the 3D views;
    ``follow`` (entity, name, start position) the vehicles that a 3D view each follows, in those tabs
    too (the first vehicle's view first: in a scene, where the whole world is in the main view, it
    is the view a person wants)."""
    left = rrb.Vertical(
        rrb.Horizontal(
            rrb.Spatial3DView(
                origin=E.WORLD,
                name=VIEW_3D_NAME,
                overrides={E.PATH: up_to_cursor(), **{p: up_to_cursor() for p in growing_paths}},
                **world_eye(flight_bounds, arm),
            ),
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
            *[follow_view(entity, name, start, arm) for entity, name, start in follow],
            *[rrb.Spatial2DView(origin=entity, name=name) for entity, name in camera_views],
            events_view(),
            rrb.TextDocumentView(origin=E.DOC_SUMMARY, name="summary"),
            rrb.TextDocumentView(origin=E.DOC_RUN, name="run"),
            rrb.TextDocumentView(origin=E.DOC_AIRFRAME, name="airframe"),
            rrb.TextDocumentView(origin=E.DOC_CAS, name="Γ_B"),
            *([rrb.TextDocumentView(origin=E.DOC_CONTROLLER, name="controller")] if controller else []),
        ),
        row_shares=[5, 2],
    )
    right = rrb.Vertical(*[series_view(p) for p in main], rrb.Tabs(*[series_view(p) for p in tabs]))
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=E.TIMELINE),
        collapse_panels=False,
    )
