"""Read the results table for people: which inputs vary, and pivots such as autonomy per
layout x propeller (the paper's Tables 2-3), shared by the text summary and the plot."""

from __future__ import annotations

from dataclasses import dataclass

import pyarrow as pa

# inputs that can tell one design from another (a series of the pivot), in this order
SERIES_INPUTS = ("propeller", "propeller_bottom", "battery")


def rows_of(table: pa.Table) -> list[dict]:
    return table.to_pylist()


def varying(rows: list[dict], names: list[str]) -> list[str]:
    """Of ``names``, those with more than one distinct value in ``rows``."""
    out = []
    for n in names:
        values = {repr(r.get(n)) for r in rows}
        if len(values) > 1:
            out.append(n)
    return out


def series_inputs(rows: list[dict]) -> list[str]:
    """Inputs that vary within some sub-grid (an input constant in each grid labels nothing)."""
    fields = sorted({k for r in rows for k in r if k.startswith("field.")})
    names = [*SERIES_INPUTS, *fields]
    by_grid: dict[object, list[dict]] = {}
    for r in rows:
        by_grid.setdefault(r.get("grid"), []).append(r)
    found = set()
    for members in by_grid.values():
        found.update(varying(members, names))
    if "propeller_bottom" in found or "propeller" in found:
        found.update({"propeller", "propeller_bottom"})
    return [n for n in names if n in found]


def series_label(row: dict, names: list[str]) -> str:
    """E.g. ``5030_2``, ``5030_2/5040_2`` (a coaxial pair: top/bottom), ``5030_2 mass=0.5``."""
    parts: list[str] = []
    for n in names:
        v = row.get(n)
        if v is None:
            continue
        if n == "propeller_bottom":
            parts[-1:] = [f"{parts[-1]}/{v}"] if parts else [f"/{v}"]
            continue
        short = n.split(".", 1)[1] if n.startswith("field.") else None
        parts.append(f"{short}={_fmt(v)}" if short else str(v))
    return " ".join(parts) or "-"


def _fmt(v: object) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


@dataclass
class Pivot:
    """value[airframe][series], first row of each pair (rows in grid order)."""

    column: str
    airframes: list[str]
    series: list[str]
    values: dict[str, dict[str, float | None]]


def pivot(rows: list[dict], column: str, scenario: str | None = None) -> Pivot | None:
    """``column`` per airframe x series (propeller, battery, varying fields); None if absent."""
    chosen = [r for r in rows if scenario is None or r.get("scenario") == scenario]
    if not chosen or all(r.get(column) is None for r in chosen):
        return None
    names = series_inputs(rows)
    airframes: list[str] = []
    series: list[str] = []
    values: dict[str, dict[str, float | None]] = {}
    for r in chosen:
        a, s = str(r.get("airframe")), series_label(r, names)
        if a not in airframes:
            airframes.append(a)
        if s not in series:
            series.append(s)
        cell = values.setdefault(a, {})
        if s not in cell:
            v = r.get(column)
            cell[s] = float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None
    return Pivot(column, airframes, series, values)


def format_pivot(p: Pivot, digits: int = 2) -> str:
    width = max([len("airframe")] + [len(a) for a in p.airframes])
    cols = [max(len(s), digits + 5) for s in p.series]
    lines = ["  ".join([f"{'airframe':<{width}}"] + [f"{s:>{w}}" for s, w in zip(p.series, cols, strict=True)])]
    for a in p.airframes:
        cells = []
        for s, w in zip(p.series, cols, strict=True):
            v = p.values.get(a, {}).get(s)
            cells.append(f"{'-' if v is None else f'{v:.{digits}f}':>{w}}")
        lines.append("  ".join([f"{a:<{width}}"] + cells))
    return "\n".join(lines)
