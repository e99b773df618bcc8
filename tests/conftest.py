import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import mjrotor.cli  # noqa: E402,F401  (before MuJoCo is imported: MUJOCO_GL=egl when there is no display)
from mjrotor.model.airframe import shipped_airframes  # noqa: E402

SHIPPED = sorted(shipped_airframes())
FLAT = [n for n in SHIPPED if n != "hex_tilted"]


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return DATA
