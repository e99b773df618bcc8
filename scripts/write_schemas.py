"""Regenerate the committed JSON Schemas (schemas/*.schema.json) from mjrotor's spec models.

    python scripts/write_schemas.py

tests/test_schema_files.py fails while a committed file differs from what the models give.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mjrotor.cli.schema import write_all  # noqa: E402

if __name__ == "__main__":
    for path in write_all(ROOT / "schemas"):
        print(f"wrote {path.relative_to(ROOT)}")
