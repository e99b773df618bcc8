"""The README and docs/ as a new user meets them: the set-up commands, the links, and every
```python block, run.

The rule for Python blocks: the blocks of one section (a ``## `` heading; a page's text before its
first ``##`` is a section too) run in order, concatenated, in one fresh interpreter, in a folder
where ``airframes/``, ``assets/``, ``examples/``, ``scripts/`` and ``tests/`` are the repository's
(so the paths a snippet names work as from a clone, and what it writes stays out of the
repository). A block that needs an earlier one must be in the same section.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINKED_DIRS = ("airframes", "assets", "examples", "scripts", "tests")
FENCE = re.compile(r"^```(\w*)\s*$")


def blocks(path: Path) -> list[tuple[str, str, str]]:
    """(section heading, language, code) of every fenced block of a Markdown page."""
    out, section, lang, lines = [], path.stem, None, []
    for line in path.read_text(encoding="utf-8").splitlines():
        m = FENCE.match(line)
        if lang is None:
            if line.startswith("## "):
                section = line[3:].strip()
            elif m:
                lang, lines = m.group(1), []
        elif line.startswith("```"):
            out.append((section, lang, "\n".join(lines) + "\n"))
            lang = None
        else:
            lines.append(line)
    return out


def python_sections() -> list[tuple[str, str]]:
    """(id, code) per section with Python blocks, the blocks concatenated in order."""
    found: dict[tuple[str, str], list[str]] = {}
    for page in PAGES:
        for section, lang, code in blocks(page):
            if lang == "python":
                found.setdefault((page.relative_to(ROOT).as_posix(), section), []).append(code)
    return [(f"{page}: {section}", "\n".join(codes)) for (page, section), codes in found.items()]


SECTIONS = python_sections()


def test_there_are_python_blocks_to_run():
    ids = [i for i, _ in SECTIONS]
    assert "README.md: Fly your own airframe" in ids and "README.md: In Python" in ids
    assert any(i.startswith("docs/fleets.md") for i in ids) and any(i.startswith("docs/control.md") for i in ids)


@pytest.mark.parametrize("code", [c for _, c in SECTIONS], ids=[i for i, _ in SECTIONS])
def test_python_block_runs(code, tmp_path):
    for name in LINKED_DIRS:
        (tmp_path / name).symlink_to(ROOT / name)
    env = dict(os.environ, MPLBACKEND="Agg", MJROTOR_QUICK="1")
    start = time.perf_counter()
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env,
                         timeout=300)  # fmt: skip
    assert res.returncode == 0, f"exit {res.returncode}\n{res.stderr[-3000:]}"
    print(f"{time.perf_counter() - start:.1f} s")


def test_the_two_setup_commands_come_first_and_ci_runs_the_test_line():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    first = [code.strip() for _, lang, code in blocks(ROOT / "README.md")[:2]]
    assert first == [
        "python3 -m venv .venv && . .venv/bin/activate && pip install -e . && python -m mjrotor.run h6",
        'python3 -m venv .venv && . .venv/bin/activate && pip install -q -e ".[test]" && pytest -q',
    ]
    assert text.index(first[0]) < 1500  # on the first screen, after one paragraph
    assert first[1] in (ROOT / ".ci" / "run").read_text().splitlines()  # CI runs the README's line verbatim
    assert "![" in text[: text.index("## ")] and (ROOT / "docs" / "images" / "h6_mission.png").is_file()


def test_links_resolve():
    link = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
    for page in PAGES:
        for target in link.findall(page.read_text(encoding="utf-8")):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.relative_to(ROOT)}: broken link {target}"


def test_the_commands_table_names_every_subcommand():
    from mjrotor.cli.main import COMMANDS

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    commands = text[text.index("## Commands"):text.index("## What it models")]
    for command in COMMANDS:
        assert f"`mjrotor {command.name} " in commands, command.name


def test_every_example_is_in_the_readme():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for script in sorted((ROOT / "examples").glob("*.py")):
        assert f"(examples/{script.name})" in text, script.name
