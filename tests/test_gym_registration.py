"""The Gymnasium ids as users write them, each in a fresh interpreter: registered by ``import mjrotor``
without importing Gymnasium or numba, and ``gymnasium.make("mjrotor.envs:mjrotor/Hover-v0")`` with no import."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytest.importorskip("gymnasium")


def run(code: str, tmp_path) -> str:
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return res.stdout.strip()


def test_import_mjrotor_pays_for_neither_gymnasium_nor_numba(tmp_path):
    assert run("import sys, mjrotor; print('gymnasium' in sys.modules, 'numba' in sys.modules)", tmp_path) == \
        "False False"


def test_the_readme_form_needs_no_import(tmp_path):
    code = ("import gymnasium\nenv = gymnasium.make('mjrotor.envs:mjrotor/Hover-v0', airframe='x4')\n"
            "obs, _ = env.reset(seed=0)\nprint(type(env.unwrapped).__name__, obs.shape)")
    assert run(code, tmp_path).startswith("RotorEnv (")


@pytest.mark.parametrize("order", ["import mjrotor, gymnasium", "import gymnasium, mjrotor"])
def test_import_mjrotor_registers_the_ids_in_either_order(tmp_path, order):
    code = f"{order}\nprint(sorted(k for k in gymnasium.registry if k.startswith('mjrotor/')))"
    assert run(code, tmp_path) == "['mjrotor/Hover-v0', 'mjrotor/Track-v0', 'mjrotor/Waypoints-v0']"
