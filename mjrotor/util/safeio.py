"""Reading an input file within bounds: a regular file only, its size checked before it is read.

Every reader of a user's file (airframes, sweeps, references, wind and vehicles files, scenes and
their includes, thrust-stand CSVs, PX4 parameter files and ULogs, policies) goes through
:func:`read_regular_file`, so that a FIFO, a device, a socket or a folder is refused at once (never
opened for a blocking read: a FIFO would wait for a writer for ever) and a file larger than the
reader's limit is refused from its size, before a byte of it is read.
"""

from __future__ import annotations

import errno
import os
import stat

from .errors import InputError

_KINDS = (
    (stat.S_ISDIR, "is a directory"),
    (stat.S_ISFIFO, "is a FIFO (named pipe)"),
    (stat.S_ISCHR, "is a character device"),
    (stat.S_ISBLK, "is a block device"),
    (stat.S_ISSOCK, "is a socket"),
)


class FileRefused(InputError):
    """A file that cannot be read as input. ``reason`` says why without the path (``no such file``,
    ``is a FIFO (named pipe); expected a regular file``, ``refused: ... larger than the limit``), so
    that a reader with its own message format (``FILE:LINE: ...``) can place it; ``str()`` is
    ``PATH: reason``."""

    def __init__(self, path: str | os.PathLike, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


def file_kind(mode: int) -> str | None:
    """What a file that is not regular is (``is a FIFO (named pipe)``), None for a regular file."""
    for test, words in _KINDS:
        if test(mode):
            return words
    return None if stat.S_ISREG(mode) else "is not a regular file"


def check_regular_file(path: str | os.PathLike, limit: int | None = None, *, limit_name: str = "") -> int:
    """The size of ``path`` when it is a regular file (symbolic links followed) of at most ``limit``
    bytes; FileRefused otherwise. Nothing is opened: for files another library reads itself."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise _refused(path, exc) from None
    _check(path, st, limit, limit_name)
    return st.st_size


def read_regular_head(path: str | os.PathLike, n: int) -> bytes:
    """The first ``n`` bytes (fewer for a shorter file) of the regular file ``path``; FileRefused
    as :func:`read_regular_file` does, but a larger file is not refused."""
    return _read(path, n, None, "")


def read_regular_file(path: str | os.PathLike, limit: int, *, limit_name: str = "") -> bytes:
    """The bytes of the regular file ``path``: at most ``limit`` bytes are read. FileRefused for a
    missing or unreadable file, anything but a regular file (checked on the opened descriptor,
    which is opened non-blocking so that a FIFO never waits for a writer), and a file over
    ``limit`` (from its size, before reading; a file that grows while it is read is refused
    at ``limit + 1`` bytes). ``limit_name`` is the variable that raises the limit, for the message."""
    return _read(path, limit + 1, limit, limit_name)


def _read(path: str | os.PathLike, most: int, limit: int | None, limit_name: str) -> bytes:
    """At most ``most`` bytes of the regular file ``path`` (its size checked against ``limit``)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise _refused(path, exc) from None
    try:
        st = os.fstat(fd)
        _check(path, st, limit, limit_name)
        chunks: list[bytes] = []
        got = 0
        while got < most:
            chunk = os.read(fd, min(1 << 20, most - got))
            if not chunk:
                break
            chunks.append(chunk)
            got += len(chunk)
    except OSError as exc:
        raise _refused(path, exc) from None
    finally:
        os.close(fd)
    if limit is not None and got > limit:
        raise FileRefused(path, _too_large(limit, limit_name))
    return b"".join(chunks)


def read_regular_text(path: str | os.PathLike, limit: int, *, limit_name: str = "", what: str = "text") -> str:
    """:func:`read_regular_file` decoded as UTF-8; FileRefused ``not a text (UTF-8) file``."""
    raw = read_regular_file(path, limit, limit_name=limit_name)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise FileRefused(path, f"not a {what} (UTF-8) file") from None


def _check(path: str | os.PathLike, st: os.stat_result, limit: int | None, limit_name: str) -> None:
    kind = file_kind(st.st_mode)
    if kind is not None:
        raise FileRefused(path, f"{kind}; expected a regular file")
    if limit is not None and st.st_size > limit:
        raise FileRefused(path, _too_large(limit, limit_name))


def _too_large(limit: int, limit_name: str) -> str:
    which = f" ({limit_name})" if limit_name else ""
    return f"refused: the file is larger than the limit of {limit:,} bytes{which}"


def _refused(path: str | os.PathLike, exc: OSError) -> FileRefused:
    if exc.errno == errno.ENOENT:
        reason = "no such file"
    elif exc.errno == errno.ENOTDIR:
        reason = "no such file (a part of the path is not a directory)"
    elif exc.errno == errno.ELOOP:
        reason = "cannot read: too many levels of symbolic links"
    else:
        reason = f"cannot read: {exc.strerror or exc}"
    return FileRefused(path, reason)
