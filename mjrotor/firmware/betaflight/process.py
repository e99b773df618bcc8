"""One Betaflight SITL process: its ports, its working folder, its lifetime, its CLI.

The SITL's ports are fixed (UDP 9001-9004, TCP 5761), and a second instance would silently share
the UDP ones; :func:`check_ports` refuses to start while any is taken. Each flight starts the
firmware in a fresh working folder (its ``save`` writes ``eeprom.bin`` there: one airframe's mixer
must not fly the next); the folder, with the firmware's log, is removed after a flight and kept
after a failure (the error names it).

:class:`SitlProcess` ends its firmware when the flight ends, fails or is interrupted: ``stop()``
(SIGTERM, then SIGKILL), called by the context manager, an ``atexit`` hook, and the kernel's
parent-death signal (``PR_SET_PDEATHSIG``) should the Python process itself be killed.

:class:`Cli` speaks Betaflight's CLI on TCP 5761 (``#`` enters it; each command answers with its
output and the ``# `` prompt; an error is a ``###ERROR...###`` line). In lock step the firmware's
clock moves only with state packets, so the CLI is served only while they flow: ``pump`` (one
tick of the link) is called while waiting for an answer.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import errno
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import weakref
from collections.abc import Callable
from pathlib import Path

from ..errors import FirmwareError, FirmwareSetupError
from .packets import PORT_CLI, PORT_MOTORS, PORT_MOTORS_RAW, PORT_RC, PORT_STATE

HOST = "127.0.0.1"
START_TIMEOUT_S = 10.0  # the CLI port must accept a connection this soon after the start
STOP_TIMEOUT_S = 3.0  # SIGTERM, then SIGKILL after this long
CLI_TIMEOUT_S = 15.0  # one CLI command's answer (firmware time runs only while packets flow; a loaded machine is slow)
LOG_NAME = "betaflight.log"
PR_SET_PDEATHSIG = 1

_LIVE: weakref.WeakSet[SitlProcess] = weakref.WeakSet()


def _stop_all() -> None:
    for proc in list(_LIVE):
        proc.stop()


atexit.register(_stop_all)


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass
    os.setsid()  # its own session: a Ctrl-C reaches mjrotor, which stops it in order


def port_taken(kind: int, port: int) -> bool:
    """Whether ``port`` (UDP or TCP) is bound by someone on this machine (any address)."""
    s = socket.socket(socket.AF_INET, kind)
    try:
        if kind == socket.SOCK_STREAM:  # a listener makes the bind fail; a connection in TIME_WAIT must not
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("0.0.0.0", port))
        return False
    except OSError as exc:
        if exc.errno in (errno.EADDRINUSE, errno.EACCES):
            return True
        raise
    finally:
        s.close()


def wait_port_reusable(port: int, timeout: float = 5.0) -> None:
    """Wait until TCP ``port`` can be listened on again (the configuring firmware's connection may
    linger in the kernel for a moment after it exits); FirmwareSetupError after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((HOST, port))
            s.listen(1)
            return
        except OSError:
            if time.monotonic() > deadline:
                raise FirmwareSetupError(f"TCP port {port} stayed taken for {timeout:g} s after the firmware's "
                                         "configuring run ended: another program holds it") from None
            time.sleep(0.02)
        finally:
            s.close()


def check_ports() -> None:
    """FirmwareSetupError naming the port when one of the SITL's fixed ports is taken."""
    for kind, port, what in (
        (socket.SOCK_DGRAM, PORT_STATE, "state"), (socket.SOCK_DGRAM, PORT_RC, "RC"),
        (socket.SOCK_DGRAM, PORT_MOTORS_RAW, "motor"), (socket.SOCK_DGRAM, PORT_MOTORS, "motor"),
        (socket.SOCK_STREAM, PORT_CLI, "CLI"),
    ):
        if port_taken(kind, port):
            proto = "UDP" if kind == socket.SOCK_DGRAM else "TCP"
            raise FirmwareSetupError(
                f"{proto} port {port} (Betaflight SITL's {what} port) is taken: another SITL or simulator is running "
                f"on this machine (its ports are fixed: UDP 9001-9004, TCP 5761); stop it first (ss -lunpt shows it)"
            )


def bind_udp(port: int, timeout: float | None) -> socket.socket:
    """A UDP socket bound to 127.0.0.1:``port`` (FirmwareSetupError when it is taken)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind((HOST, port))
    except OSError as exc:
        s.close()
        raise FirmwareSetupError(f"UDP port {port} is taken ({exc.strerror}): another SITL or simulator is running on "
                                 "this machine") from None
    s.settimeout(timeout)
    return s


class CliPortTaken(FirmwareSetupError):
    """The firmware could not listen on its CLI port (it logged ``bind port 5761 for UART1 failed``)."""


class SitlProcess:
    """The firmware ``binary`` running in ``workdir``; its output goes to ``workdir/betaflight.log``."""

    def __init__(self, binary: Path, workdir: Path) -> None:
        self.binary = binary
        self.workdir = workdir
        self.log_path = workdir / LOG_NAME
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        with open(self.log_path, "ab") as log:
            try:
                self.proc = subprocess.Popen([str(self.binary), HOST], cwd=self.workdir, stdin=subprocess.DEVNULL,
                                             stdout=log, stderr=subprocess.STDOUT, preexec_fn=_die_with_parent)
            except OSError as exc:
                raise FirmwareSetupError(f"cannot start {self.binary}: {exc.strerror}") from None
        _LIVE.add(self)

    @property
    def pid(self) -> int | None:
        return None if self.proc is None else self.proc.pid

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def exit_code(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def tail(self, n: int = 3) -> str:
        """The last ``n`` lines of the firmware's log, on one line."""
        try:
            with open(self.log_path, "rb") as fh:
                fh.seek(0, os.SEEK_END)
                fh.seek(max(fh.tell() - 4096, 0))
                lines = [ln.strip() for ln in fh.read().decode(errors="replace").splitlines() if ln.strip()]
        except OSError:
            return ""
        return " | ".join(lines[-n:])

    def wait_exit(self, timeout: float) -> int | None:
        if self.proc is None:
            return None
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self) -> None:
        """End the firmware (SIGTERM, SIGKILL if it lingers) and reap it; a no-op when it has ended."""
        proc = self.proc
        if proc is None:
            return
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    proc.kill()
                proc.wait()
        _LIVE.discard(self)

    def wait_for_cli(self, timeout: float = START_TIMEOUT_S) -> socket.socket:
        """A TCP connection to the firmware's CLI port once it accepts one (FirmwareSetupError if
        it does not within ``timeout`` s, or the firmware exits first)."""
        deadline = time.monotonic() + timeout
        while True:
            if not self.alive():
                raise FirmwareSetupError(f"Betaflight SITL exited at start (code {self.exit_code()}): "
                                         f"{self.tail()} (its log: {self.log_path})")
            try:
                return socket.create_connection((HOST, PORT_CLI), timeout=0.2)
            except OSError:
                if f"bind port {PORT_CLI} for UART1 failed" in self.tail(50):
                    raise CliPortTaken(f"Betaflight SITL could not listen on TCP {HOST}:{PORT_CLI}: another "
                                             f"program holds the port (its log: {self.log_path})") from None
                if time.monotonic() > deadline:
                    raise FirmwareSetupError(f"Betaflight SITL did not open its CLI port (TCP {HOST}:{PORT_CLI}) "
                                             f"within {timeout:g} s (its log: {self.log_path})") from None
                time.sleep(0.02)


def fresh_workdir() -> Path:
    return Path(tempfile.mkdtemp(prefix="mjrotor-betaflight-"))


def remove_workdir(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)


class Cli:
    """Betaflight's CLI over the TCP connection ``sock``; ``pump()`` moves the firmware on while
    an answer is awaited (a lock-step firmware's clock moves only with packets)."""

    PROMPT = b"\r\n# "

    def __init__(self, sock: socket.socket, pump: Callable[[], None], process: SitlProcess) -> None:
        self.sock = sock
        self.pump = pump
        self.process = process
        sock.setblocking(False)
        self.transcript: list[str] = []

    def _read_until(self, marker: bytes, what: str, timeout: float = CLI_TIMEOUT_S, count: int = 1) -> bytes:
        """Read until ``marker`` has come ``count`` times, pumping the firmware meanwhile."""
        out = b""
        deadline = time.monotonic() + timeout
        while out.count(marker) < count:
            try:
                chunk = self.sock.recv(65536)
                if not chunk:
                    raise FirmwareSetupError(f"Betaflight closed its CLI (TCP {PORT_CLI}) while answering {what!r} "
                                             f"({self.process.tail()}; its log: {self.process.log_path})")
                out += chunk
                continue
            except BlockingIOError:
                pass
            if time.monotonic() > deadline:
                raise FirmwareSetupError(f"Betaflight did not answer {what!r} on its CLI (TCP {HOST}:{PORT_CLI}) "
                                         f"within {timeout:g} s (its log: {self.process.log_path})")
            self.pump()
        return out

    def enter(self) -> None:
        self.sock.sendall(b"#")
        self._read_until(b"# ", "#")

    def command(self, line: str) -> str:
        """Send one command; its output (FirmwareSetupError when the firmware reports an error)."""
        self.sock.sendall(line.encode() + b"\r\n")
        raw = self._read_until(self.PROMPT, line)
        text = raw.decode(errors="replace").replace("\r\n", "\n")
        self.transcript.append(f"# {line}\n{text}")
        if "###ERROR" in text:
            detail = text[text.index("###ERROR"):].split("###")[1].strip()
            raise FirmwareSetupError(f"Betaflight refused the CLI command {line!r}: {detail}")
        return text

    def commands(self, lines: list[str], batch_bytes: int = 600) -> list[str]:
        """Send the lines in batches (the firmware's CLI input buffer holds 1400 bytes); their outputs."""
        outputs: list[str] = []
        k = 0
        while k < len(lines):
            batch = [lines[k]]
            size = len(lines[k]) + 2
            while k + len(batch) < len(lines) and size + len(lines[k + len(batch)]) + 2 <= batch_bytes:
                size += len(lines[k + len(batch)]) + 2
                batch.append(lines[k + len(batch)])
            self.sock.sendall("".join(f"{line}\r\n" for line in batch).encode())
            raw = self._read_until(self.PROMPT, batch[0], count=len(batch))
            parts = raw.decode(errors="replace").replace("\r\n", "\n").split("\n# ")
            for line, text in zip(batch, parts, strict=False):
                self.transcript.append(f"# {line}\n{text}")
                if "###ERROR" in text:
                    detail = text[text.index("###ERROR"):].split("###")[1].strip()
                    raise FirmwareSetupError(f"Betaflight refused the CLI command {line!r}: {detail}")
                outputs.append(text)
            k += len(batch)
        return outputs

    def save(self, timeout: float = CLI_TIMEOUT_S) -> None:
        """``save``: the firmware writes eeprom.bin and exits; returns once it has."""
        self.sock.sendall(b"save\r\n")
        deadline = time.monotonic() + timeout
        while self.process.alive():
            if time.monotonic() > deadline:
                raise FirmwareSetupError(f"Betaflight did not save and restart within {timeout:g} s (its log: "
                                         f"{self.process.log_path})")
            try:
                self.pump()
            except FirmwareError:  # it exits while a packet waits for its answer
                pass
        self.close()

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self.sock.close()
