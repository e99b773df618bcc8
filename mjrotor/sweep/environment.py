"""The software a run's numbers depend on, as one short fingerprint.

Workers compare theirs with the driver's before running anything, so a Ray cluster whose nodes
have another mjrotor, MuJoCo, numpy or propeller database cannot mix different numbers into one
table (equal inputs must give bit-identical metrics).
"""

from __future__ import annotations

import hashlib
import platform
from functools import lru_cache

from .._version import __version__
from ..propulsion.database import database_path


@lru_cache(maxsize=1)
def fingerprint() -> str:
    """``mjrotor-<version>/mujoco-<version>/numpy-<version>/props-<sha256[:12]>``."""
    import mujoco
    import numpy

    try:
        props = hashlib.sha256(database_path().read_bytes()).hexdigest()[:12]
    except OSError:
        props = "none"
    return (
        f"mjrotor-{__version__}/mujoco-{mujoco.__version__}/numpy-{numpy.__version__}/"
        f"python-{platform.python_version()}/props-{props}"
    )
