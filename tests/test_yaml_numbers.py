"""YAML numbers as people write them (YAML 1.2 core schema) in every file mjrotor reads."""

from __future__ import annotations

import math
import textwrap

import pytest

import mjrotor
from mjrotor.control.refspec import load_reference
from mjrotor.sweep import expand, load_sweep
from mjrotor.util.yamlio import SpecError, load_yaml

FORMS = {"1e-6": 1e-6, "1E3": 1e3, "-2.5e+4": -2.5e4, ".5": 0.5, "+1.0": 1.0, "1.": 1.0, "2.0e-3": 2e-3}


@pytest.mark.parametrize("text, value", list(FORMS.items()))
def test_each_form_is_a_float(text, value):
    data, _ = load_yaml(f"x: {text}\n")
    assert isinstance(data["x"], float) and data["x"] == value


def test_integers_special_values_and_strings():
    data, _ = load_yaml("a: 12\nb: -3\nc: 0x1F\nd: 0o17\ne: .inf\nf: -.Inf\ng: .nan\nh: 5030_2\ni: 1:30\nj: 010\n")
    assert [data[k] for k in "abcdj"] == [12, -3, 31, 15, 10] and all(type(data[k]) is int for k in "abcdj")
    assert data["e"] == math.inf and data["f"] == -math.inf and math.isnan(data["g"])
    assert data["h"] == "5030_2" and data["i"] == "1:30"  # YAML 1.1 made these integers
    data, _ = load_yaml("t: true\nn: null\ns: '1e-6'\n")
    assert data == {"t": True, "n": None, "s": "1e-6"}


def test_tags_are_still_refused():
    with pytest.raises(SpecError, match="tag not allowed"):
        load_yaml("x: !!python/object/apply:os.system ['true']\n")


AIRFRAME = """\
name: t
mass: +5e-1
inertia: [1E-3, 1e-3, 2e-3]
layout: quad_x
arm_length: .1
propulsion:
  b: 1e-6
  d: 1e-8
  omega_max: 2E3
"""


def test_airframe_numbers(tmp_path):
    p = tmp_path / "af.yaml"
    p.write_text(AIRFRAME)
    af = mjrotor.load_airframe(p)
    assert af.mass == 0.5 and af.inertia[2, 2] == 2e-3 and af.arm_length == 0.1
    assert list(af.b) == [1e-6] * 4 and list(af.d) == [1e-8] * 4 and list(af.omega_max) == [2000.0] * 4


def test_sweep_numbers(tmp_path):
    (tmp_path / "af.yaml").write_text(AIRFRAME)
    spec = tmp_path / "sweep.yaml"
    spec.write_text(textwrap.dedent("""\
        airframes: [af.yaml]
        fields:
          propulsion.b: [1e-6, 1.2E-6]
          mass: [.5, +6e-1]
        scenarios: [{name: hover, duration: 1e-1}]
        perturb: {euler_deg: 2e0}
        seeds: 2
        """))
    points = expand(load_sweep(spec))
    assert len(points) == 2 * 2 * 2
    assert {p.airframe_spec["propulsion"]["b"] for p in points} == {1e-6, 1.2e-6}
    assert {p.airframe_spec["mass"] for p in points} == {0.5, 0.6}
    assert {p.duration for p in points} == {0.1} and points[0].perturb["euler_deg"] == 2.0


def test_reference_numbers(tmp_path):
    p = tmp_path / "ref.yaml"
    p.write_text("kind: figure8\ncenter: [+1.0, -2.5e+0, 1.5]\nsize: .5\nperiod: 4E0\nlaps: 1e0\nramp: 1.\n")
    ref = load_reference(p, (0, 0, 1))
    assert ref.center == (1.0, -2.5, 1.5) and ref.size == 0.5 and ref.period == 4.0 and ref.ramp == 1.0
