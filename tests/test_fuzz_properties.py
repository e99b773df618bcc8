"""Property tests over every input mjrotor reads (the fuzz suite's CI part; scripts/fuzz.py runs
the long airframe campaign).

The property, for airframe files, sweep specs, reference files, thrust-stand CSVs and command
lines: the input is either refused with a clean one-line MjrotorError that names the file (and
the field where there is one), or it is accepted and what it describes compiles (and, for an
airframe, flies 0.1 s with finite results, or diverges with a one-line SimulationError). Any
other exception, a traceback, a NaN or a hang fails the test. Hypothesis runs derandomized
(the same examples every run) with explicit example counts and deadlines.
"""

from __future__ import annotations

import json
import math
import sys
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis", reason="the property tests need hypothesis (the [test] extra)")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from mjrotor import build_model, load_airframe  # noqa: E402
from mjrotor.cli.main import main as mjrotor_main  # noqa: E402
from mjrotor.control.refspec import load_reference  # noqa: E402
from mjrotor.model.airframe import parse_airframe  # noqa: E402
from mjrotor.model.cas import cas_matrix  # noqa: E402
from mjrotor.model.layouts import LAYOUTS as LAYOUT_ROTORS  # noqa: E402
from mjrotor.model.mjcf import to_mjcf  # noqa: E402
from mjrotor.scenarios.flight import fly  # noqa: E402
from mjrotor.sweep import expand, load_sweep  # noqa: E402
from mjrotor.util.errors import MjrotorError, SimulationError  # noqa: E402
from mjrotor.util.jsonable import nonfinite  # noqa: E402


def _settings(examples: int, deadline_s: float = 10.0):
    return settings(
        max_examples=examples,
        deadline=timedelta(seconds=deadline_s),  # one example over this is a hang (the property fails)
        derandomize=True,  # the same examples on every run and machine
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large],
    )


MAX_MESSAGE = 400


def clean_refusal(exc: BaseException, path: Path) -> None:
    """The one-line, file-naming message every refusal must be."""
    assert isinstance(exc, MjrotorError), f"{type(exc).__name__}: {exc}"
    msg = str(exc)
    assert "\n" not in msg, msg
    if not isinstance(exc, SimulationError):
        assert str(path) in msg, msg
        assert len(msg) <= MAX_MESSAGE + len(str(path)), msg


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


# ---------------------------------------------------------------------------------------------
# strategies

ODD_SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.sampled_from([10**400, -(10**30), 0, -1, 2**63]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e-320, 1e308, -0.0, 1e155, 1e-12]),
    st.text(max_size=12),
    st.sampled_from(["nan", ".inf", "1e999", "0x10", "a" * 3000, "\x00", "x4", "cw", "ccw", "quad_x", "5030_2"]),
)
ODD = st.recursive(
    ODD_SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=10,
)
LAYOUTS = ["quad_x", "quad_plus", "hex_x", "hex_plus", "octa_x", "octa_plus", "hex_cox", "octa_cox"]
AIRFRAME_KEYS = ["name", "mass", "inertia", "layout", "arm_length", "propulsion", "battery", "simulation", "rotors",
                 "power", "coax_spacing", "drag", "description", "extra"]


@st.composite
def valid_airframes(draw) -> dict:
    """An airframe spec within every bound that can hover (it should load and fly): omega_max is
    drawn as the hover speed over a hover throttle of 20-90 %."""
    i1, i2 = draw(st.floats(1e-4, 1.0)), draw(st.floats(1e-4, 1.0))
    i3 = abs(i1 - i2) + draw(st.floats(0.05, 0.95)) * (i1 + i2 - abs(i1 - i2))
    b = draw(st.floats(1e-7, 1e-4))
    mass, layout = draw(st.floats(0.05, 20.0)), draw(st.sampled_from(LAYOUTS))
    hover = math.sqrt(mass * 9.80665 / (len(LAYOUT_ROTORS[layout]) * b))
    spec: dict = {
        "name": draw(st.from_regex(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,20}", fullmatch=True)),
        "mass": mass,
        "inertia": [i1, i2, i3],
        "layout": layout,
        "arm_length": draw(st.floats(0.05, 1.0)),
        "propulsion": {"b": b, "d": b * draw(st.floats(1e-3, 0.1)),
                       "omega_max": min(hover / draw(st.floats(0.2, 0.9)), 5.0e4)},
    }
    if draw(st.booleans()):
        spec["battery"] = {"cells": draw(st.integers(1, 12)), "capacity_mah": draw(st.floats(100.0, 20000.0))}
    if draw(st.booleans()):
        spec["simulation"] = {"timestep": draw(st.floats(2e-4, 5e-3)),
                              "integrator": draw(st.sampled_from(["rk4", "euler", "implicitfast"]))}
    return spec


@st.composite
def mutated(draw, base: st.SearchStrategy) -> dict:
    """``base`` with up to three edits: a key removed, a value replaced by an odd one, a key added."""
    spec = draw(base)
    for _ in range(draw(st.integers(1, 3))):
        target = spec
        if isinstance(spec.get("propulsion"), dict) and draw(st.booleans()):
            target = spec["propulsion"]
        op = draw(st.sampled_from(["delete", "replace", "add"]))
        keys = sorted(target, key=str)
        if op == "delete" and keys:
            del target[draw(st.sampled_from(keys))]
        elif op == "replace" and keys:
            target[draw(st.sampled_from(keys))] = draw(ODD)
        else:
            target[draw(st.sampled_from(AIRFRAME_KEYS))] = draw(ODD)
    return spec


def _yaml(data) -> bytes:
    try:
        return yaml.safe_dump(data, allow_unicode=True, sort_keys=False).encode("utf-8")
    except (yaml.YAMLError, ValueError, OverflowError):
        return repr(data).encode("utf-8", "replace")


airframe_files = st.one_of(
    valid_airframes().map(_yaml),
    mutated(valid_airframes()).map(_yaml),
    st.dictionaries(st.sampled_from(AIRFRAME_KEYS), ODD, max_size=6).map(_yaml),
    st.binary(max_size=300),
    st.text(max_size=300).map(lambda t: t.encode("utf-8", "surrogatepass")),
)


# ---------------------------------------------------------------------------------------------
# airframe files


def check_airframe(path: Path) -> str:
    """Load -> CAS -> MJCF -> compile -> fly 0.1 s; the outcome (or an AssertionError)."""
    try:
        af = load_airframe(path)
    except Exception as exc:  # noqa: BLE001 - the property: only clean refusals
        clean_refusal(exc, path)
        return "refused"
    cas_matrix(af)
    to_mjcf(af)
    assert build_model(af).nu == af.n_rotors
    try:
        result = fly(af, "hover", duration=0.1, with_crosscheck=False)
    except SimulationError as exc:
        clean_refusal(exc, path)
        return "diverged"
    traj = result.trajectory
    final = [traj.position[-1], traj.velocity[-1], traj.quaternion[-1], traj.omega[-1]]
    assert not nonfinite({"metrics": result.metrics, "final": final}), nonfinite(result.metrics)
    return "accepted"


@_settings(examples=300)
@given(data=airframe_files)
def test_airframe_files(work, data):
    path = work / "af.yaml"
    path.write_bytes(data)
    check_airframe(path)


def test_the_airframe_strategy_reaches_flight(work):
    """The property above is not vacuous: its valid family loads and flies."""
    outcomes = []

    @_settings(examples=20)
    @given(spec=valid_airframes())
    def collect(spec):
        path = work / "valid.yaml"
        path.write_bytes(_yaml(spec))
        outcomes.append(check_airframe(path))

    collect()
    assert outcomes.count("accepted") >= 15, outcomes


# ---------------------------------------------------------------------------------------------
# sweep specs

FIELD_PATHS = ["mass", "propulsion.b", "arm_length", "inertia", "battery.capacity_mah", "rotors[0].arm", "nope.x",
               "propulsion.omega_max", "simulation.timestep", ""]
SCENARIO_ITEMS = st.one_of(
    st.sampled_from(["hover", "nope", "step_xyz", ""]),
    st.fixed_dictionaries({"name": st.sampled_from(["hover", "gust", "bad"]),
                           "duration": st.one_of(st.floats(0.01, 0.5), ODD_SCALARS)}),
    ODD,
)


@st.composite
def sweep_docs(draw) -> dict:
    doc: dict = {}
    if draw(st.booleans()):
        doc["name"] = draw(st.one_of(st.sampled_from(["s", "../../x", "/abs", ".h", "a b", "x" * 300]), ODD_SCALARS))
    doc["airframes"] = draw(st.one_of(
        st.lists(st.sampled_from(["x4", "h6", "nosuch", "/etc/passwd", "/dev/zero", "../x4", ""]), max_size=2),
        ODD,
    ))
    doc["scenarios"] = draw(st.one_of(st.lists(SCENARIO_ITEMS, max_size=2), ODD))
    if draw(st.booleans()):
        doc["fields"] = draw(st.dictionaries(
            st.sampled_from(FIELD_PATHS),
            st.one_of(st.lists(st.one_of(st.floats(0.1, 2.0), ODD_SCALARS), max_size=3), ODD),
            max_size=2,
        ))
    if draw(st.booleans()):
        doc["seeds"] = draw(st.one_of(st.integers(-2, 5), ODD_SCALARS))
    if draw(st.booleans()):
        doc["perturb"] = draw(st.one_of(st.fixed_dictionaries({"euler_deg": st.floats(0, 10)}), ODD))
    if draw(st.booleans()):
        doc[draw(st.sampled_from(["grids", "crosscheck", "description", "extra"]))] = draw(ODD)
    return doc


@_settings(examples=200)
@given(doc=sweep_docs())
def test_sweep_specs(work, doc):
    path = work / "sweep.yaml"
    path.write_bytes(_yaml(doc))
    try:
        points = expand(load_sweep(path))
    except Exception as exc:  # noqa: BLE001
        clean_refusal(exc, path)
        return
    assert len({p.run_id for p in points}) == len(points)
    if points:  # what a sweep accepts compiles
        af = parse_airframe(points[0].airframe_spec, source=points[0].airframe_source)
        assert build_model(af).nu == af.n_rotors


# ---------------------------------------------------------------------------------------------
# reference files


@st.composite
def reference_docs(draw) -> dict:
    kind = draw(st.sampled_from(["hold", "figure8", "waypoints", "nope"]))
    position = st.one_of(st.lists(st.floats(-50, 50), min_size=3, max_size=3), ODD)
    doc: dict = {"kind": kind}
    if kind == "hold":
        doc["position"] = draw(position)
    elif kind == "figure8":
        doc["center"] = draw(position)
        for key in ("size", "period", "laps", "ramp"):
            if draw(st.booleans()):
                doc[key] = draw(st.one_of(st.floats(0.1, 10), ODD_SCALARS))
    elif kind == "waypoints":
        doc["waypoints"] = draw(st.one_of(
            st.lists(st.one_of(st.fixed_dictionaries(
                {"position": position},
                optional={"duration": st.one_of(st.floats(0.1, 5), ODD_SCALARS),
                          "hold": st.one_of(st.floats(0, 2), ODD_SCALARS)},
            ), ODD), max_size=4),
            ODD,
        ))
        if draw(st.booleans()):
            doc["speed"] = draw(st.one_of(st.floats(0.1, 5), ODD_SCALARS))
    if draw(st.booleans()):
        doc[draw(st.sampled_from(["yaw_deg", "extra", "kind"]))] = draw(ODD)
    return doc


@_settings(examples=200)
@given(data=st.one_of(reference_docs().map(_yaml), st.binary(max_size=200)))
def test_reference_files(work, data):
    path = work / "ref.yaml"
    path.write_bytes(data)
    try:
        ref = load_reference(path, (0.0, 0.0, 1.0))
    except Exception as exc:  # noqa: BLE001
        clean_refusal(exc, path)
        return
    times = np.linspace(0.0, min(ref.duration, 1e6) + 1.0, 20)
    positions, yaw = ref.sample(times)
    assert np.isfinite(positions).all() and np.isfinite(yaw).all()


# ---------------------------------------------------------------------------------------------
# thrust-stand CSV files, through `mjrotor props fit --json`

CSV_COLUMNS = ["rpm", "thrust_n", "thrust_gf", "torque_nm", "power_w", "prop", "omega_rad_s", "CT", "junk", ""]
CSV_CELLS = st.one_of(
    st.floats(0, 30000).map(lambda v: f"{v:.6g}"),
    st.sampled_from(["", "nan", "inf", "-1", "1e300", "1e-300", "abc", "0", "\"q\"", "1,2"]),
    st.text(max_size=6),
)


@st.composite
def csv_files(draw) -> str:
    header = draw(st.lists(st.sampled_from(CSV_COLUMNS), min_size=1, max_size=4))
    rows = draw(st.lists(st.lists(CSV_CELLS, min_size=len(header), max_size=len(header)), max_size=6))
    return "\n".join([",".join(header), *(",".join(r) for r in rows)]) + "\n"


def strict_json(text: str):
    def refuse(word: str):
        raise AssertionError(f"non-strict JSON: {word}")

    return json.loads(text, parse_constant=refuse)


@_settings(examples=200)
@given(text=csv_files())
def test_thrust_stand_csv(work, capsys, text):
    path = work / "stand.csv"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    capsys.readouterr()
    code = mjrotor_main(["props", "fit", str(path), "--json"])
    out, err = capsys.readouterr()
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), err
    else:
        for fit in strict_json(out):
            assert fit["b"] > 0 and math.isfinite(fit["b"])


# ---------------------------------------------------------------------------------------------
# command lines

NUMBERS = ["0", "-1", "nan", "inf", "1e9", "1e-300", "1e300", "abc", "", "0x10", "1" * 400]


def good_or_bad(good: list[str], bad: list[str]) -> st.SearchStrategy:
    """Mostly (3 in 4) a value that works, so that command lines get through to the work; else a bad one."""
    works = st.sampled_from(good)
    return st.one_of(works, works, works, st.sampled_from(bad))


def option(flag: str, good: list[str], bad: list[str]) -> st.SearchStrategy:
    return st.tuples(st.just(flag), good_or_bad(good, bad))


RUN_OPTIONS = st.one_of(
    option("--scenario", ["hover", "step_xyz", "gust", "hover_hold"], ["nope", ""]),
    option("--dt", ["0.001", "0.002", "0.01"], NUMBERS),
    option("--integrator", ["rk4", "euler"], ["rk5", ""]),
    option("--record-every", ["1", "5"], ["0", "-3", "abc", "1" * 40]),
    option("--param", ["height=2"], ["nope=1", "height=abc", "=", "height", "x" * 300]),
    option("--seed", ["0", "7"], ["-1", "abc", "1" * 40]),
    option("--wind", ["3,0,0", "dryden:light"], ["nope", "1e300,0,0", "nan,0,0", ""]),
    option("--crosscheck-seconds", ["0.05"], NUMBERS),
    option("--name", ["n"], ["a/b", "", "x" * 300, ".", "\x01"]),
    st.tuples(st.sampled_from(["--json", "--no-crosscheck", "--json", "--list", "--bogus"])),
)
AIRFRAMES = good_or_bad(["x4", "h6", "airframes/y6.yaml"], ["nosuch", "", "-", "/etc/passwd", "/dev/null"])


@st.composite
def command_lines(draw) -> list[str]:
    command = draw(st.sampled_from(["run", "run", "mjcf", "analyze", "props", "sweep", "schema", "nope"]))
    subject = draw(AIRFRAMES)
    if command == "run":
        argv = [subject, "--duration", draw(good_or_bad(["0.05", "0.02"], NUMBERS))]
        for item in draw(st.lists(RUN_OPTIONS, max_size=3)):
            argv.extend(item)
        return ["run", *argv, "--no-record"]
    if command == "props":
        sub = draw(st.sampled_from(["fit", "fit", "list", "show", "nope"]))
        argv = [sub, draw(good_or_bad(["tests/data/thrust_stand_5in.csv", "5030_2"], ["nosuch", "/dev/null", ""]))]
        argv += draw(st.lists(good_or_bad(["--json", "--diameter-in", "5"], ["1e-300", "1e300", "nan", "--prop",
                                                                            "x", "--bogus"]), max_size=3))
        return ["props", *argv]
    if command == "sweep":
        argv = [draw(good_or_bad(["scripts/sweeps/paper.yaml"], ["nosuch.yaml", "/etc/passwd", "/dev/null"])),
                "--dry-run"]
        argv += draw(st.lists(st.sampled_from(["--jobs", "0", "-1", "2", "--batch-size", "--executor", "nope",
                                               "--record", "bad", "--bogus"]), max_size=3))
        return ["sweep", *argv]
    extra = draw(st.lists(st.sampled_from(["--json", "--json", "--bogus", "--help", "x", ""]), max_size=2))
    return [command, subject, *extra]


@_settings(examples=200, deadline_s=20.0)
@given(argv=command_lines())
def test_command_lines(capsys, monkeypatch, argv):
    from conftest import ROOT

    monkeypatch.chdir(ROOT)
    capsys.readouterr()
    code = mjrotor_main(argv)
    out, err = capsys.readouterr()
    assert code in (0, 1, 2), (argv, code, err[-500:])
    assert "Traceback" not in err, (argv, err[-2000:])
    if code != 0 and "--help" not in argv:
        last = err.strip().splitlines()[-1] if err.strip() else ""
        assert last.startswith(("error: ", "mjrotor ")) or ": error: " in last, (argv, err[-500:])
    if code == 0 and "--json" in argv and argv[0] in ("run", "analyze") and "--help" not in argv:
        strict_json(out)


# ---------------------------------------------------------------------------------------------
# scenes, ULogs, policies, environments, RC scripts, motor packets: the campaign's families (scripts/fuzz_families.py)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import fuzz_families  # noqa: E402
import fuzzguard  # noqa: E402


@pytest.mark.parametrize("family, examples", [("scene", 40), ("ulog", 60), ("policy", 40), ("env", 40), ("rc", 150),
                                              ("packet", 200)])
def test_fuzz_families(tmp_path, family, examples):
    """Each family's seeded examples end accepted or refused in one line: no crash, NaN, hang or
    unclear message (the same examples every run: a seeded generator per family)."""
    import random

    fam = fuzz_families.FAMILIES[family]
    rnd = random.Random(f"ci-{family}")
    outcomes: dict[str, int] = {}
    for i in range(examples):
        example = fam.make(rnd, tmp_path, i)
        outcome, detail = fam.check(example, fam.timeout)
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
        assert outcome not in fuzzguard.DEFECTS, (family, i, outcome, detail, example)
    assert outcomes.get("accepted", 0) > 0 and outcomes.get("refused", 0) > 0, outcomes  # both sides reached
    assert not (tmp_path / "PAYLOAD_RAN").exists()
