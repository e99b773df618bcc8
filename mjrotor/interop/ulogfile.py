"""The one place mjrotor opens a PX4 ULog: pyulog (the optional ``[px4]`` extra) behind one function.

Everything that reads a ULog (``import px4``'s initial parameters, a flight log replayed or
identified) calls :func:`open_ulog`, so that what protects a reader from a hostile or damaged file
(its size, a parser that does not end, what pyulog prints) is written once, here.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

from ..util.errors import InputError


def open_ulog(path: str | os.PathLike, *, header_only: bool = False,
              message_names: Sequence[str] | None = None) -> Any:
    """The ``pyulog.ULog`` of ``path``: its definitions only (``header_only``: the initial parameters
    and the logged formats, no data), or the data of ``message_names`` (None: every topic).
    InputError, one line naming the file, when it cannot be read."""
    source = str(path)
    try:
        from pyulog import ULog
    except ImportError:
        raise InputError(f"{source}: reading a ULog needs pyulog: pip install 'mjrotor[px4]'") from None
    try:
        names = None if message_names is None else list(message_names)
        return ULog(source, message_name_filter_list=names, parse_header_only=header_only)
    except Exception as exc:  # pyulog raises bare Exceptions and its own ULogException on bad files
        raise InputError(f"{source}: not a readable ULog file: {exc}") from None
