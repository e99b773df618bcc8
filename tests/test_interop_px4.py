"""PX4 import and export: Gamma_B against PX4's own effectiveness matrix, the ULog, round trips.

PX4's effectiveness matrix is written here twice, independently of mjrotor.interop:

* by hand, for two small geometries (the numbers below were worked out on paper from
  moment = CT (p x a) - CT KM a, thrust = CT a, with a the normalised axis, FRD);
* as a transliteration of ``ActuatorEffectivenessRotors::computeEffectivenessMatrix``
  (PX4-Autopilot, src/modules/control_allocator/ActuatorEffectiveness/ActuatorEffectivenessRotors.cpp):
  rows [Mx My Mz Fx Fy Fz], ``moment = ct * position.cross(axis) - ct * km * axis``, ``thrust = ct * axis``,
  the axis normalised first.

mjrotor's Gamma_B (rows Fx Fy Fz Tphi Ttheta Tpsi, FLU, per omega^2) times omega_max^2 must be that
matrix with its rows re-expressed in FLU: Fx, -Fy, -Fz, Mx, -My, -Mz.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjrotor.cli import main as cli
from mjrotor.interop.parameter_files import parse_qgc_parameters
from mjrotor.interop.px4 import from_px4, px4_airframe_yaml, to_px4_init, to_px4_params
from mjrotor.model.airframe import load_airframe, shipped_airframes
from mjrotor.model.cas import cas_matrix

ULOG = Path(__file__).parent / "data" / "px4" / "sample_px4_events_params.ulg"
OMEGA = 1000.0
BODY = {"mass": 1.2, "inertia": [0.02, 0.021, 0.035]}
# rows of mjrotor's Gamma_B from the rows [Mx My Mz Fx Fy Fz] of PX4's effectiveness (FRD -> FLU)
PX4_ROWS_TO_FLU = np.array(
    [
        [0, 0, 0, 1, 0, 0],  # Fx = Fx
        [0, 0, 0, 0, -1, 0],  # Fy = -Fy
        [0, 0, 0, 0, 0, -1],  # Fz = -Fz
        [1, 0, 0, 0, 0, 0],  # Tphi = Mx
        [0, -1, 0, 0, 0, 0],  # Ttheta = -My
        [0, 0, -1, 0, 0, 0],  # Tpsi = -Mz
    ],
    dtype=float,
)


def params_of(rotors: list[tuple], count: int | None = None, airframe: int = 0) -> dict:
    """CA_* parameters of rotors given as (px, py, pz, ax, ay, az, ct, km)."""
    out: dict = {"CA_AIRFRAME": airframe, "CA_ROTOR_COUNT": len(rotors) if count is None else count}
    for i, r in enumerate(rotors):
        for name, value in zip(("PX", "PY", "PZ", "AX", "AY", "AZ", "CT", "KM"), r, strict=True):
            out[f"CA_ROTOR{i}_{name}"] = value
    return out


def px4_effectiveness(params: dict) -> np.ndarray:
    """PX4's computeEffectivenessMatrix, transliterated: 6 x N, rows [Mx My Mz Fx Fy Fz], FRD."""
    n = int(params["CA_ROTOR_COUNT"])
    e = np.zeros((6, n))
    for i in range(n):
        g = {k: float(params[f"CA_ROTOR{i}_{k}"]) for k in ("PX", "PY", "PZ", "AX", "AY", "AZ", "CT", "KM")}
        axis = np.array([g["AX"], g["AY"], g["AZ"]])
        axis /= np.linalg.norm(axis)
        position = np.array([g["PX"], g["PY"], g["PZ"]])
        ct, km = g["CT"], g["KM"]
        e[0:3, i] = ct * np.cross(position, axis) - ct * km * axis
        e[3:6, i] = ct * axis
    return e


def assert_matches_px4(airframe, effectiveness: np.ndarray) -> None:
    got = cas_matrix(airframe) * airframe.omega_max**2
    want = PX4_ROWS_TO_FLU @ effectiveness
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())


# a flat, asymmetric quad (PX4 quad_x order and spins; rotors 1 and 3 off the rotor plane)
FLAT = [
    (0.2, 0.3, 0.0, 0, 0, -1, 5.0, 0.02),
    (-0.2, -0.25, 0.05, 0, 0, -1, 5.0, 0.02),
    (0.2, -0.3, 0.0, 0, 0, -1, 5.0, -0.02),
    (-0.2, 0.25, -0.05, 0, 0, -1, 5.0, -0.02),
]
# by hand: flat axis (0, 0, -1) -> p x a = (-py, px, 0); moment = CT (-py, px, 0) + CT KM (0, 0, 1)
FLAT_BY_HAND = np.array(
    [
        [-1.5, 1.25, 1.5, -1.25],  # Mx = -CT py
        [1.0, -1.0, 1.0, -1.0],  # My = CT px
        [0.1, 0.1, -0.1, -0.1],  # Mz = CT KM
        [0, 0, 0, 0],
        [0, 0, 0, 0],
        [-5.0, -5.0, -5.0, -5.0],  # Fz = -CT
    ]
)
# three tilted rotors, one of them with an axis PX4 has to normalise ((0, -1.2, -1.6) -> (0, -0.6, -0.8))
TILTED = [
    (0.1, 0.0, 0.0, 0.0, 0.6, -0.8, 2.0, 0.05),
    (-0.1, 0.0, 0.0, 0.0, -1.2, -1.6, 2.0, -0.05),
    (0.0, 0.15, -0.02, 0.6, 0.0, -0.8, 3.0, 0.04),
]
# by hand, column by column:
#  1: p x a = (0, 0.08, 0.06); CT(p x a) = (0, 0.16, 0.12); -CT KM a = (0, -0.06, 0.08)
#     -> (0, 0.10, 0.20); F = (0, 1.2, -1.6)
#  2: p x a = (0, -0.08, 0.06) -> (0, -0.16, 0.12); -CT KM a = (0, -0.06, -0.08)
#     -> (0, -0.22, 0.04); F = (0, -1.2, -1.6)
#  3: p x a = (-0.12, -0.012, -0.09) -> (-0.36, -0.036, -0.27); -CT KM a = (-0.072, 0, 0.096)
#     -> (-0.432, -0.036, -0.174); F = (1.8, 0, -2.4)
TILTED_BY_HAND = np.array(
    [
        [0.0, 0.0, -0.432],
        [0.10, -0.22, -0.036],
        [0.20, 0.04, -0.174],
        [0.0, 0.0, 1.8],
        [1.2, -1.2, 0.0],
        [-1.6, -1.6, -2.4],
    ]
)


@pytest.mark.parametrize(
    ("rotors", "by_hand"), [(FLAT, FLAT_BY_HAND), (TILTED, TILTED_BY_HAND)], ids=["flat", "tilted"]
)
def test_gamma_equals_px4_effectiveness_derived_by_hand(rotors, by_hand):
    params = params_of(rotors)
    np.testing.assert_allclose(px4_effectiveness(params), by_hand, rtol=0, atol=1e-12)  # the transliteration agrees
    af = from_px4(params, omega_max=OMEGA, **BODY, allow_infeasible=True)  # geometry only: never flown
    assert_matches_px4(af, by_hand)
    assert np.max(np.abs(cas_matrix(af) * OMEGA**2 - PX4_ROWS_TO_FLU @ by_hand)) < 1e-6


def test_gamma_equals_px4_effectiveness_on_random_geometries():
    rng = np.random.default_rng(7)
    for _ in range(20):
        n = int(rng.integers(1, 13))
        rotors = []
        for i in range(n):
            angle = 2 * np.pi * i / n
            axis = rng.normal(size=3) * 0.3 + np.array([0.0, 0.0, -1.0])
            axis[2] = -abs(axis[2]) - 0.1
            axis *= rng.uniform(0.5, 3.0)  # PX4 normalises; so must the import
            p = (0.3 * np.cos(angle), 0.3 * np.sin(angle), rng.uniform(-0.05, 0.05))
            km = rng.choice([-1, 1]) * rng.uniform(0.005, 0.1)
            rotors.append((*p, *axis, rng.uniform(1.0, 30.0), km))
        params = params_of(rotors)
        af = from_px4(params, omega_max=rng.uniform(300, 3000), **BODY, allow_infeasible=True)  # geometry only
        assert_matches_px4(af, px4_effectiveness(params))


def test_spin_b_d_and_frame_of_an_imported_rotor():
    # PX4: KM > 0 is a CCW rotor; its drag turns the body clockwise seen from above: +Mz in FRD
    params = params_of([(0.3, 0.2, -0.1, 0, 0, -1, 8.0, 0.03), (-0.3, -0.2, 0.1, 0, 0, -1, 8.0, -0.03)])
    af = from_px4(params, omega_max=800.0, **BODY, allow_infeasible=True)  # geometry only: never flown
    assert [r.spin for r in af.rotors] == [-1, 1]  # CCW, CW (P = +1 for CW)
    np.testing.assert_array_equal(af.rotors[0].position, [0.3, -0.2, 0.1])  # FLU = (PX, -PY, -PZ)
    assert af.b[0] == 8.0 / 800.0**2 and af.d[0] == 0.03 * af.b[0]
    gamma = cas_matrix(af)
    assert gamma[5, 0] < 0 < gamma[5, 1]  # the CCW rotor yaws the body clockwise (negative FLU yaw)


def test_ulog_geometry_equals_px4_effectiveness():
    pyulog = pytest.importorskip("pyulog")
    ulog_params = pyulog.ULog(str(ULOG)).initial_parameters  # read here independently of mjrotor
    assert ulog_params["CA_ROTOR_COUNT"] == 4 and ulog_params["CA_AIRFRAME"] == 0
    af = from_px4(ULOG, omega_max=OMEGA, **BODY)
    assert af.n_rotors == 4
    assert_matches_px4(af, px4_effectiveness(ulog_params))
    assert [r.spin for r in af.rotors] == [-1, -1, 1, 1]  # PX4 quad_x: motors 1, 2 CCW; 3, 4 CW
    np.testing.assert_array_equal(af.positions[:, 1], [-0.24500000476837158, 0.1875, 0.24500000476837158, -0.1875])
    assert af.b[0] == 6.5 / OMEGA**2 and af.d[0] == 0.05000000074505806 * 6.5 / OMEGA**2


def test_import_cli_on_the_ulog_writes_a_loadable_commented_airframe(tmp_path):
    pytest.importorskip("pyulog")
    out = tmp_path / "sitl.yaml"
    args = ["import", "px4", str(ULOG), "-o", str(out), "--omega-max", "1000", "--mass", "1.2"]
    res = subprocess.run(
        [sys.executable, "-m", "mjrotor.cli.main", *args, "--inertia", "0.02", "0.021", "0.035"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    text = out.read_text()
    assert "ULog initial parameters" in text and "CA_ROTOR0" in text and "from --omega-max" in text
    assert "Ignored, as PX4 ignores them: CA_ROTOR4..11_*" in text
    af = load_airframe(out)
    assert af.mass == 1.2 and af.omega_max[0] == 1000.0
    np.testing.assert_array_equal(cas_matrix(af), cas_matrix(from_px4(ULOG, omega_max=OMEGA, **BODY)))


def test_what_px4_lacks_comes_from_a_base_airframe(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(
        "mass: 0.9\ninertia: [[0.01, 0.0, 0.001], [0.0, 0.012, 0.0], [0.001, 0.0, 0.02]]\n"
        "layout: quad_x\narm_length: 0.2\n"
        "propulsion: {b: 1.0e-06, d: 1.0e-08, omega_max: 1500.0, motor_time_constant: 0.03}\n"
        "battery: {cells: 4, capacity_mah: 3000}\n"
    )
    params = params_of(FLAT)
    af = from_px4(params, base=base, mass=1.1)  # an option wins over the base
    assert af.mass == 1.1
    assert af.inertia[0, 2] == 0.001 and af.omega_max[0] == 1500.0 and af.time_constants[0] == 0.03
    assert af.battery is not None and af.battery.cells == 4
    assert af.b[0] == 5.0 / 1500.0**2  # PX4's CT, not the base's b
    text = px4_airframe_yaml(params, base=base, mass=1.1)
    assert "mass: 1.1" in text and "from mass=" in text and "from base.yaml" in text
    assert "Not taken from the base airframe (PX4 gives them): layout, arm_length, propulsion.b, propulsion.d" in text


def test_a_named_layout_comes_back_with_its_names_and_levels():
    af = load_airframe("x8")
    back = from_px4(parse_qgc_parameters(to_px4_params(af), "x8.params"), base=af)
    assert [r.name for r in back.rotors] == [r.name for r in af.rotors]
    assert [r.level for r in back.rotors] == [r.level for r in af.rotors]
    assert "mjrotor's layout octa_cox with arm_length 0.1125 m" in px4_airframe_yaml(
        parse_qgc_parameters(to_px4_params(af), "x8.params"), base=af
    )


# ---------------------------------------------------------------------------------------------
# export and round trips


def test_params_file_is_qgroundcontrol_format():
    af = load_airframe("hex_tilted")
    text = to_px4_params(af, vehicle_id=3)
    lines = text.splitlines()
    assert lines[0] == "# Onboard parameters for Vehicle 3"
    assert "# Vehicle-Id Component-Id Name Value Type" in lines
    rows = [ln.split("\t") for ln in lines if not ln.startswith("#")]
    assert all(len(r) == 5 and r[0] == "3" and r[1] == "1" for r in rows)
    values = {r[2]: (r[3], r[4]) for r in rows}
    assert values["CA_AIRFRAME"] == ("0", "6") and values["CA_ROTOR_COUNT"] == ("6", "6")
    for i, rotor in enumerate(af.rotors):
        for k, field in enumerate(("PX", "PY", "PZ")):
            assert float(values[f"CA_ROTOR{i}_{field}"][0]) == rotor.position[k] * (1, -1, -1)[k]
        for k, field in enumerate(("AX", "AY", "AZ")):
            assert float(values[f"CA_ROTOR{i}_{field}"][0]) == rotor.axis[k] * (1, -1, -1)[k]
        assert values[f"CA_ROTOR{i}_AX"][1] == "9"
        p = rotor.propulsion
        assert float(values[f"CA_ROTOR{i}_CT"][0]) == p.b * p.omega_max**2
        assert float(values[f"CA_ROTOR{i}_KM"][0]) == -rotor.spin * p.d / p.b
    assert abs(float(values["CA_ROTOR0_AX"][0])) > 0.3  # the tilt is there
    assert not re.search(r"\de", text.split("Value Type")[1])  # no exponent notation


def _init_parameters(text: str) -> dict:
    out = {}
    for line in text.splitlines():
        m = re.fullmatch(r"param set-default (\w+) (\S+)", line)
        if m:
            out[m.group(1)] = float(m.group(2))
    return out


@pytest.mark.parametrize("name", sorted(shipped_airframes()))
def test_round_trip_through_px4_gives_gamma_back(name, tmp_path):
    af = load_airframe(name)
    gamma = cas_matrix(af)
    path = tmp_path / f"{name}.params"
    path.write_text(to_px4_params(af))
    back = from_px4(path, base=af.source)
    assert np.max(np.abs(cas_matrix(back) - gamma)) <= 1e-12 * np.abs(gamma).max()
    assert back.mass == af.mass and np.array_equal(back.inertia, af.inertia)
    init = _init_parameters(to_px4_init(af))
    assert len(init) == 2 + 8 * af.n_rotors
    back = from_px4(init, base=af)
    assert np.max(np.abs(cas_matrix(back) - gamma)) <= 1e-12 * np.abs(gamma).max()


def test_init_file_is_a_px4_airframe_script():
    text = to_px4_init(load_airframe("h6"))
    lines = text.splitlines()
    assert lines[0] == "#!/bin/sh" and "# @name mjrotor h6" in lines and "# @type Hexarotor x" in lines
    assert ". ${R}etc/init.d/rc.mc_defaults" in lines
    assert "param set-default CA_AIRFRAME 0" in lines and "param set-default CA_ROTOR_COUNT 6" in lines
    km = [v for k, v in _init_parameters(text).items() if k.endswith("_KM")]
    assert np.array_equal(np.sign(km), [-1, 1, -1, 1, 1, -1])  # hex_x: CW, CCW, CW, CCW, CCW, CW; KM < 0 is CW


def test_export_cli_writes_files(tmp_path):
    for args, out in (
        (["export", "px4", "x4"], "x4.params"),
        (["export", "px4", "x4", "--format", "init"], "4999_x4"),
        (["export", "ardupilot", "x4"], "x4.lua"),
    ):
        assert cli.main([*args, "-o", str(tmp_path / out)]) == 0
        assert (tmp_path / out).read_text().strip()
    assert "CA_ROTOR3_KM" in (tmp_path / "x4.params").read_text()
    back = tmp_path / "x4_back.yaml"
    assert cli.main(["import", "px4", str(tmp_path / "x4.params"), "--with", "x4", "-o", str(back)]) == 0
    gamma = cas_matrix(load_airframe("x4"))
    assert np.max(np.abs(cas_matrix(load_airframe(back)) - gamma)) <= 1e-12 * np.abs(gamma).max()


def test_from_px4_is_public():
    import mjrotor

    assert mjrotor.from_px4 is from_px4


# ---------------------------------------------------------------------------------------------
# bad input: one line, exit 2


def _params_text(rotors: list[tuple], count: int | None = None, airframe: int = 0, drop: tuple = ()) -> str:
    rows = [f"1\t1\t{k}\t{v}\t{6 if isinstance(v, int) else 9}" for k, v in params_of(rotors, count, airframe).items()]
    rows = [r for r in rows if r.split("\t")[2] not in drop]
    return "# Onboard parameters for Vehicle 1\n#\n# Vehicle-Id Component-Id Name Value Type\n" + "\n".join(rows) + "\n"


def _fails(capsys, argv: list[str]) -> str:
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


def _quad(km1: float = 0.02) -> list[tuple]:
    return [
        (0.2, 0.3, 0.0, 0.0, 0.0, -1.0, 5.0, 0.02),
        (-0.2, -0.3, 0.0, 0.0, 0.0, -1.0, 5.0, km1),
        (0.2, -0.3, 0.0, 0.0, 0.0, -1.0, 5.0, -0.02),
        (-0.2, 0.3, 0.0, 0.0, 0.0, -1.0, 5.0, -0.02),
    ]


BODY_ARGS = ["--omega-max", "1000", "--mass", "1", "--inertia", "0.01", "0.01", "0.02"]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            _params_text(
                _quad(), drop=tuple(f"CA_ROTOR2_{f}" for f in ("PX", "PY", "PZ", "AX", "AY", "AZ", "CT", "KM"))
            ),
            "bad.params: rotor 2 (PX4 motor 3) is missing: no CA_ROTOR2_* parameters, though CA_ROTOR_COUNT is 4",
        ),
        (_params_text(_quad(), airframe=1), "bad.params:4: CA_AIRFRAME: is 1 (fixed-wing); only multicopters"),
        (_params_text(_quad(km1=0.0)), "bad.params:21: CA_ROTOR1_KM: is 0: the spin is read from the sign of KM"),
        (
            _params_text(_quad(), count=6),
            "bad.params:5: CA_ROTOR_COUNT: is 6 but the parameters describe only rotors 0-3",
        ),
        (
            _params_text(_quad(), drop=("CA_ROTOR3_KM",)),
            "bad.params: rotor 3 (PX4 motor 4): missing CA_ROTOR3_KM",
        ),
        ("# header\n1\t1\tCA_ROTOR0_PX\n", "bad.params:2: expected 5 tab-separated columns"),
        ("1\t1\tCA_ROTOR0_PX\tabc\t9\n", "bad.params:1: CA_ROTOR0_PX: value 'abc' is not a number"),
        ("1\t1\tCA_ROTOR_COUNT\t4.5\t6\n", "bad.params:1: CA_ROTOR_COUNT: value '4.5' is not a whole number"),
        ("# nothing but comments\n", "bad.params: no parameter lines"),
        ("1\t1\tMPC_XY_VEL_MAX\t12.0\t9\n", "bad.params: no CA_ parameters"),
        (
            _params_text([(0.2, 0.3, 0.0, 0.0, 0.0, 1.0, 5.0, 0.02)]),
            "bad.params:11: CA_ROTOR0_AZ: the thrust axis (0, 0, 1) does not point up",
        ),
    ],
    ids=[
        "missing-rotor",
        "not-multicopter",
        "km-zero",
        "count-disagrees",
        "missing-field",
        "malformed-line",
        "not-a-number",
        "not-whole",
        "no-parameters",
        "no-ca",
        "axis-down",
    ],  # fmt: skip
)
def test_bad_parameter_files_fail_with_one_line(tmp_path, capsys, monkeypatch, text, expected):
    monkeypatch.chdir(tmp_path)
    Path("bad.params").write_text(text)
    line = _fails(capsys, ["import", "px4", "bad.params", *BODY_ARGS])
    assert expected in line, line


def test_missing_file_mass_and_base_fail_with_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert "error: nope.params: no such file" == _fails(capsys, ["import", "px4", "nope.params", *BODY_ARGS])
    Path("q.params").write_text(_params_text(_quad()))
    line = _fails(capsys, ["import", "px4", "q.params", "--omega-max", "900"])
    assert line == (
        "error: q.params: PX4's parameters do not hold mass, inertia; give --mass, --inertia, "
        "or --with an airframe YAML that has them"
    )
    Path("base.yaml").write_text("mass: 1.0\ninertia: [0.01, 0.01, 0.015]\npropulsion: {omega_max: -5.0}\n")
    line = _fails(capsys, ["import", "px4", "q.params", "--with", "base.yaml"])
    assert "base.yaml:3: propulsion.omega_max: expected a speed > 0 in rad/s, got -5.0" in line
    Path("base.yaml").write_text(
        "mass: 1.0\ninertia: [0.01, 0.01, 0.015]\npropulsion: {omega_max: 900.0}\nbattery: {cells: 0}\n"
    )
    line = _fails(capsys, ["import", "px4", "q.params", "--with", "base.yaml"])
    assert line.startswith("error: base.yaml:4: battery.cells:"), line
    line = _fails(
        capsys, ["import", "px4", "q.params", "--omega-max", "900", "--mass", "1", "--inertia", "1", "1", "3"]
    )
    assert "--inertia: " in line and "triangle inequality" in line
    Path("x.ulg").write_text("not a log")
    assert "x.ulg: not a ULog file" in _fails(capsys, ["import", "px4", "x.ulg", *BODY_ARGS])
    assert "no-such-frame" in _fails(capsys, ["export", "px4", "no-such-frame"])
    assert "is a directory" in _fails(capsys, ["export", "px4", "x4", "-o", str(tmp_path)])


def test_ulog_without_ca_parameters_fails_with_one_line(tmp_path, capsys):
    pyulog = pytest.importorskip("pyulog")
    ulog = pyulog.ULog(str(ULOG))
    for name in [n for n in ulog.initial_parameters if n.startswith("CA_")]:
        del ulog.initial_parameters[name]
    old = tmp_path / "old_px4.ulg"
    ulog.write_ulog(str(old))
    line = _fails(capsys, ["import", "px4", str(old), *BODY_ARGS])
    assert f"{old}: no CA_ parameters (CA_AIRFRAME, CA_ROTOR_COUNT, CA_ROTORn_*)" in line
    assert "older than v1.13" in line
