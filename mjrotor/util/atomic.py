"""Atomic file output: write to a temporary file beside the target, then rename it into place.

A crash or an interrupt leaves either the old file or the new one, never half of one.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import stat
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

STALE_AFTER_S = 10.0  # an unlocked temporary file older than this belongs to a writer that died
TEMP_MARK = ".mjrotor-"  # in every temporary file's name: .NAME.mjrotor-XXXXXXXX.part
TEMP_SUFFIX = ".part"
# mkstemp's 8 random characters (tempfile's alphabet); nothing else in the folder has this name
TEMP_NAME = re.compile(r"\.(?P<target>.+)" + re.escape(TEMP_MARK) + r"[a-z0-9_]{8}" + re.escape(TEMP_SUFFIX))


def is_temporary_name(name: str) -> bool:
    """Whether ``name`` is one :func:`atomic_path` gives its temporary files (``.NAME.mjrotor-XXXXXXXX.part``)."""
    return TEMP_NAME.fullmatch(name) is not None


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; on success it replaces the target.

    The temporary file (``.NAME.mjrotor-XXXXXXXX.part``) stays locked (``flock``) while it is
    written, so :func:`clean_stale_temporaries` can tell the file of a writer that was killed from
    the file of one still at work."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}{TEMP_MARK}", suffix=TEMP_SUFFIX, dir=target.parent)
    tmp_path = Path(tmp)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the mode open() would
        yield tmp_path
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()
        os.close(fd)  # releases the lock


def clean_stale_temporaries(folder: str | os.PathLike, stale_after_s: float = STALE_AFTER_S) -> list[Path]:
    """Remove the temporary files that writers killed mid-write (SIGKILL, a power cut) left in
    ``folder``: only mjrotor's own (their exact name, :func:`is_temporary_name`), regular files
    owned by this user, in a folder that is not a symbolic link, that no process holds locked and
    not touched for ``stale_after_s``. A link is never followed (not the folder, not a file), and
    a file is removed only if it is still the one that was checked and locked. Returns the files removed."""
    folder = Path(folder)
    removed: list[Path] = []
    try:
        if folder.is_symlink() or not folder.is_dir():
            return removed
        names = [n for n in os.listdir(folder) if is_temporary_name(n)]
    except OSError:
        return removed
    now = time.time()
    for name in names:
        p = folder / name
        try:
            st = os.lstat(p)
            if not stat.S_ISREG(st.st_mode) or st.st_uid != os.getuid() or now - st.st_mtime < stale_after_s:
                continue
            fd = os.open(p, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            opened = os.fstat(fd)
            now_there = os.lstat(p)
            if (opened.st_dev, opened.st_ino) == (now_there.st_dev, now_there.st_ino) == (st.st_dev, st.st_ino):
                p.unlink()
                removed.append(p)
        except OSError:  # a live writer holds it, or it went away
            continue
        finally:
            os.close(fd)
    return removed


def atomic_write_bytes(target: str | os.PathLike, data: bytes) -> None:
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())


def atomic_write_text(target: str | os.PathLike, text: str) -> None:
    atomic_write_bytes(target, text.encode("utf-8"))
