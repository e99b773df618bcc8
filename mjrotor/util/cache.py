"""Where mjrotor keeps what it builds once per machine (a firmware binary, compiled tables): one folder."""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    """``$MJROTOR_CACHE``, else ``$XDG_CACHE_HOME/mjrotor``, else ``~/.cache/mjrotor``."""
    env = os.environ.get("MJROTOR_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "mjrotor"
