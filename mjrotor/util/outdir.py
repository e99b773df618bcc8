"""Output folders: proved writable before any work starts, and OS errors said in one line."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import InputError


def writable_folder(out: str | os.PathLike, flag: str = "--out") -> Path:
    """Create ``out`` if needed and prove a file can be written there; InputError (naming ``flag``)
    if it is a file, under a read-only or pseudo file system (``/proc``), or not writable."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{flag} {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".mjrotor-probe-", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{flag} {out}: cannot write there ({exc.strerror or exc})") from None
    return out


def describe_os_error(exc: OSError) -> str:
    """``FILE: reason`` of an OSError, without Python's ``[Errno N]`` prefix."""
    reason = exc.strerror or str(exc)
    return f"{exc.filename}: {reason}" if exc.filename else reason
