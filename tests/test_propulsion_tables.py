"""scripts/paper_tables.py: Tables 2-3 from the library's analyses, beside the paper's numbers."""

import importlib.util
import json

import pytest
from conftest import ROOT

import mjrotor
from mjrotor.performance.design import analyze, with_coax, with_propeller


@pytest.fixture(scope="module")
def tables():
    spec = importlib.util.spec_from_file_location("paper_tables", ROOT / "scripts" / "paper_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_tables_are_the_analyses(tables):
    t2, t3 = tables.single_table(), tables.coax_table("momentum")
    assert t2["5030_2"]["x4"] == analyze(mjrotor.load_airframe("x4")).autonomy_min  # x4 ships with 5030_2
    assert t2["5040_2"]["o8"] == analyze(with_propeller(mjrotor.load_airframe("o8"), "5040_2")).autonomy_min
    y6 = with_coax(with_propeller(mjrotor.load_airframe("y6"), "5030_2", "5040_2"), "momentum")
    assert t3[("5030_2", "5040_2")]["y6"] == analyze(y6).autonomy_min
    # the wake model matters: without it the coax frames hover longer
    assert all(tables.coax_table("none")[p][f] > t3[p][f] for p in t3 for f in ("y6", "x8"))


def test_script_output_and_files(tables, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert tables.main(["--out", str(tmp_path), "--json"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Table 2.") and "\nTable 3." in out
    assert "(16.2)" in out and "( 6.7)" in out  # the paper's numbers printed beside ours
    assert "single beats coaxial for every pair:" in out and "5-inch beats 4-inch on every frame:" in out
    data = json.loads((tmp_path / "paper_tables.json").read_text())
    assert data["table2"]["5030_2"]["x4"]["paper"] == 16.2 and data["table3"]["5030_2/5030_2"]["y6"]["paper"] is None
    assert (tmp_path / "paper_tables.png").read_bytes()[:4] == b"\x89PNG"
    # with the shipped designs and data, both conclusions of the paper hold
    assert data["conclusions_hold"] is True
