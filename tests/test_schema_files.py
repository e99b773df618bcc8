"""The JSON Schemas made from the spec models: committed, used by the shipped files, validating."""

from __future__ import annotations

import json
import subprocess
import sys

import jsonschema
import pytest
from conftest import ROOT

from mjrotor.cli.schema import KINDS, main, schema_text
from mjrotor.model.schema import AirframeSpec
from mjrotor.sweep.paths import LISTS, SCHEMA
from mjrotor.util.validation import field_names
from mjrotor.util.yamlio import read_yaml_file

SHIPPED = {
    "airframe": sorted((ROOT / "airframes").glob("*.yaml")),
    "sweep": sorted((ROOT / "scripts" / "sweeps").glob("*.yaml")),
    "propellers": [ROOT / "assets" / "propellers.yaml"],
    "reference": sorted((ROOT / "scripts" / "references").glob("*.yaml")),
}


def validator(kind: str) -> jsonschema.Draft202012Validator:
    schema = json.loads((ROOT / "schemas" / f"{kind}.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("kind", list(KINDS))
def test_committed_schema_is_the_generated_one(kind):
    committed = (ROOT / "schemas" / f"{kind}.schema.json").read_text()
    assert committed == schema_text(kind), f"run: python scripts/write_schemas.py ({kind} differs)"


@pytest.mark.parametrize("kind", list(SHIPPED))
def test_every_shipped_file_names_and_passes_its_schema(kind):
    assert SHIPPED[kind], kind
    check = validator(kind)
    for path in SHIPPED[kind]:
        first = path.read_text().splitlines()[0]
        assert first.startswith("# yaml-language-server: $schema="), path
        target = (path.parent / first.split("$schema=", 1)[1]).resolve()
        assert target == (ROOT / "schemas" / f"{kind}.schema.json").resolve(), path
        data, _ = read_yaml_file(path)
        errors = [e.message for e in check.iter_errors(data)]
        assert not errors, (path, errors)


@pytest.mark.parametrize(
    "kind, path, old, new",
    [
        ("airframe", "airframes/h6.yaml", "mass:", "mas:"),
        ("airframe", "airframes/hex_tilted.yaml", "spin: cw", "spn: cw"),
        ("airframe", "airframes/h6.yaml", "integrator: rk4", "integrator: rk5"),
        ("sweep", "scripts/sweeps/paper.yaml", "propellers:", "propelers:"),
        ("reference", "scripts/references/square.yaml", "hold: 0.5}", "hodl: 0.5}"),
        ("propellers", "assets/propellers.yaml", "ct: 0.1157", "c_t: 0.1157"),
    ],
)
def test_schema_rejects_a_misspelt_key(tmp_path, kind, path, old, new):
    text = (ROOT / path).read_text()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1))
    data, _ = read_yaml_file(bad)
    assert list(validator(kind).iter_errors(data)), (kind, new)


def test_cli_prints_each_schema():
    r = subprocess.run([sys.executable, "-m", "mjrotor.cli.main", "schema", "airframe"], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["title"] == "mjrotor airframe"
    assert r.stdout == (ROOT / "schemas" / "airframe.schema.json").read_text()
    assert main(["sweep"]) == 0
    assert main(["airfram"]) == 2  # argparse's usage error, as an exit status


def test_sweep_field_paths_come_from_the_airframe_model():
    assert SCHEMA[""] == tuple(field_names(AirframeSpec))
    assert SCHEMA["rotors[]"][:3] == ("name", "position", "angle_deg")
    assert {"rotors", "inertia", "rotors[].position", "rotors[].axis", "battery.ocv"} <= LISTS
