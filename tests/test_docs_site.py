"""The documentation site builds with MkDocs with warnings as errors (broken page links and anchors,
pages missing from the navigation, API pages whose objects do not import), into a temporary folder."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mkdocs")
pytest.importorskip("mkdocstrings")

ROOT = Path(__file__).resolve().parents[1]


def test_the_site_builds_strict(tmp_path):
    res = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text(encoding="utf-8")
    assert "load_airframe" in api and "allow_infeasible" in api  # mkdocstrings read the docstrings
    assert (tmp_path / "site" / "physics" / "index.html").is_file()
    assert not (ROOT / "site").exists()  # nothing left in the repository


def test_every_page_is_in_the_navigation():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    for page in sorted((ROOT / "docs").rglob("*.md")):
        assert f": {page.relative_to(ROOT / 'docs').as_posix()}" in nav, f"{page.name} is not in mkdocs.yml's nav"
