"""Bounded work and compile-ready specs for any input (the reproducers of the reliability issue).

Each case asserts its one-line message: file:line: field.path: what was expected.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import mujoco
import numpy as np
import pytest
from conftest import ROOT

import mjrotor
from mjrotor import AirframeError
from mjrotor.control.refspec import load_reference
from mjrotor.model.airframe import parse_airframe_text
from mjrotor.model.mjcf import compile_mjcf, to_mjcf
from mjrotor.propulsion.standdata import MAX_CSV_ROWS, read_stand_csv
from mjrotor.sweep import SweepError, expand, load_sweep
from mjrotor.util import yamlsafe
from mjrotor.util.errors import InputError
from mjrotor.util.yamlio import SpecError, load_yaml

BASE = """\
name: t
mass: 0.5
inertia: [1.0e-3, 1.0e-3, 2.0e-3]
propulsion: {b: 1.0e-6, d: 1.0e-8, omega_max: 2000}
"""
QUAD = BASE + "layout: quad_x\narm_length: 0.1\n"


def rotors(*items: str) -> str:
    return BASE + "rotors:\n" + "".join(f"  - {item}\n" for item in items)


def message(tmp_path, text: str) -> str:
    p = tmp_path / "af.yaml"
    p.write_text(text)
    with pytest.raises(AirframeError) as info:
        mjrotor.load_airframe(p)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(p) + ":"), msg
    return msg[len(str(p)) :]


def alias_bomb(levels: int = 9) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# YAML: size, nesting, aliases, integers


# The time bounds below are CPU time (time.process_time): a refusal that does bounded work stays
# under them whatever the machine's load (wall-clock bounds failed under a load of 12).


def test_alias_bomb_refused_in_milliseconds(tmp_path):
    bomb = alias_bomb()
    assert len(bomb) < 1600  # the 1.5 kB bomb: 9^9 = 387 million strings expanded
    t0 = time.process_time()
    msg = message(tmp_path, bomb)
    elapsed = time.process_time() - t0
    assert elapsed < 0.5, elapsed
    assert msg.startswith(":7: refused: the document expands to more than 1,000,000 values"), msg
    ref = tmp_path / "ref.yaml"
    ref.write_text(bomb)
    with pytest.raises(InputError, match=r"ref.yaml:7: refused: the document expands"):
        load_reference(ref, (0, 0, 1))
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(bomb)
    with pytest.raises(SweepError, match=r"sweep.yaml:7: refused: the document expands"):
        load_sweep(sweep)


@pytest.mark.parametrize("composer", ["libyaml", "python"])
def test_deep_nesting_is_a_clear_error(tmp_path, monkeypatch, composer):
    if composer == "python":
        monkeypatch.setattr(yamlsafe, "COMPOSER", yamlsafe.Loader)
    flow = "a: " + "[" * 1000 + "]" * 1000 + "\n"
    block = "".join("  " * i + f"k{i}:\n" for i in range(1000)) + "  " * 1000 + "x: 1\n"
    shallow = "a: " + "[" * 100 + "]" * 100 + "\n"  # over mjrotor's 64, under libyaml's 1000
    for text in (flow, block, shallow):
        assert f"refused: nested deeper than {yamlsafe.MAX_DEPTH} levels" in message(tmp_path, text)
    ref = tmp_path / "ref.yaml"
    ref.write_text(flow)
    with pytest.raises(InputError, match="refused: nested deeper than 64 levels"):
        load_reference(ref, (0, 0, 1))
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(block)
    with pytest.raises(SweepError, match="refused: nested deeper than 64 levels"):
        load_sweep(sweep)


def test_file_size_limit(tmp_path, monkeypatch):
    monkeypatch.setenv("MJROTOR_YAML_MAX_BYTES", "1000")
    assert message(tmp_path, QUAD + "#" * 1000 + "\n") == (
        ": refused: the file is larger than the limit of 1,000 bytes (MJROTOR_YAML_MAX_BYTES)"
    )
    with pytest.raises(SpecError, match="over the limit of 1,000"):
        load_yaml("x" * 1001)


@pytest.mark.parametrize("name, default", [("MJROTOR_YAML_MAX_BYTES", "8,388,608"),
                                           ("MJROTOR_YAML_MAX_NODES", "1,000,000")])
@pytest.mark.parametrize("value", ["abc", "0", "-3", "1.5", "1e999", "nan"])
def test_a_bad_yaml_limit_in_the_environment_is_named(monkeypatch, name, default, value):
    monkeypatch.setenv(name, value)
    with pytest.raises(InputError) as info:
        load_yaml("a: 1\n")
    assert str(info.value) == f"{name}={value!r}: expected a whole number >= 1 (unset: {default})"


def test_a_bad_rotor_or_sweep_limit_in_the_environment_is_named(monkeypatch, tmp_path):
    monkeypatch.setenv("MJROTOR_MAX_ROTORS", "many")
    with pytest.raises(AirframeError) as info:
        parse_airframe_text(_many_rotors(4), source="big.yaml")
    assert str(info.value) == ("big.yaml:5: rotors: MJROTOR_MAX_ROTORS='many': expected a whole number >= 1 "
                               "(unset: 256)")
    monkeypatch.setenv("MJROTOR_MAX_SWEEP_RUNS", "0")
    spec = tmp_path / "sweep.yaml"
    spec.write_text("airframes: [x4]\nscenarios: [hover]\n")
    with pytest.raises(InputError) as sweep_info:
        expand(load_sweep(spec))
    assert str(sweep_info.value) == "MJROTOR_MAX_SWEEP_RUNS='0': expected a whole number >= 1 (unset: 100,000)"
    monkeypatch.setenv("MJROTOR_MAX_SWEEP_RUNS", "1e1")  # a whole number in any notation float() reads
    assert len(expand(load_sweep(spec))) == 1


def test_huge_integers(tmp_path):
    assert message(tmp_path, QUAD.replace("mass: 0.5", "mass: " + "9" * 330)) == (
        ":2: mass: expected a positive number (kg), got an integer of 330 digits, too large for a number"
    )
    assert message(tmp_path, QUAD.replace("mass: 0.5", "mass: " + "9" * 5000)) == (
        ":2: refused: an integer of 5000 digits is too large"
    )
    with pytest.raises(AirframeError, match="mass: expected a positive number \\(kg\\), got an integer of 401 digits"):
        mjrotor.parse_airframe({**mjrotor.load_airframe("x4").spec, "mass": 10**400})


# ---------------------------------------------------------------------------------------------
# numbers


def test_omega_max_1e155_and_other_huge_numbers(tmp_path):
    assert message(tmp_path, QUAD.replace("omega_max: 2000", "omega_max: 1e155")) == (
        ":4: propulsion.omega_max: expected a positive number (rad/s) of at most 100000, got 1e+155"
    )
    assert message(tmp_path, QUAD.replace("arm_length: 0.1", "arm_length: 1e300")) == (
        ":6: arm_length: expected a positive number (m, rotor centre to COG) of at most 1000, got 1e+300"
    )
    assert message(tmp_path, QUAD.replace("mass: 0.5", "mass: .inf")) == (
        ":2: mass: expected a positive number (kg), got a non-finite number (inf)"
    )


def test_timestep_bounds_steps_per_second(tmp_path):
    assert message(tmp_path, QUAD + "simulation: {timestep: 1e-8}\n").startswith(
        ":7: simulation.timestep: expected a timestep in [1e-06, 0.1] s, got 1e-08"
    )


# ---------------------------------------------------------------------------------------------
# what MuJoCo's compiler would refuse, refused first with the field path


def test_mass_below_mujocos_minimum(tmp_path):
    assert message(tmp_path, QUAD.replace("mass: 0.5", "mass: 1e-16")) == (
        ":2: mass: expected a positive number (kg) of at least 1e-15, got 1e-16 (MuJoCo's minimum mass is mjMINVAL)"
    )


def test_inertia_below_mujocos_minimum(tmp_path):
    text = QUAD.replace("[1.0e-3, 1.0e-3, 2.0e-3]", "[1e-16, 1e-16, 1.5e-16]")
    assert message(tmp_path, text) == (
        ":3: inertia: principal moments [1e-16, 1e-16, 1.5e-16] kg m^2: each must be at least 1e-15 "
        "(MuJoCo's minimum inertia, mjMINVAL)"
    )


def test_full_inertia_not_positive_definite(tmp_path):
    text = QUAD.replace("[1.0e-3, 1.0e-3, 2.0e-3]", "[[1.0e-3, 2.0e-3, 0], [2.0e-3, 1.0e-3, 0], [0, 0, 2.0e-3]]")
    expected = ":3: inertia: must be positive definite (principal moments [-0.001, 0.002, 0.003])"
    assert message(tmp_path, text) == expected


def _rotated(diag, seed):
    r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))[0]
    m = r @ np.diag(diag) @ r.T
    return 0.5 * (m + m.T)  # exactly symmetric, as mjrotor makes it


def test_full_inertia_on_the_triangle_edge_that_mujoco_refuses(tmp_path):
    """A rotated flat body (I3 = I1 + I2) that MuJoCo's own eigen-decomposition rounds below
    the triangle inequality: refused by mjrotor with the field path, not by the compiler."""
    from mjrotor.model.schema.common import mujoco_accepts_inertia

    refused = next(m for m in (_rotated([1.0, 1.3, 2.3], s) for s in range(50)) if not mujoco_accepts_inertia(m))
    text = QUAD.replace("[1.0e-3, 1.0e-3, 2.0e-3]", str([[float(v) for v in row] for row in refused]))
    assert message(tmp_path, text).startswith(
        ":3: inertia: principal moments [1, 1.3, 2.3] lie on the edge of the triangle inequality I1 + I2 >= I3 and "
        "MuJoCo's compiler refuses the tensor by rounding"
    )
    accepted = _rotated([1.0, 1.3, 2.2], 0)  # inside the inequality: compiles
    af = mjrotor.parse_airframe({**mjrotor.load_airframe("x4").spec, "inertia": accepted.tolist()})
    assert mjrotor.build_model(af).nbody == 2


def test_diagonal_flat_plate_is_balanced_to_compile(tmp_path):
    p = tmp_path / "af.yaml"
    p.write_text(QUAD.replace("[1.0e-3, 1.0e-3, 2.0e-3]", "[5.0e-4, 6.0e-4, 1.1e-3]"))
    af = mjrotor.load_airframe(p)
    assert 5e-4 + 6e-4 < 1.1e-3  # in floating point: MuJoCo would refuse the numbers as written
    assert af.inertia[2, 2] == 5e-4 + 6e-4 and abs(af.inertia[2, 2] - 1.1e-3) < 1e-18
    assert sorted(mjrotor.build_model(af).body_inertia[1]) == sorted(np.diag(af.inertia))


def test_duplicate_rotor_names(tmp_path):
    assert message(tmp_path, rotors("{name: a, angle_deg: 0, arm: 0.1, spin: cw}",
                                    "{name: a, angle_deg: 90, arm: 0.1, spin: ccw}")) == (
        ":7: rotors[1].name: repeated rotor name 'a' (rotors[0] has it); rotor names must differ"
    )
    assert message(tmp_path, rotors("{name: rotor2, angle_deg: 0, arm: 0.1, spin: cw}",
                                    "{angle_deg: 90, arm: 0.1, spin: ccw}")) == (
        ":7: rotors[1]: repeated rotor name 'rotor2' (rotors[0] has it); rotor names must differ"
    )
    assert message(tmp_path, rotors("{angle_deg: 0, arm: 0.1, spin: cw}",
                                    "{name: rotor1, angle_deg: 90, arm: 0.1, spin: ccw}")) == (
        ":7: rotors[1].name: repeated rotor name 'rotor1' (rotors[0] has it by default); rotor names must differ"
    )


@pytest.mark.parametrize("bad", ['a"b', "a&b", "a]]>", "a\x00b", "a b", "x" * 65])
def test_names_outside_the_safe_set(tmp_path, bad):
    msg = message(tmp_path, rotors(f"{{name: {json.dumps(bad)}, angle_deg: 0, arm: 0.1, spin: cw}}"))
    assert msg.startswith(
        ":6: rotors[0].name: expected a string (letters, digits, _ - . only, at most 64 characters, not starting "
        "with - or .), got the string"
    ), msg


def test_zero_length_arm_and_rotors_on_the_centre_line_compile(tmp_path):
    p = tmp_path / "af.yaml"
    p.write_text(rotors("{position: [0, 0, 0.05], spin: cw}", "{position: [0, 0, -0.05], spin: ccw}",
                        "{position: [2.0e-6, 0, 0], spin: cw}", "{angle_deg: 90, arm: 0.1, spin: ccw}"))
    model = mjrotor.build_model(mjrotor.load_airframe(p, allow_infeasible=True))  # compiled, not flown
    assert model.nu == 4 and np.all(model.geom_size[:, 0] > 0)
    p.write_text(rotors("{position: [0, 0, 0.05], spin: cw}", "{position: [0, 0, -0.05], spin: ccw}"))
    assert mjrotor.build_model(mjrotor.load_airframe(p, allow_infeasible=True)).nu == 2


def test_compiler_refusal_is_an_airframe_error_naming_the_file():
    af = mjrotor.load_airframe("x4")
    bad = to_mjcf(af).replace("<actuator>", '<actuator><general name="x" site="no_such_site"/>')
    with pytest.raises(AirframeError) as info:
        compile_mjcf(bad, af)
    assert str(info.value).startswith(f"{af.source}: MuJoCo's compiler refuses the model: ")
    assert "\n" not in str(info.value)


def test_battery_without_capacity_is_a_message_not_an_assertion(tmp_path):
    assert message(tmp_path, QUAD + "battery: {cells: 3}\n") == (
        ":7: battery.capacity_mah: missing; expected a positive number (mAh)"
    )


# ---------------------------------------------------------------------------------------------
# scale: the number of rotors


def _many_rotors(n: int) -> str:
    rows = "".join(
        f"  - {{angle_deg: {360.0 * i / n!r}, arm: {1.0 + (i % 7) * 0.1}, spin: {'cw' if i % 2 else 'ccw'}}}\n"
        for i in range(n)
    )
    return "name: big\nmass: 50.0\ninertia: [20.0, 20.0, 40.0]\npropulsion: {b: 1.0e-6, d: 1.0e-8, omega_max: 2000}\n" \
        f"rotors:\n{rows}"


def test_rotor_limit_refuses_quickly():
    text = _many_rotors(10_000)
    t0 = time.process_time()
    with pytest.raises(AirframeError) as info:
        parse_airframe_text(text, source="big.yaml")
    assert time.process_time() - t0 < 5.0
    assert str(info.value) == (
        "big.yaml:5: rotors: 10000 rotors: at most 256 are allowed (MJROTOR_MAX_ROTORS raises the limit)"
    )


def _best_load_and_mjcf(text: str, repeat: int) -> tuple[float, int, int]:
    best, n, generals = float("inf"), 0, 0
    for _ in range(repeat):
        t0 = time.process_time()  # CPU time: waiting for a core on a loaded machine does not count
        af = parse_airframe_text(text, source="big.yaml")
        xml = to_mjcf(af)
        best = min(best, time.process_time() - t0)
        n, generals = af.n_rotors, xml.count("<general ")
    return best, n, generals


def test_ten_thousand_rotors_load_and_write_mjcf_in_linear_time(monkeypatch):
    """Linear, not a wall-clock figure: 10x the rotors costs under 15x the time, both measured here in
    CPU time, best of a few, so a loaded machine slows neither. Linear work measured 7.5x-11.9x (nine
    runs at load averages 1.9-3.6 on 2 cores); what this fails: the MJCF writer walking MuJoCo's lists of the
    body's children (quadratic) and the garbage collector's full collections during the load gave
    16.8x-19.8x, a quadratic step 100x (128 s to load 10,000 rotors). The absolute figure (10,000
    rotors in under 5 s) is scripts/bench_rotors.py's (docs/running.md)."""
    monkeypatch.setenv("MJROTOR_MAX_ROTORS", "10000")
    small, n_small, g_small = _best_load_and_mjcf(_many_rotors(1_000), repeat=3)
    large, n_large, g_large = _best_load_and_mjcf(_many_rotors(10_000), repeat=2)
    assert (n_small, g_small, n_large, g_large) == (1_000, 1_000, 10_000, 10_000)
    assert large / small < 15.0, (small, large)  # linear: ~10x; quadratic: ~100x


def test_rotors_at_the_same_place_found_among_many(monkeypatch):
    monkeypatch.setenv("MJROTOR_MAX_ROTORS", "5000")
    text = _many_rotors(4000) + "  - {angle_deg: 0.0, arm: 1.0, spin: cw}\n"
    with pytest.raises(AirframeError, match=r"rotors\[4000\].position: rotors 1 \(rotor1\) and 4001 \(rotor4001\) "
                                            r"are at the same place"):
        parse_airframe_text(text, source="big.yaml")


# ---------------------------------------------------------------------------------------------
# sweep specs: a file that is not a spec is quoted only in a short excerpt


def test_sweep_naming_a_system_file_quotes_a_short_excerpt(tmp_path):
    spec = tmp_path / "sweep.yaml"
    spec.write_text("airframes: [/etc/passwd]\nscenarios: [hover]\n")
    with pytest.raises(SweepError) as info:
        expand(load_sweep(spec))
    msg = str(info.value)
    assert msg.startswith(f"{spec}:1: airframes[0]: airframe '/etc/passwd' is invalid: /etc/passwd: expected a "
                          "mapping of airframe fields"), msg
    assert "\n" not in msg and len(msg) < len(str(spec)) + 220, msg


def test_sweep_name_cannot_name_a_path(tmp_path):
    for name in ("/abs/dir", "../../../../x", ".hidden"):
        spec = tmp_path / "sweep.yaml"
        spec.write_text(f"name: '{name}'\nairframes: [x4]\nscenarios: [hover]\n")
        with pytest.raises(SweepError, match=r"sweep.yaml:1: name: expected a string \(letters, digits"):
            load_sweep(spec)


# ---------------------------------------------------------------------------------------------
# CSV thrust-stand files and the props command line


def test_csv_row_limit(tmp_path):
    p = tmp_path / "stand.csv"
    p.write_text("rpm,thrust_n\n" + "1000,0.1\n" * (MAX_CSV_ROWS + 1))
    t0 = time.process_time()
    with pytest.raises(InputError, match=rf"stand.csv:{MAX_CSV_ROWS + 2}: refused: more than 200,000 data rows"):
        read_stand_csv(p)
    assert time.process_time() - t0 < 5.0


def test_csv_size_limit(tmp_path, monkeypatch):
    from mjrotor.propulsion import standdata

    monkeypatch.setattr(standdata, "MAX_CSV_BYTES", 100)
    p = tmp_path / "stand.csv"
    p.write_text("rpm,thrust_n\n" + "1000,0.1\n" * 20)
    with pytest.raises(InputError, match="stand.csv: refused: the file is larger than the limit of 100 bytes"):
        read_stand_csv(p)


@pytest.mark.parametrize("value", ["1e-300", "1e300", "nan", "0"])
def test_props_fit_diameter_bounds(value):
    r = subprocess.run(
        [sys.executable, "-m", "mjrotor.props", "fit", str(ROOT / "tests/data/thrust_stand_5in.csv"),
         "--diameter-in", value], cwd=ROOT, capture_output=True, text=True, timeout=60,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert f"argument --diameter-in: expected a propeller diameter (inches) in [0.1, 1000], got '{value}'" in r.stderr


def test_mujoco_minimum_is_what_the_compiler_uses():
    from mjrotor.model.schema.limits import MJ_MINVAL

    xml = '<mujoco><worldbody><body><freejoint/><inertial pos="0 0 0" mass="{}" diaginertia="1 1 1"/></body>' \
        "</worldbody></mujoco>"
    mujoco.MjModel.from_xml_string(xml.format(repr(MJ_MINVAL)))
    with pytest.raises(ValueError, match="mjMINVAL"):
        mujoco.MjModel.from_xml_string(xml.format(repr(MJ_MINVAL / 2)))


# ---------------------------------------------------------------------------------------------
# what the long fuzz campaign (scripts/fuzz.py) found: one-line messages, short excerpts


def test_control_character_in_yaml_is_one_line_with_its_line(tmp_path):
    assert message(tmp_path, QUAD.replace("name: t", "name: t\x00")) == (
        ":1: not valid YAML: character #x0000 is not allowed in YAML (control characters are not allowed)"
    )
    assert message(tmp_path, QUAD + "description: a\x9db\n").startswith(
        ":7: not valid YAML: character #x009d is not allowed in YAML"
    )


@pytest.mark.parametrize("key, where", [("layout: quad_x", "layout"), ("omega_max: 2000", "propulsion.omega_max")])
def test_a_long_unknown_name_is_quoted_as_an_excerpt(tmp_path, key, where):
    long = "a" * 5000
    if where == "layout":
        text = QUAD.replace(key, f"layout: {long}")
    else:
        text = QUAD.replace(key, f"omega_max: 2000, propeller: {long}").replace("b: 1.0e-6, d: 1.0e-8, ", "")
    msg = message(tmp_path, text)
    shown = "'" + "a" * 56 + "..."  # the first 60 characters of the name's repr
    head = {"layout": f":5: layout: unknown layout {shown}; expected one of quad_x, quad_plus, hex_x",
            "propulsion.omega_max": f":4: propulsion.propeller: unknown propeller {shown}; known propellers: 4040_2, "}
    assert msg.startswith(head[where]) and len(msg) < 400, msg


def test_huge_full_inertia_refused_before_it_overflows(tmp_path):
    import warnings

    text = QUAD.replace("[1.0e-3, 1.0e-3, 2.0e-3]", "[[1.0e+308, 1.0e+308, 0], [1.0e+308, 1.0e+308, 0], [0, 0, 1]]")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no 'overflow encountered in add'
        msg = message(tmp_path, text)
    assert msg == ":3: inertia: expected moments of inertia of at most 1e+06 kg m^2, got an entry of 1e+308", msg


def test_duration_of_a_million_seconds_refused_before_flying(capsys):
    from mjrotor.cli import run

    assert run.main(["h6", "--duration", "1e6", "--no-record"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("error: a flight of 1e+06 s at a timestep of 0.001 s is 1e+09 physics steps, more than the 1e+08 "
                   "one run may take; shorten the duration or lengthen the timestep")


def test_name_of_300_characters_refused_before_flying(capsys, tmp_path):
    from mjrotor.cli import run

    assert run.main(["x4", "--duration", "0.05", "--name", "n" * 300, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: --name '{'n' * 56}...: 300 bytes, at most 200 (a file name: the file system allows 255 "
                   "bytes, with room for the .rrd suffix and the temporary file's)"], err
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------------------------
# sweep output folders and sizes


TINY_SWEEP = "name: t\nairframes: [x4]\nscenarios: [{name: hover, duration: 0.05}]\n"


def sweep_error(capsys, *argv: str) -> str:
    from mjrotor.cli import sweep

    code = sweep.main([*argv, "-q", "--no-plot"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, (code, err)
    return err[0]


def test_sweep_out_naming_a_file(tmp_path, capsys):
    spec = tmp_path / "s.yaml"
    spec.write_text(TINY_SWEEP)
    (tmp_path / "afile").write_text("x")
    assert sweep_error(capsys, str(spec), "--out", str(tmp_path / "afile")) == (
        f"error: --out {tmp_path / 'afile'}: exists and is not a directory"
    )


def test_sweep_out_under_proc(tmp_path, capsys):
    spec = tmp_path / "s.yaml"
    spec.write_text(TINY_SWEEP)
    assert sweep_error(capsys, str(spec), "--out", "/proc/mjrotor/out") == (
        "error: --out /proc/mjrotor/out: cannot write there (No such file or directory)"
    )


def _read_only(folder, monkeypatch):
    """A folder nothing can be written to: chmod 555, or (as root, whom permissions do not stop)
    the same refusal injected where the probe file is created."""
    import errno
    import os

    from mjrotor.util import outdir

    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        return

    def refuse(*args, dir=None, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", str(dir))

    monkeypatch.setattr(outdir.tempfile, "mkstemp", refuse)


def test_read_only_out_folder_for_a_sweep_and_a_run(tmp_path, capsys, monkeypatch):
    from mjrotor.cli import run

    spec = tmp_path / "s.yaml"
    spec.write_text(TINY_SWEEP)
    ro = tmp_path / "ro"
    _read_only(ro, monkeypatch)
    refused = f"error: --out {ro}: cannot write there (Permission denied)"
    assert sweep_error(capsys, str(spec), "--out", str(ro)) == refused
    assert run.main(["x4", "--duration", "0.05", "--out", str(ro)]) == 2
    assert capsys.readouterr().err.strip() == refused
    assert list(ro.iterdir()) == []


def test_a_million_point_grid_is_refused_at_once(tmp_path, capsys):
    values = ", ".join(str(0.5 + i * 1e-4) for i in range(1000))
    spec = tmp_path / "big.yaml"
    spec.write_text(f"name: big\nairframes: [x4]\nfields:\n  mass: [{values}]\n  arm_length: [{values}]\n"
                    "scenarios: [{name: hover, duration: 0.05}]\n")
    t0 = time.process_time()
    msg = sweep_error(capsys, str(spec), "--dry-run")
    assert time.process_time() - t0 < 5.0
    assert msg == (f"error: {spec}: refused: the sweep has 1,000,000 runs ('main': 1,000 mass x 1,000 arm_length), "
                   "more than the 100,000 one sweep may have (MJROTOR_MAX_SWEEP_RUNS raises the limit); split it into "
                   "several sweeps")


def test_the_garbage_collector_is_back_on_after_a_load_good_or_bad():
    """Reading a spec pauses the collector (linear time for many rotors, mjrotor.util.gcpause); it is
    on again after the load, after a refused one, and stays off where the caller had it off."""
    import gc

    assert gc.isenabled()
    parse_airframe_text(_many_rotors(4), source="big.yaml", allow_infeasible=True)
    assert gc.isenabled()
    with pytest.raises(AirframeError, match="cannot hold a hover"):  # refused after the load: the collector is on
        parse_airframe_text(_many_rotors(4), source="big.yaml")
    assert gc.isenabled()
    for bad_text in ("a: [1\n", _many_rotors(4).replace("mass: 50.0", "mass: -1")):
        with pytest.raises(AirframeError):
            parse_airframe_text(bad_text, source="bad.yaml")
        assert gc.isenabled()
    gc.disable()
    try:
        parse_airframe_text(_many_rotors(4), source="big.yaml", allow_infeasible=True)
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_a_sweep_refused_at_once_leaves_no_starting_worker_to_complain(tmp_path):
    """The sweep's workers start while the spec is read; a spec refused before they are up
    stops them (a spawned worker left starting after the driver exits prints a traceback)."""
    spec = tmp_path / "big.yaml"
    spec.write_text("airframes: [x4]\nscenarios: [hover]\n# " + "x" * 2_000_000 + "\n")
    res = subprocess.run([sys.executable, "-m", "mjrotor", "sweep", str(spec), "--jobs", "2", "--out",
                          str(tmp_path / "out")], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        f"error: {spec}: refused: the file is larger than the limit of 1,048,576 bytes (MJROTOR_SWEEP_MAX_BYTES)"]
