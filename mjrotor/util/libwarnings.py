"""What libraries say while a command runs: captured, so that an error stays one line.

MuJoCo prints its warnings (``XML contains a 'NaN'``, ``Nan, Inf or huge value in QACC``) on stderr
and appends them to ``MUJOCO_LOG.TXT`` in the current folder; numpy and pyulog warn through Python's
``warnings``. :func:`captured_warnings` routes both into one list while a command runs: when it
fails, its one-line error is all that is printed; when it succeeds, each distinct message follows as
one ``mjrotor: note:`` line on stderr (never on stdout, which holds only what the command writes).
"""

from __future__ import annotations

import contextlib
import sys
import threading
import warnings
from collections.abc import Iterator
from typing import Any


class Captured:
    """The messages of one command, in order, each once."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.messages: list[str] = []

    def add(self, text: str) -> None:
        line = " ".join(str(text).split())
        if not line:
            return
        with self._lock:
            if line not in self.messages:
                self.messages.append(line)

    def print_notes(self, limit: int = 10) -> None:
        for line in self.messages[:limit]:
            print(f"mjrotor: note: {line[:300]}", file=sys.stderr, flush=True)
        if len(self.messages) > limit:
            print(f"mjrotor: note: ... and {len(self.messages) - limit} more warning(s)", file=sys.stderr, flush=True)


_ACTIVE: list[Captured] = []  # the capture in force (a command run inside another shares it)


@contextlib.contextmanager
def captured_warnings() -> Iterator[tuple[Captured, bool]]:
    """Capture Python warnings and MuJoCo's warnings (its handler, process-wide, restored on exit)
    into a :class:`Captured`; yields it and whether this is the outermost capture (the one whose
    caller prints the notes). Inside another capture it shares that one."""
    if _ACTIVE:
        yield _ACTIVE[-1], False
        return
    box = Captured()
    previous_handler: Any = None
    mj: Any = None
    if _importable("mujoco"):
        import importlib

        mj = importlib.import_module("mujoco")
        previous_handler = mj.get_mju_user_warning()
        mj.set_mju_user_warning(lambda text: box.add(f"MuJoCo: {text}"))
    old_showwarning = warnings.showwarning

    def show(message: Any, category: Any, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
        box.add(str(message))

    _ACTIVE.append(box)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = show
        try:
            yield box, True
        finally:
            _ACTIVE.pop()
            warnings.showwarning = old_showwarning
            if mj is not None:
                mj.set_mju_user_warning(previous_handler)


def _importable(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(name) is not None


class MujocoWarning(UserWarning):
    """A warning MuJoCo gave (``XML contains a 'NaN'``, ``Nan, Inf or huge value in QACC``)."""


@contextlib.contextmanager
def mujoco_warnings_kept() -> Iterator[None]:
    """Keep MuJoCo from printing its warnings (and writing MUJOCO_LOG.TXT) while a model is loaded
    outside a command: they become Python warnings (:class:`MujocoWarning`) when the block ends
    normally and are dropped when it raises (its error says what went wrong). Inside a command's
    :func:`captured_warnings` the command's capture collects them instead."""
    if _ACTIVE:
        yield
        return
    import mujoco

    said: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(said.append)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)
    for text in dict.fromkeys(said):
        warnings.warn(MujocoWarning(f"MuJoCo: {' '.join(text.split())}"), stacklevel=3)


def quiet_rerun_logs() -> None:
    """Keep Rerun's Rust logger quiet; call before anything imports rerun (it reads ``RUST_LOG``
    once, at import). Rerun logs a failed write (a full disk) as ERROR and WARN lines on stderr;
    mjrotor's writer reports the failure itself, in one line (:mod:`mjrotor.recording.writer`).
    A ``RUST_LOG`` the user set is kept."""
    import os

    os.environ.setdefault("RUST_LOG", "off")
