"""Every ``mjrotor run ... --scene ...`` command that README.md, docs/scenes.md and docs/world.md
show, run as shown (shortened): it must exit 0.

The commands are parsed out of the pages (fenced ``bash`` blocks, one command a line, the comment
after ``#`` dropped; and inline ```mjrotor run ...``` spans, which may wrap), so that a command
the docs show and the code refuses breaks this test (the default ``mission`` in a scene once
exited 2: "h6 starts inside 'floor'"). Each runs in this process through
:func:`mjrotor.cli.run.main` with ``--duration 0.6 --no-record --no-crosscheck`` appended (the
last of a repeated option wins; 0.6 s: step_xyz steps at 0.5 s), in a folder that has the
``my_world.xml`` the page names (any MJCF file: a floor and a box).
"""

from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest

from mjrotor.cli.run import main

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "docs" / "scenes.md", ROOT / "docs" / "world.md"]
FENCE = re.compile(r"^```(\w*)\s*$")
INLINE = re.compile(r"`([^`]+)`")
PREFIXES = ("mjrotor run ", "python -m mjrotor.run ")
SHORT = ["--duration", "0.6", "--no-record", "--no-crosscheck"]
MY_WORLD = """<mujoco model="my_world">
  <worldbody>
    <geom name="ground" type="plane" size="5 5 0.1"/>
    <body name="box" pos="3 0 0.5"><geom type="box" size="0.5 0.5 0.5"/></body>
  </worldbody>
</mujoco>
"""


def _command(text: str) -> list[str] | None:
    """The arguments after ``mjrotor run`` of a command that uses ``--scene``, else None."""
    text = " ".join(text.split())
    for prefix in PREFIXES:
        if text.startswith(prefix) and "--scene" in shlex.split(text):
            return shlex.split(text[len(prefix):])
    return None


def scene_commands() -> list[tuple[str, list[str]]]:
    """(where, argv) of every command with ``--scene`` on the pages."""
    found: list[tuple[str, list[str]]] = []
    for page in PAGES:
        name = page.relative_to(ROOT).as_posix()
        lang, prose = None, []
        for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            m = FENCE.match(line)
            if lang is None and m:
                lang = m.group(1)
            elif lang is not None and line.startswith("```"):
                lang = None
            elif lang is not None:
                if lang in ("bash", "sh", "shell", ""):
                    argv = _command(line.split(" #", 1)[0])
                    if argv is not None:
                        found.append((f"{name}:{n}", argv))
            else:
                prose.append((n, line))
        text = "\n".join(line for _, line in prose)  # inline spans may wrap over lines
        for m in INLINE.finditer(text):
            argv = _command(m.group(1))
            if argv is not None:
                line_no = prose[text.count("\n", 0, m.start())][0]
                found.append((f"{name}:{line_no}", argv))
    return found


COMMANDS = scene_commands()


def test_the_pages_show_scene_commands():
    """The parser finds them (a page reworded so that none match would make the test vacuous)."""
    pages = {where.split(":")[0] for where, _ in COMMANDS}
    assert pages == {"README.md", "docs/scenes.md", "docs/world.md"}
    shown = [" ".join(argv) for _, argv in COMMANDS]
    assert "h6 --scene room" in shown  # the default scenario (mission) in a scene
    assert "h6 --scene room --camera" in shown
    assert len(COMMANDS) >= 8


@pytest.mark.parametrize(("where", "argv"), COMMANDS, ids=[w for w, _ in COMMANDS])
def test_a_shown_scene_command_exits_0(where, argv, tmp_path, capsys):
    (tmp_path / "my_world.xml").write_text(MY_WORLD)
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        rc = main([*argv, *SHORT])
    finally:
        os.chdir(here)
    err = capsys.readouterr().err
    assert rc == 0, f"{where}: mjrotor run {' '.join(argv)} exited {rc}: {err.strip().splitlines()[-1:]}"
