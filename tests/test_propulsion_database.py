"""The propeller database: every Table 1 propeller, b and d from C_T and C_P, provenance, scaling."""

import csv
import math

import numpy as np
import pytest
from conftest import DATA

from mjrotor.propulsion import get_propeller, load_database, propeller_coefficients, propeller_names
from mjrotor.util.errors import InputError

TABLE_1 = [
    "4040_2", "4045_2_BN", "4045_3", "4045_3_BN", "5030_2", "5030_3",
    "5040_2", "5040_3", "5040_4", "5040_6", "5046_2_BN", "5050_3_BN",
]  # fmt: skip
RHO = 1.225


def test_every_table_1_propeller_with_provenance():
    assert sorted(propeller_names()) == sorted(TABLE_1)
    for name in TABLE_1:
        p = get_propeller(name)
        assert p.stands_in_for and p.method and p.quality and p.citation, name
        nominal = p.nominal
        assert nominal is not None and nominal[2] == p.blades, name  # blade count as in the label
        assert abs(p.diameter / 0.0254 - nominal[0]) <= 0.35, name  # stand-in of nearly the same size


def test_b_d_from_ct_cp():
    """b = C_T rho D^4 / (4 pi^2), d = C_P rho D^5 / (8 pi^3), computed here from the 5030_2 numbers."""
    D = 5.0 * 0.0254
    b, d = propeller_coefficients("5030_2")
    assert b == pytest.approx(0.1157 * RHO * D**4 / (4 * math.pi**2), rel=1e-14)
    assert d == pytest.approx(0.0471 * RHO * D**5 / (8 * math.pi**3), rel=1e-14)
    # and the reference file's own (rounded) b, d for that row: 9.336e-07, 7.680e-09
    assert b == pytest.approx(9.336e-07, rel=1e-3) and d == pytest.approx(7.680e-09, rel=1e-3)


def _candidates():
    with open(DATA / "propeller_candidates.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_measured_entries_are_reference_rows():
    """Every entry not derived by scaling is a row of propeller_candidates.csv (size, blades, C_T, C_P)."""
    rows = _candidates()
    for p in load_database().propellers.values():
        if p.derived_by_scaling:
            continue
        hits = [
            r for r in rows
            if r["CP"] and int(r["blades"]) == p.blades
            and float(r["D_in"]) == pytest.approx(p.diameter / 0.0254, abs=1e-9)
            and float(r["P_in"]) == pytest.approx(p.pitch / 0.0254, abs=0.01)
            and float(r["CT"]) == p.ct and float(r["CP"]) == p.cp
        ]  # fmt: skip
        assert len(hits) == 1, p.name
        assert hits[0]["prop"].split(" (")[0].replace("UIUC ", "").split()[0].lower() in p.stands_in_for.lower()


def test_4045_2_bn_is_the_uiuc_static_mean():
    """The 4045_2_BN stand-in (APC 4.2x4) is the mean C_T, C_P of the UIUC static rows >= 4000 rpm."""
    with open(DATA / "uiuc_apc_4.2x4_static.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["rpm"]) >= 4000]
    p = get_propeller("4045_2_BN")
    assert np.mean([float(r["CT"]) for r in rows]) == pytest.approx(p.ct, abs=5e-5)
    assert np.mean([float(r["CP"]) for r in rows]) == pytest.approx(p.cp, abs=5e-5)


def _scaling_rows():
    with open(DATA / "blade_count_scaling.csv", newline="") as fh:
        return [(r["family"], int(r["blades"]), float(r["CT_ratio_vs_2blade"]), float(r["CP_ratio_vs_2blade"]))
                for r in csv.DictReader(fh)]  # fmt: skip


def test_blade_count_scaled_entries():
    rows = _scaling_rows()
    assert list(load_database().scaling.rows) == rows  # the database holds the reference table
    base, p3 = get_propeller("4045_2_BN"), get_propeller("4045_3_BN")
    assert p3.derived_by_scaling and p3.scaled_from == "4045_2_BN" and "scal" in p3.quality
    ct3 = np.mean([r[2] for r in rows if r[1] == 3])
    cp3 = np.mean([r[3] for r in rows if r[1] == 3])
    assert p3.ct == pytest.approx(base.ct * ct3, rel=1e-12) and p3.cp == pytest.approx(base.cp * cp3, rel=1e-12)
    assert p3.diameter == base.diameter
    # 6 blades: power law (B/2)^k fitted through the origin in log space, computed independently
    x = np.log([r[1] / 2 for r in rows])
    kt = np.linalg.lstsq(x[:, None], np.log([r[2] for r in rows]), rcond=None)[0][0]
    kp = np.linalg.lstsq(x[:, None], np.log([r[3] for r in rows]), rcond=None)[0][0]
    p6, b2 = get_propeller("5040_6"), get_propeller("5040_2")
    assert p6.derived_by_scaling and p6.blades == 6
    assert p6.ct == pytest.approx(b2.ct * 3**kt, rel=1e-12) and p6.cp == pytest.approx(b2.cp * 3**kp, rel=1e-12)
    assert all(not get_propeller(n).derived_by_scaling for n in TABLE_1 if n not in ("4045_3_BN", "5040_6"))


def test_lookup_is_forgiving_and_unknown_names_say_what_is_known():
    assert get_propeller("4045_2_bn").name == "4045_2_BN"
    assert get_propeller(50302).name == "5030_2"  # YAML reads an unquoted 5030_2 as 50302
    with pytest.raises(KeyError) as info:
        get_propeller("5030-2")
    msg = info.value.args[0]
    assert "did you mean '5030_2'" in msg and "5050_3_BN" in msg


def test_bad_database_file_names_file_line_field(tmp_path):
    text = (DATA.parent.parent / "assets" / "propellers.yaml").read_text()
    bad = tmp_path / "props.yaml"
    bad.write_text(text.replace("ct: 0.1157", "ct: fast", 1))
    with pytest.raises(InputError) as info:
        load_database(bad)
    msg = str(info.value)
    assert str(bad) in msg and "propellers.5030_2.ct" in msg and "positive number" in msg
    line = next(i for i, t in enumerate(bad.read_text().splitlines(), 1) if "ct: fast" in t)
    assert f":{line}:" in msg
