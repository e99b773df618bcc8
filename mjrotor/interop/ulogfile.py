"""The one place mjrotor opens a PX4 ULog: pyulog (the optional ``[px4]`` extra) behind one function.

Everything that reads a ULog (``import px4``'s initial parameters, a flight log replayed or
identified) calls :func:`open_ulog`, so that what protects a reader from a hostile or damaged file
is written once, here:

* **size**: a regular file of at most ``MJROTOR_ULOG_MAX_BYTES`` (128 MiB), refused from its size
  (a FIFO or a device is refused, never opened for a blocking read); its bytes are read once and
  pyulog parses that copy;
* **structure first**: the message stream is walked (each message's 3-byte header: size and type)
  before pyulog sees it, and cut at the first message that is not whole or not of a type pyulog
  reads in that section (pyulog's own recovery from such a message moves back and forth through the
  file: a 37-byte file made it loop for ever, 20 MiB of zeros took 13 s). A file cut or damaged
  part-way is read up to there, with a warning that says where; one with no whole message after
  the header is refused. The nested formats of the logged topics are expanded in the walk, so a
  format that nests arrays of arrays (a small file asking for millions of fields) is refused,
  as are appended-data offsets outside the file;
* **bounded work**: pyulog reads from a buffer that counts its reads and ends the parse past a
  budget linear in the file's size (the walk makes this unreachable; it stays as a guard);
* **quiet**: what pyulog prints (``File corruption detected``, warnings) is captured, never on
  stdout (``mjrotor import px4 F > out.yaml`` stays valid YAML), and said once as a warning.
"""

from __future__ import annotations

import contextlib
import io
import os
import struct
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..util.envlimit import env_limit
from ..util.errors import InputError
from ..util.safeio import FileRefused, read_regular_file

MAX_ULOG_BYTES = 128 * 1024**2  # a long PX4 flight log is tens of MB
MAX_LOGGED_FIELDS = 200_000  # the fields of every logged topic, nested formats expanded (PX4: a few thousand)
MAX_FIELDS_PER_TOPIC = 20_000
HEADER = b"\x55\x4c\x6f\x67\x01\x12\x35"  # "ULog" 0x01 0x12 0x35, then the version byte and a uint64 timestamp
HEADER_SIZE = 16
# the message types pyulog reads in each section (pyulog 1.x, core.py); the definitions end at the
# first subscription or logged string
DEFINITION_TYPES = frozenset(b"BIMFPQ")
SECTION_END_TYPES = frozenset(b"ALC")
DATA_TYPES = frozenset(b"IMPQALCDOS")
BASIC_TYPES = frozenset(("int8_t", "uint8_t", "int16_t", "uint16_t", "int32_t", "uint32_t", "int64_t",
                         "uint64_t", "float", "double", "bool", "char"))


class UlogWarning(UserWarning):
    """A ULog that could be read only in part, or what pyulog said while reading it."""


def max_ulog_bytes() -> int:
    """The size limit in force: ``MJROTOR_ULOG_MAX_BYTES`` if set, else :data:`MAX_ULOG_BYTES`."""
    return env_limit("MJROTOR_ULOG_MAX_BYTES", MAX_ULOG_BYTES)


@dataclass(frozen=True)
class Structure:
    """What the walk of a ULog's messages found."""

    end: int  # bytes that form whole, readable messages (the header included)
    size: int  # the file's size
    messages: int
    damage: str | None  # why the walk stopped before the end (None: it reached the end)


def open_ulog(path: str | os.PathLike, *, header_only: bool = False,
              message_names: Sequence[str] | None = None) -> Any:
    """The ``pyulog.ULog`` of ``path``: its definitions only (``header_only``: the initial parameters
    and the logged formats, no data), or the data of ``message_names`` (None: every topic).
    InputError, one line naming the file, when it cannot be read; a :class:`UlogWarning` when it is
    read only up to a damaged or cut message."""
    source = str(path)
    try:
        from pyulog import ULog
    except ImportError:
        raise InputError(f"{source}: reading a ULog needs pyulog: pip install 'mjrotor[px4]'") from None
    try:
        raw = read_regular_file(path, max_ulog_bytes(), limit_name="MJROTOR_ULOG_MAX_BYTES")
    except FileRefused as exc:
        raise InputError(f"{source}: {exc.reason.replace('a regular file', 'a ULog file')}") from None
    found = check_structure(raw, source, header_only=header_only)
    if found.damage is not None:
        warnings.warn(UlogWarning(f"{source}: {found.damage}; read up to byte {found.end:,} of {found.size:,}"),
                      stacklevel=2)
    printed = io.StringIO()
    try:
        names = None if message_names is None else list(message_names)
        with contextlib.redirect_stdout(printed):
            ulog = ULog(_Budgeted(raw[: found.end], found.messages), message_name_filter_list=names,
                        parse_header_only=header_only)
    except _OverBudget:
        raise InputError(f"{source}: refused: parsing it took more reads than a file of its size needs") from None
    except Exception as exc:  # pyulog raises bare Exceptions and its own ULogException on bad files
        text = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise InputError(f"{source}: not a readable ULog file: {text}") from None
    said = " ".join(printed.getvalue().split())
    if said:
        warnings.warn(UlogWarning(f"{source}: pyulog: {said[:200]}"), stacklevel=2)
    return ulog


def check_structure(raw: bytes, source: str, *, header_only: bool = False) -> Structure:
    """Walk the messages of a ULog's bytes: InputError for a file that is not a ULog, has no whole
    message, nests its formats beyond the limits or points its appended data outside itself;
    otherwise where its readable part ends."""
    size = len(raw)
    if size < HEADER_SIZE or raw[:7] != HEADER:
        raise InputError(f"{source}: not a ULog file (it does not start with the ULog header bytes)")
    pos, messages, in_definitions = HEADER_SIZE, 0, True
    damage: str | None = None
    formats: dict[str, list[tuple[str, int]]] = {}
    subscribed: list[str] = []
    appended: list[int] = []
    while pos < size:
        if pos + 3 > size:
            damage = f"cut in a message header at byte {pos:,}"
            break
        msg_size, msg_type = struct.unpack_from("<HB", raw, pos)
        allowed = (DEFINITION_TYPES | SECTION_END_TYPES) if in_definitions else DATA_TYPES
        if msg_type not in allowed or msg_size == 0:
            shown = chr(msg_type) if 32 < msg_type < 127 else f"0x{msg_type:02x}"
            damage = f"damaged: a message of type {shown} and {msg_size} bytes at byte {pos:,}"
            break
        end = pos + 3 + msg_size
        if end > size:
            damage = f"cut: the message at byte {pos:,} needs {msg_size} bytes, {size - pos - 3} remain"
            break
        body = raw[pos + 3 : end]
        if in_definitions and msg_type in SECTION_END_TYPES:
            in_definitions = False
            if header_only:
                break
        if msg_type == ord("B"):
            if pos != HEADER_SIZE:
                damage = f"damaged: a flag-bits message at byte {pos:,} (it must come first)"
                break
            if len(body) >= 40:
                appended = [x for x in struct.unpack_from("<3Q", body, 16) if x]
        elif msg_type == ord("F"):
            _add_format(formats, body)
        elif msg_type == ord("A") and len(body) > 3:
            subscribed.append(body[3:].decode("utf-8", "replace"))
        pos, messages = end, messages + 1
    if messages == 0:
        raise InputError(f"{source}: not a readable ULog file: {damage or 'no message after the header'}")
    for offset in appended:
        if not HEADER_SIZE < offset <= size:
            raise InputError(f"{source}: not a readable ULog file: its appended data is said to start at byte "
                             f"{offset:,}, outside the file ({size:,} bytes)")
    if not header_only:
        _check_fields(formats, subscribed, source)
    return Structure(pos, size, messages, damage)


def _add_format(formats: dict[str, list[tuple[str, int]]], body: bytes) -> None:
    """Record a format message ``name:type[n] field;...`` as pyulog reads it (a format pyulog cannot
    read is left to pyulog's own error)."""
    text = body.split(b"\0", 1)[0].decode("utf-8", "replace")
    name, sep, rest = text.partition(":")
    if not sep:
        return
    fields = []
    for item in rest.split(";"):
        if not item:
            continue
        type_str = item.split(" ")[0]
        base, bracket, tail = type_str.partition("[")
        count = 1
        if bracket:
            try:
                count = max(1, int(tail.split("]")[0]))
            except ValueError:
                return
        fields.append((base, count))
    formats[name] = fields


def _check_fields(formats: dict[str, list[tuple[str, int]]], subscribed: Sequence[str], source: str) -> None:
    """Refuse subscriptions whose formats, nested types expanded as pyulog flattens them, hold more
    fields than :data:`MAX_FIELDS_PER_TOPIC` each or :data:`MAX_LOGGED_FIELDS` in all (or nest
    themselves)."""
    memo: dict[str, int] = {}

    def count(name: str, stack: tuple[str, ...]) -> int:
        if name in memo:
            return memo[name]
        if name in stack:
            raise InputError(f"{source}: not a readable ULog file: the format {name[:40]!r} contains itself")
        total = 0
        for base, n in formats.get(name, ()):
            total += n * (1 if base in BASIC_TYPES else count(base, (*stack, name)))
            if total > MAX_FIELDS_PER_TOPIC:
                break
        memo[name] = total
        return total

    total = 0
    for name in subscribed:
        n = count(name, ())
        if n > MAX_FIELDS_PER_TOPIC:
            raise InputError(f"{source}: refused: the topic {name[:40]!r} expands to more than "
                             f"{MAX_FIELDS_PER_TOPIC:,} fields (its formats nest arrays of arrays)")
        total += n
        if total > MAX_LOGGED_FIELDS:
            raise InputError(f"{source}: refused: its topics expand to more than {MAX_LOGGED_FIELDS:,} fields")


class _OverBudget(Exception):
    pass


class _Budgeted(io.BytesIO):
    """A buffer pyulog reads the log from, which ends the parse (:class:`_OverBudget`) after more
    reads than a walk of ``messages`` messages needs several times over."""

    def __init__(self, data: bytes, messages: int) -> None:
        super().__init__(data)
        self._left = 8 * messages + 1000
        self._bytes_left = 4 * len(data) + 1_000_000

    def read(self, n: int | None = -1) -> bytes:
        out = super().read(n)
        self._left -= 1
        self._bytes_left -= len(out)
        if self._left < 0 or self._bytes_left < 0:
            raise _OverBudget()
        return out
