"""The results folder: atomic parts, resume bookkeeping, compaction, the lock."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

from mjrotor.sweep.points import RunPoint
from mjrotor.sweep.results import ResultStore, rows_to_table
from mjrotor.util.errors import InputError


def point(i: int) -> RunPoint:
    return RunPoint(
        index=i,
        run_id=f"id{i:02d}",
        inputs={"grid": "main", "airframe": "x4", "seed": i},
        airframe_spec={},
        airframe_source="x4",
        scenario="hover",
        duration=0.1,
        params={},
        seed=i,
    )


def row(i: int, status: str = "ok", **extra) -> dict:
    return {"run_id": f"id{i:02d}", "grid": "main", "airframe": "x4", "seed": i, "status": status, **extra}


def test_parts_resume_and_compaction(tmp_path):
    points = [point(i) for i in range(4)]
    with ResultStore(tmp_path) as store:
        store.write_part([row(2, **{"metric.a": 1}), row(0, **{"metric.a": 2.5})])
        store.write_part([row(3, "failed", error="boom", **{"metric.b": "text"})])
        assert store.done() == {"id00", "id02", "id03"}
        assert store.done(retry_failed=True) == {"id00", "id02"}
        (tmp_path / "parts" / ".part-x.parquet.mjrotor-k1ll3d_x.part").write_bytes(b"half a file")  # a killed writer's
        table = store.compact(points)
    # grid order, each run once, columns unified across parts (int + float -> float, missing -> null)
    assert table["run_id"].to_pylist() == ["id00", "id02", "id03"]
    assert table.column_names[:4] == ["run_id", "grid", "airframe", "seed"]
    assert table["metric.a"].to_pylist() == [2.5, 1.0, None]
    assert pq.read_table(tmp_path / "results.parquet").equals(table)
    assert (tmp_path / "results.csv").read_text().count("\n") == 4
    with ResultStore(tmp_path) as store:  # a killed writer's temporary file is cleaned up
        assert not list((tmp_path / "parts").glob(".*.part"))
        store.write_part([row(3, "ok", **{"metric.b": 7.0})])  # a retried run supersedes the failed row
        table = store.compact(points)
    assert table.to_pylist()[-1]["status"] == "ok"
    # text in one part, a number in another: a text column
    assert str(table.schema.field("metric.b").type) == "string" and float(table["metric.b"][-1].as_py()) == 7.0


def test_rows_with_mixed_types_become_one_column():
    t = rows_to_table([{"x": 1, "y": True, "z": None}, {"x": 2.5, "y": False, "z": "a"}, {"x": None}])
    assert str(t.schema.field("x").type) == "double" and t["x"].to_pylist() == [1.0, 2.5, None]
    assert str(t.schema.field("y").type) == "bool"
    assert t["z"].to_pylist() == [None, "a", None]


def test_a_second_sweep_on_the_same_folder_is_refused(tmp_path):
    with ResultStore(tmp_path):
        with pytest.raises(InputError, match="another sweep is writing"):
            with ResultStore(tmp_path):
                pass
    with ResultStore(tmp_path):  # released
        pass
