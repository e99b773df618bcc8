"""Read an mjrotor ``.rrd`` back into numpy arrays (for tests, checks and notebooks).

    rows = read_recording("runs/h6_demo.rrd")
    t, xyz = rows.scalars("timeseries/position")      # (T,), (T, 3) float64, as logged

Only the recording store is read; :func:`blueprint_views` lists the views of the stored blueprint and
:func:`blueprint_components` its components (axis ranges, legends, visible time ranges).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rerun.chunk import RrdReader

from .entities import TIMELINE


def _entity(path: str) -> str:
    return path if path.startswith("/") else "/" + path


@dataclass
class Recording:
    """Temporal rows and static components of one recording, by entity path (leading ``/``)."""

    temporal: dict[str, list] = field(default_factory=dict)  # entity -> record batches
    static: dict[str, dict[str, list]] = field(default_factory=dict)  # entity -> component -> values

    @property
    def entities(self) -> set[str]:
        return set(self.temporal) | set(self.static)

    def n_rows(self, entity: str) -> int:
        return sum(b.num_rows for b in self.temporal.get(_entity(entity), []))

    def column(self, entity: str, component: str) -> tuple[np.ndarray, list]:
        """Times (s, from the ``sim_time`` ns) and the per-row values of one component, time-sorted."""
        batches = self.temporal.get(_entity(entity))
        if not batches:
            raise KeyError(f"no temporal data on {entity}")
        times, values = [], []
        for b in batches:
            times.append(b.column(TIMELINE).cast("int64").to_numpy())
            values.extend(b.column(component).to_pylist())
        t_ns = np.concatenate(times)
        order = np.argsort(t_ns, kind="stable")
        return t_ns[order] * 1e-9, [values[i] for i in order]

    def scalars(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        """(T,) times and (T, k) float64 values of a Scalars entity."""
        t, rows = self.column(entity, "Scalars:scalars")
        return t, np.array(rows, dtype=np.float64)


def read_recording(path: str | Path) -> Recording:
    rec = Recording()
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.is_static:
            comps = rec.static.setdefault(chunk.entity_path, {})
            for name in batch.schema.names:
                if ":" in name:
                    comps[name] = batch.column(name).to_pylist()[-1]
        else:
            rec.temporal.setdefault(chunk.entity_path, []).append(batch)
    return rec


def blueprint_views(path: str | Path) -> list[dict]:
    """The views of the blueprint stored in the file: class (``3D``, ``TimeSeries``...), origin, name."""
    reader = RrdReader(path)
    views = []
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            batch = chunk.to_record_batch()
            if "ViewBlueprint:class_identifier" not in batch.schema.names:
                continue
            row = {name: batch.column(name).to_pylist()[-1] for name in batch.schema.names if ":" in name}
            views.append(
                {
                    "class": _first(row.get("ViewBlueprint:class_identifier")),
                    "origin": _first(row.get("ViewBlueprint:space_origin")),
                    "name": _first(row.get("ViewBlueprint:display_name")),
                }
            )
    return views


def blueprint_components(path: str | Path) -> list[tuple[str, dict[str, object]]]:
    """Every entity of the stored blueprint with its components' last values (view properties
    such as ``ScalarAxis:range`` and ``PlotLegend:corner``, per-entity overrides such as
    ``VisibleTimeRanges:ranges``), as (entity path, {component: value})."""
    reader = RrdReader(path)
    out = []
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            batch = chunk.to_record_batch()
            comps = {name: batch.column(name).to_pylist()[-1] for name in batch.schema.names if ":" in name}
            if comps:
                out.append((chunk.entity_path, comps))
    return out


def _first(value):
    return value[0] if isinstance(value, list) and value else value
