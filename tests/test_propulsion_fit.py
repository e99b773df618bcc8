"""Thrust-stand fitting: synthetic recovery, real data against an independent fit, bad input."""

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import DATA, ROOT

from mjrotor.cli import props
from mjrotor.propulsion.fitting import fit_series
from mjrotor.propulsion.standdata import read_stand_csv

GF = 9.80665e-3
B_TRUE, D_TRUE = 1.2345678e-6, 1.87654321e-8


def run_cli(capsys, *argv):
    rc = props.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def write(tmp_path, name, header, rows):
    p = tmp_path / name
    lines = [",".join(header)] + [",".join(repr(float(v)) if not isinstance(v, str) else v for v in r) for r in rows]
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("form", ["rad_s_newton_torque", "rpm_gf_shaft_power"])
def test_synthetic_recovers_b_and_d(tmp_path, capsys, form):
    rng = np.random.default_rng(5)
    w = rng.uniform(200.0, 2500.0, 40)
    t, q = B_TRUE * w**2, D_TRUE * w**2
    if form == "rad_s_newton_torque":
        p = write(tmp_path, "s.csv", ["omega_rad_s", "thrust_n", "torque_nm"], zip(w, t, q, strict=True))
    else:
        p = write(tmp_path, "s.csv", ["RPM", "Thrust (gf)", "shaft_power_w"], zip(w * 30 / math.pi, t / GF, q * w,
                                                                                 strict=True))
    rc, out, _ = run_cli(capsys, "fit", str(p), "--json")
    assert rc == 0
    (fit,) = json.loads(out)
    assert fit["n_points"] == 40
    assert fit["b"] == pytest.approx(B_TRUE, rel=1e-9)
    assert fit["d"] == pytest.approx(D_TRUE, rel=1e-9)
    assert fit["r2"] == pytest.approx(1.0, abs=1e-12) and fit["r2_d"] == pytest.approx(1.0, abs=1e-12)


def _stand_rows():
    with open(DATA / "thrust_stand_5in.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_real_5inch_data_matches_independent_least_squares(capsys):
    rc, out, _ = run_cli(capsys, "fit", str(DATA / "thrust_stand_5in.csv"), "--json")
    assert rc == 0
    fits = {f["prop"]: f for f in json.loads(out)}
    rows = _stand_rows()
    assert set(fits) == {r["prop"] for r in rows} and len(fits) == 5
    for name, f in fits.items():
        sel = [r for r in rows if r["prop"] == name]
        w = np.array([float(r["rpm"]) for r in sel]) * 2 * np.pi / 60
        t = np.array([float(r["thrust_gf"]) for r in sel]) * GF
        (b_ref,), *_ = np.linalg.lstsq((w**2)[:, None], t, rcond=None)  # independent: numpy's solver
        assert f["n_points"] == len(sel)
        assert f["b"] == pytest.approx(b_ref, rel=1e-12)
        r2 = 1 - np.sum((t - b_ref * w**2) ** 2) / np.sum((t - t.mean()) ** 2)
        assert f["r2"] == pytest.approx(r2, rel=1e-12)
        assert f["d"] is None  # the file has no torque
        # electrical g/W in the 100-200 gf band, from the file's own power column
        band = [float(r["thrust_gf"]) / float(r["elec_power_W"]) for r in sel if 100 <= float(r["thrust_gf"]) < 200]
        (e,) = [e for e in f["efficiency_electrical"] if e["thrust_gf"] == [100.0, 200.0]]
        assert e["n_points"] == len(band) and e["g_per_w"] == pytest.approx(np.mean(band), rel=1e-12)
    # b of the 3-blade 4.5-pitch Cyclone above its 4-pitch sibling: the data's own ordering
    assert fits["Cyclone T5045C"]["b"] > fits["Cyclone T5040C"]["b"]


def test_uiuc_coefficients_with_database_diameter(capsys):
    """C_T/C_P file: the diameter comes from the database entry named by --prop (APC 4.2x4)."""
    rc, out, _ = run_cli(capsys, "fit", str(DATA / "uiuc_apc_4.2x4_static.csv"), "--prop", "4045_2_BN", "--json")
    assert rc == 0
    (f,) = json.loads(out)
    with open(DATA / "uiuc_apc_4.2x4_static.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    n = np.array([float(r["rpm"]) for r in rows]) / 60
    w, D, rho = 2 * np.pi * n, 4.2 * 0.0254, 1.225
    t = np.array([float(r["CT"]) for r in rows]) * rho * n**2 * D**4
    p = np.array([float(r["CP"]) for r in rows]) * rho * n**3 * D**5
    assert f["b"] == pytest.approx(np.linalg.lstsq((w**2)[:, None], t, rcond=None)[0][0], rel=1e-12)
    assert f["d"] == pytest.approx(np.linalg.lstsq((w**3)[:, None], p, rcond=None)[0][0], rel=1e-12)
    assert f["d_from"] == "C_P" and f["n_points"] == len(rows)
    # the fit weights high rpm: its C_T lies within the file's C_T range, near the database mean
    assert min(float(r["CT"]) for r in rows) < f["ct"] < max(float(r["CT"]) for r in rows)
    assert f["ct"] == pytest.approx(0.1292, rel=0.02)


def test_prop_selects_and_text_output(capsys):
    rc, out, _ = run_cli(capsys, "fit", str(DATA / "thrust_stand_5in.csv"), "--prop", "Gemfan 5x4")
    assert rc == 0
    assert out.startswith("Gemfan 5x4:") and "Cyclone" not in out
    assert "R^2" in out and "residuals rms" in out and "electrical efficiency g/W by thrust" in out


def test_plot_written(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    png = tmp_path / "fit.png"
    rc, out, _ = run_cli(capsys, "fit", str(DATA / "thrust_stand_5in.csv"), "--plot", str(png))
    assert rc == 0 and f"wrote {png}" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert [p.name for p in tmp_path.iterdir()] == ["fit.png"]  # no temporary left


@pytest.mark.parametrize(
    "text, words",
    [
        ("rpm,force\n1000,1\n2000,4\n", ["no thrust column", "thrust_gf", "found: rpm, force"]),
        ("thrust_n\n1\n2\n", ["no rotor-speed column", "rpm"]),
        ("rpm,thrust_gf\n1000,10\n2000,abc\n", [":3:", "data row 2", "column 'thrust_gf'", "'abc' is not a number"]),
        ("rpm,thrust_gf\n1000,10\n-2000,40\n", [":3:", "column 'rpm'", "negative"]),
        ("rpm,thrust_gf\n1000,10\n2000,inf\n", [":3:", "not a finite number"]),
        ("rpm,thrust_gf\n1000,10\n2000,\n", [":3:", "empty cell"]),
        ("rpm,thrust_gf\n1000,10\n2000\n", [":3:", "expected 2 fields"]),
        ("", ["empty file"]),
        ("rpm,thrust_gf\n", ["no data rows"]),
        ("rpm,thrust_gf\n0,0\n1000,10\n", ["at least 2 points"]),
        ("prop,rpm,thrust_gf\na,1000,10\na,2000,40\n", ["no rows for propeller 'zz'", "propellers in the file: a"]),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, capsys, text, words):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    extra = ["--prop", "zz"] if "'zz'" in words[0] else []
    rc, out, err = run_cli(capsys, "fit", str(p), *extra)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"error: {p}")
    for w in words:
        assert w in err, err


def test_cli_subprocess_no_traceback(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("rpm,thrust_gf\n1000,10\n-5,3\n")
    r = subprocess.run([sys.executable, "-m", "mjrotor.props", "fit", str(p)], cwd=ROOT, capture_output=True,
                       text=True)  # fmt: skip
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    r = subprocess.run([sys.executable, "-m", "mjrotor.props", "fit", str(tmp_path / "none.csv")], cwd=ROOT,
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and "no such file" in r.stderr


def test_fit_series_in_library():
    (s,) = read_stand_csv(DATA / "thrust_stand_5in.csv", prop="Cyclone T5040C")
    f = fit_series(s)
    assert f.n_points == s.n_points == 225 and f.residual_max >= f.residual_rms > 0
    assert 0.99 < f.r2 < 1.0
