"""``mjrotor schema KIND``: print the JSON Schema of an input format, made from its spec models.

    mjrotor schema airframe            # or: sweep, propellers, reference, wind, flightlog, policy
    mjrotor schema --write schemas     # (re)write schemas/<kind>.schema.json

The files under ``schemas/`` are these schemas, committed so that an editor with the YAML
language server completes and checks a file that starts with
``# yaml-language-server: $schema=<relative path to schemas/KIND.schema.json>``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from ..util.errors import InputError
from .exits import EPILOG, EXIT_OK, run_command

SCHEMA_DIR = "schemas"


def _airframe() -> dict:
    from ..model.schema import AirframeSpec
    from ..util.validation import json_schema

    return json_schema(AirframeSpec, title="mjrotor airframe")


def _sweep() -> dict:
    from ..sweep.schema import SweepSpecModel
    from ..util.validation import json_schema

    return json_schema(SweepSpecModel, title="mjrotor sweep")


def _propellers() -> dict:
    from ..propulsion.dbschema import PropellerDatabaseSpec
    from ..util.validation import json_schema

    return json_schema(PropellerDatabaseSpec, title="mjrotor propeller database")


def _wind() -> dict:
    from ..model.schema.wind import WindSpec
    from ..util.validation import json_schema

    return json_schema(WindSpec, title="mjrotor wind (mjrotor run --wind FILE.yaml)")


def _reference() -> dict:
    from ..control.refschema import reference_json_schema

    body = reference_json_schema()
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "mjrotor reference (hold | waypoints | figure8)",
        **body,
    }


def _flightlog() -> dict:
    from ..logs.columns import row_json_schema

    return row_json_schema()


def _policy() -> dict:
    from ..envs.savedpolicy import PolicySpec
    from ..util.validation import json_schema

    return json_schema(PolicySpec, title="mjrotor policy description (mjrotor run --policy FILE.json)")


KINDS: dict[str, Callable[[], dict]] = {
    "airframe": _airframe,
    "sweep": _sweep,
    "propellers": _propellers,
    "reference": _reference,
    "wind": _wind,
    "flightlog": _flightlog,
    "policy": _policy,
}


def schema_text(kind: str) -> str:
    """The JSON Schema of ``kind`` as the committed file holds it (2-space indent, final newline)."""
    return json.dumps(KINDS[kind](), indent=2, sort_keys=False, ensure_ascii=False) + "\n"


def write_all(directory: Path) -> list[Path]:
    from ..util.atomic import atomic_write_text

    directory.mkdir(parents=True, exist_ok=True)
    out = []
    for kind in KINDS:
        path = directory / f"{kind}.schema.json"
        atomic_write_text(path, schema_text(kind))
        out.append(path)
    return out


def build_parser(prog: str = "mjrotor schema") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=prog, description="Print the JSON Schema of an mjrotor input file (made from its models).", epilog=EPILOG
    )
    parser.add_argument("kind", nargs="?", choices=list(KINDS), help="which format")
    parser.add_argument(
        "--write", metavar="DIR", help=f"write every schema as DIR/<kind>.schema.json (the repository's: {SCHEMA_DIR})"
    )
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "mjrotor schema") -> int:
    """The schema command; returns the exit status."""
    return run_command(build_parser(prog), argv, _schema)


def _schema(args: argparse.Namespace) -> int:
    if args.write:
        try:
            for path in write_all(Path(args.write)):
                print(f"wrote {path}")
        except OSError as exc:
            raise InputError(f"cannot write {args.write}: {exc.strerror}") from None
        return EXIT_OK
    if args.kind is None:
        raise InputError("give a kind (" + ", ".join(KINDS) + ") or --write DIR")
    sys.stdout.write(schema_text(args.kind))
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
