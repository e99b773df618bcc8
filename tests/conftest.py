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


import sitl_build  # noqa: E402  (tests/sitl_build.py: the Betaflight binaries of test_sitl_betaflight.py)


def pytest_collection_modifyitems(session, config, items):
    """The firmware-in-the-loop tests (test_sitl_betaflight.py) run last, one at a time (the SITL's
    ports are fixed): their binary builds in the background, on the other core, while the rest runs."""
    sitl = [item for item in items if item.path.name == sitl_build.SITL_TESTS]
    if sitl:
        items[:] = [item for item in items if item.path.name != sitl_build.SITL_TESTS] + sitl
        sitl_build.start()


def pytest_unconfigure(config):
    sitl_build.stop()
