"""The package's architecture, enforced: layers import downward only, and no import cycles.

Every module of ``mjrotor`` is parsed with :mod:`ast`; every import counts, including those inside
functions and under ``if TYPE_CHECKING:``. Layers, lowest first (a module may import only from its
own layer or lower ones; docs/architecture.md):

    1  util (and _version)   errors, constants, YAML reading, atomic files, rotations, JSON
    2  propulsion            propeller database, thrust-stand fitting, battery, coax, power train
       types                 the data that flows between the layers: vehicle state, commands and policies, trajectories
    3  model                 airframe, layouts, CAS matrix, geometry, MJCF
    4  physics, interop,     engines, analytic model, cross-check; PX4/ArduPilot/RotorPy;
       world                 scenes, vehicles attached into one world (flown by the physics engine)
    5  control, performance  controller, allocator, gains, references; design analyses, endurance
    6  scenarios             scenario registry, open- and closed-loop scenarios, fly
       firmware              a flight controller's firmware in the loop (Betaflight SITL): build, link, bridge
    7  recording, logs       Rerun .rrd writer and reader; flight logs read, written, replayed, identified
    8  sweep, envs           sweeps (local / Ray); Gymnasium environments for learning
    9  cli                   the mjrotor command and its sub-commands
    10 entry points          mjrotor/__init__.py (lazy public names), mjrotor/__main__.py and the
                             python -m shims (mjrotor/run.py, analyze.py, props.py, mjcf.py,
                             mjrotor/sweep/__main__.py)
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "mjrotor"

LAYERS = {
    "util": 1,
    "_version": 1,
    "propulsion": 2,
    "types": 2,
    "model": 3,
    "physics": 4,
    "sensors": 4,
    "interop": 4,
    "world": 4,
    "control": 5,
    "estimation": 5,
    "performance": 5,
    "scenarios": 6,
    "firmware": 6,
    "recording": 7,
    "logs": 7,
    "sweep": 8,
    "envs": 8,
    "cli": 9,
}
ENTRY = 10
ENTRY_MODULES = {"mjrotor", "mjrotor.__main__", "mjrotor.run", "mjrotor.analyze", "mjrotor.props", "mjrotor.mjcf"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer_of(module: str) -> int:
    if module in ENTRY_MODULES or module.endswith(".__main__"):
        return ENTRY
    parts = module.split(".")
    if len(parts) < 2 or parts[1] not in LAYERS:
        raise AssertionError(f"{module} is in no layer: put it in a sub-package of the table in this test")
    return LAYERS[parts[1]]


def imported_modules(module: str, path: Path, known: set[str]) -> set[str]:
    """The mjrotor modules ``module`` imports (anywhere in its text), as dotted names."""
    is_package = path.name == "__init__.py"
    package = module if is_package else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "mjrotor")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "mjrotor":
                continue
            for alias in node.names:  # ``from pkg import submodule`` imports the submodule
                sub = f"{target}.{alias.name}"
                found.add(sub if sub in known else target)
    return found


def edges() -> dict[str, set[str]]:
    """module -> the modules it makes Python execute: each import and the packages above it
    (except the importer's own enclosing packages, which are already being imported)."""
    mods = modules()
    known = set(mods)
    graph: dict[str, set[str]] = {}
    for name, path in mods.items():
        own = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 2)}
        out = set()
        for target in imported_modules(name, path, known):
            assert target in known, f"{name} imports {target}, which is not a module of mjrotor"
            parts = target.split(".")
            for i in range(1, len(parts) + 1):
                step = ".".join(parts[:i])
                if step not in own or step == target:
                    out.add(step)
        out.discard(name)
        graph[name] = out
    return graph


def test_every_module_has_a_layer():
    for name in modules():
        layer_of(name)


def test_layers_import_downward_only():
    wrong = [
        f"{a} (layer {layer_of(a)}) imports {b} (layer {layer_of(b)})"
        for a, targets in edges().items()
        for b in sorted(targets)
        if layer_of(b) > layer_of(a)
    ]
    assert not wrong, "imports from a higher layer:\n" + "\n".join(wrong)


def test_no_import_cycles():
    graph = edges()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_checker_sees_cycles_and_upward_imports(tmp_path, monkeypatch):
    """The two tests above can fail: a fake package with an upward import and a cycle trips them."""
    pkg = tmp_path / "mjrotor"
    for rel, text in {
        "__init__.py": "",
        "util/__init__.py": "",
        "util/a.py": "def f():\n    from ..cli import b  # inside a function: still counted\n",
        "cli/__init__.py": "",
        "cli/b.py": "from ..util import a\n",
    }.items():
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text(text)
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", pkg)
    with pytest.raises(AssertionError, match="mjrotor.util.a .layer 1. imports mjrotor.cli.b .layer 9."):
        test_layers_import_downward_only()
    with pytest.raises(AssertionError, match="import cycles: mjrotor.cli.b <-> mjrotor.util.a"):
        test_no_import_cycles()


def test_no_module_name_is_another_plus_a_suffix():
    """run / runner, batch / batching, control / controller: one name must not be another's with an ending added."""
    names = {p.stem for p in PACKAGE.rglob("*.py") if p.stem not in ("__init__", "__main__")}
    names |= {p.parent.name for p in PACKAGE.rglob("__init__.py") if p.parent != PACKAGE}
    clashes = sorted((a, b) for a in names for b in names if a != b and b.startswith(a))
    assert not clashes, f"module names that differ by a suffix: {clashes}"


# ---------------------------------------------------------------------------------------------
# nothing in the repository points outside it

NEEDLE = "shared" + "/"  # built, so that this file does not contain it either
SKIP_DIRS = {".git", ".venv", "__pycache__", ".pytest_cache", ".ruff_cache", ".mypy_cache", "build", "dist",
             "runs", "sweeps_out"}  # fmt: skip


def repository_files() -> list[Path]:
    """The files git tracks (and those not ignored); without git, a walk that skips what .gitignore ignores."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT, capture_output=True, check=True, timeout=30,
        ).stdout  # fmt: skip
        return [ROOT / p for p in out.decode().split("\0") if p and (ROOT / p).is_file()]
    except (OSError, subprocess.SubprocessError):
        files = []
        for base, dirs, names in os.walk(ROOT):
            dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.endswith(".egg-info")]
            files += [Path(base) / n for n in names if not n.endswith((".pyc", ".rrd"))]
        return files


def test_no_file_names_the_design_folder_outside_the_repository():
    files = repository_files()
    assert any(p.name == "README.md" for p in files)
    naming = [str(p.relative_to(ROOT)) for p in files if NEEDLE.encode() in p.read_bytes()]
    assert not naming, f"these files name {NEEDLE!r}, a folder outside the repository: {naming}"
