"""Every command the README and the pages under docs/ show, run as a user would type it.

Commands are taken from fenced ``bash``/``console``/``text`` blocks (one a line; ``$ `` prompts
dropped; the comment after ``#`` dropped) and from inline code spans in the prose that start with
``mjrotor `` or ``python -m mjrotor``; any page added under docs/ is picked up. An inline span with
a placeholder in capitals (``mjrotor COMMAND --help``) is a pattern: its command must exist.

How each kind is run (in a folder where ``airframes/``, ``assets/``, ``examples/``, ``scripts/`` and
``tests/`` are the repository's, so that nothing is written into the repository):

* ``mjrotor X ...`` / ``python -m mjrotor[.X] ...``: in this process through :func:`mjrotor.cli.main.main`,
  as shown; a flight shortened to 0.6 s without the cross-check (and without a recording unless it
  asks for a camera), a sweep with ``--dry-run`` (validated, every run listed, nothing flown). The
  expected exit status is 2 where the page shows ``error:`` after it, else 0.
* ``python scripts/S.py ...``: the script exists and its ``--help`` exits 0 (the benchmarks and the
  training take minutes; ``MJROTOR_DOC_COMMANDS=all`` runs them as shown).
* commands that need what a clone does not have are marked and run only where it is present: a
  learned policy (stable-baselines3), the Betaflight binary (``MJROTOR_BETAFLIGHT``), a real flight
  log (``MJROTOR_FLIGHT_LOG``).
* the set-up commands (``pip``, ``python3 -m venv``, ``pytest``, ``mkdocs``: the CI runs them) and
  ``rerun`` (a viewer) are not run here.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINKED_DIRS = ("airframes", "assets", "examples", "scripts", "tests")
FENCE = re.compile(r"^```(\w*)\s*$")
SHELL_BLOCKS = ("bash", "sh", "shell", "console", "text")
INLINE = re.compile(r"`((?:mjrotor |python -m mjrotor)[^`]*)`")
PLACEHOLDER = re.compile(r"\b[A-Z][A-Z_0-9]*\b(?![.\w])|--[\w-]+/--")
SCRIPT_NEEDS = {"train_hover.py": "stable_baselines3"}  # a script that needs an extra the [test] one lacks
NOT_RUN = ("pip ", "python3 -m venv", "pytest", "mkdocs", "rerun ", "cd ", "git ", "apt", "bash ", "ls ", "grep ",
           "cat ", "export ", "nice ")
SHORT_FLIGHT = ["--duration", "0.6", "--no-crosscheck"]


def _strip(line: str) -> str:
    line = line.strip()
    if line.startswith("$ "):
        line = line[2:]
    if line.startswith("/usr/bin/time -v "):
        line = line[len("/usr/bin/time -v "):]
    return line


def _is_command(line: str) -> bool:
    return line.startswith(("mjrotor ", "python -m mjrotor", "python scripts/", "python examples/"))


def doc_commands() -> list[tuple[str, tuple[tuple[str, int], ...]]]:
    """(where, ((command, expected exit status), ...)) per fenced block (its commands run in order in
    one folder: a block may use what an earlier command of it wrote) and per inline command."""
    found: list[tuple[str, tuple[tuple[str, int], ...]]] = []
    seen: set[str] = set()
    for page in PAGES:
        name = page.relative_to(ROOT).as_posix()
        lines = page.read_text(encoding="utf-8").splitlines()
        lang = None
        block: list[tuple[str, int]] = []
        start = 0
        prose: list[str] = []
        for n, raw in enumerate(lines):
            m = FENCE.match(raw)
            if lang is None and m:
                lang, block, start = m.group(1), [], n + 1
                continue
            if lang is not None and raw.startswith("```"):
                fresh = [(c, code) for c, code in block if c not in seen]
                seen.update(c for c, _ in block)
                if fresh:
                    found.append((f"{name}:{start}", tuple(block)))
                lang = None
                continue
            if lang is None:
                prose.append(raw)
                continue
            if lang not in SHELL_BLOCKS:
                continue
            text = _strip(raw)
            if lang in ("console", "text") and not raw.strip().startswith("$ "):
                continue  # output, not a command
            if _is_command(text):
                after = lines[n + 1].strip() if n + 1 < len(lines) else ""
                block.append((text, 2 if after.startswith("error:") else 0))
        for span in INLINE.findall(" ".join(prose)):
            span = " ".join(span.split())
            if not _pattern(span) and span not in seen:
                seen.add(span)
                found.append((f"{name} (inline)", ((span, 0),)))
    return found


def _pattern(span: str) -> bool:
    """An inline span that names a command rather than showing one to run: a placeholder in capitals,
    or the program and its sub-command alone (``mjrotor run``, ``python -m mjrotor``)."""
    return bool(PLACEHOLDER.search(span)) or len(_argv(span)) <= 1


def patterns() -> list[tuple[str, str]]:
    out = []
    for page in PAGES:
        for span in INLINE.findall(" ".join(page.read_text(encoding="utf-8").split())):
            if _pattern(span):
                out.append((page.relative_to(ROOT).as_posix(), span))
    return out


def _argv(command: str) -> list[str]:
    """The arguments after the program (``mjrotor``, ``python -m mjrotor``, ``python -m mjrotor.run``)."""
    words = shlex.split(command, comments=True)
    if words[0] == "mjrotor":
        return words[1:]
    if len(words) < 3:
        return []
    module = words[2]  # python -m mjrotor[.X]
    tool = module.split(".", 1)[1] if "." in module else None
    return ([tool] if tool else []) + words[3:]


COMMANDS = doc_commands()


def _needs(argv: list[str]) -> str | None:
    """Why a command cannot run here (None: it can)."""
    if "--policy" in argv:
        try:
            import stable_baselines3  # noqa: F401
        except ImportError:
            return "needs stable-baselines3 (the [rl] extra) to fly a learned policy"
    if argv and argv[0] == "sitl" and not os.environ.get("MJROTOR_BETAFLIGHT"):
        return "needs the Betaflight SITL binary (MJROTOR_BETAFLIGHT)"
    if any(a.endswith((".ulg", ".bin")) and not Path(a).exists() for a in argv) or (
        argv and argv[0] in ("replay", "identify") and not os.environ.get("MJROTOR_FLIGHT_LOG")
    ):
        return "needs a real flight log (MJROTOR_FLIGHT_LOG)"
    return None


def _shortened(argv: list[str], out: Path) -> list[str]:
    if not argv or argv[0] in ("--help", "-h", "--version"):
        return argv
    if argv[0] == "run" and "--list" not in argv and "--help" not in argv:
        record = [] if "--camera" in argv else ["--no-record"]
        events = ["--param", "fail_time=0.3"] if "motor_failure" in argv else []  # within the short flight
        return [*argv, *SHORT_FLIGHT, *record, *events]
    if argv[0] == "sweep" and "--help" not in argv:
        return [*argv, "--dry-run", "--out", str(out / "sweep")]
    return argv


@pytest.fixture
def clone(tmp_path, monkeypatch):
    for name in LINKED_DIRS:
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MJROTOR_QUICK", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


def test_the_pages_show_commands():
    commands = [c for _, block in COMMANDS for c, _ in block]
    assert len(commands) > 40
    assert any(c.startswith("mjrotor run") for c in commands)


@pytest.mark.parametrize("where, block", COMMANDS, ids=[f"{w}: {b[0][0]}" for w, b in COMMANDS])
def test_doc_commands(where, block, clone, capsys):
    for command, code in block:
        run_one(where, command, code, clone, capsys)


def run_one(where: str, command: str, code: int, clone: Path, capsys) -> None:
    if command.startswith("python examples/"):
        assert (ROOT / shlex.split(command)[1]).is_file(), f"{where}: no such example"
        return  # tests/test_examples.py runs every example
    if command.startswith("python scripts/"):
        words = shlex.split(command, comments=True)
        script = ROOT / words[1]
        assert script.is_file(), f"{where}: no such script {words[1]}"
        module = SCRIPT_NEEDS.get(script.name)
        if module is not None:
            pytest.importorskip(module, reason=f"{script.name} needs {module} (the [rl] extra)")
        args = words[2:] if os.environ.get("MJROTOR_DOC_COMMANDS") == "all" else ["--help"]
        res = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=3600)
        assert res.returncode == 0, f"{where}: {command}: exit {res.returncode}\n{res.stderr[-2000:]}"
        return
    from mjrotor.cli.main import main

    argv = _argv(command)
    why = _needs(argv)
    if why is not None:
        pytest.skip(why)
    status = main(_shortened(argv, clone))
    err = capsys.readouterr().err
    assert status == code, f"{where}: {command}: exit {status}, expected {code}\n{err[-2000:]}"
    if code == 2:
        assert err.strip().count("\n") == 0 and err.startswith("error: "), f"{where}: not one line: {err!r}"


@pytest.mark.parametrize("where, pattern", patterns())
def test_command_patterns_name_real_commands(where, pattern):
    from mjrotor.cli.main import COMMANDS as SUBCOMMANDS

    words = _argv(pattern.replace("[", "").replace("]", ""))
    if words and not PLACEHOLDER.fullmatch(words[0]) and not words[0].startswith("-"):
        assert words[0] in {c.name for c in SUBCOMMANDS}, f"{where}: {pattern}: no command {words[0]!r}"


def test_nothing_is_written_into_the_repository():
    status = subprocess.run(["git", "status", "--porcelain", "--ignored", "--untracked-files=all"], cwd=ROOT,
                            capture_output=True, text=True).stdout
    for name in ("h6.xml", "h6.params", "h6.lua", "sitl.yaml"):
        assert f" {name}\n" not in status, f"{name} was left in the repository's root"


HISTORY = re.compile(r"\bissue\b|\blanded on\b|\bhas not landed\b|this session|this branch|main branch|\bsitting\b|"
                     r"\bthis wave\b|where that .* lands", re.IGNORECASE)


def test_no_development_history_in_the_docs():
    for page in [*PAGES, *sorted((ROOT / "examples").glob("*.*"))]:
        for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            assert not HISTORY.search(line), f"{page.relative_to(ROOT)}:{n}: {line.strip()}"
