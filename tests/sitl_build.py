"""The Betaflight SITL binaries the firmware-in-the-loop tests fly, built beside the rest of the suite.

When the collected tests include ``test_sitl_betaflight.py``, :func:`start` (called by conftest's
collection hook) starts one background process that builds the missing binaries (the lock-step
one, then the real-time one) with ``make -j1`` at a lower priority, while the other tests run on
the other core; the binaries come from the user's cache (``~/.cache/mjrotor/betaflight``) when
they are there. The SITL tests run last and wait for it (:func:`binaries`): they skip, saying why,
on a machine without gcc or make, and fail with the build's log when the build fails. The build
is stopped if the session ends first (:func:`stop`).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SITL_TESTS = "test_sitl_betaflight.py"
WAIT_S = 1500.0  # the download and two builds take 1-3 minutes on 2 cores; a loaded machine, longer
BUILD = """
import sys
from mjrotor.firmware.betaflight.build import Variant, build, find_binary
for variant in (Variant(), Variant(lockstep=False)):
    if find_binary(variant) is None:
        build(variant, jobs=1)
"""

_proc: subprocess.Popen | None = None
_log: Path | None = None
_skip: str | None = None


def variants():
    from mjrotor.firmware.betaflight.build import Variant

    return (Variant(), Variant(lockstep=False))


def start() -> None:
    """Start building what is missing (once per session)."""
    global _proc, _log, _skip
    if _proc is not None or _skip is not None:
        return
    from mjrotor.firmware.betaflight.build import BINARY_ENV, find_binary, missing_tools

    if os.environ.get(BINARY_ENV):
        return  # the lock-step binary is given; the real-time test builds its own if it must
    if all(find_binary(v) is not None for v in variants()):
        return
    missing = missing_tools()
    if missing:
        _skip = (f"the Betaflight SITL tests need gcc and make to build the binary ({', '.join(missing)} not found); "
                 "install them (Debian/Ubuntu: apt-get install gcc make)")
        return
    fd, name = tempfile.mkstemp(prefix="mjrotor-betaflight-build-", suffix=".log")
    _log = Path(name)
    with os.fdopen(fd, "wb") as out:
        _proc = subprocess.Popen([sys.executable, "-c", BUILD], stdout=out, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, start_new_session=True, preexec_fn=lambda: os.nice(5))


def binaries() -> dict:
    """{variant: binary} once the build is done (pytest.skip / pytest.fail with the reason otherwise)."""
    import pytest

    start()
    if _skip is not None:
        pytest.skip(_skip)
    if _proc is not None:
        try:
            code = _proc.wait(WAIT_S)
        except subprocess.TimeoutExpired:
            stop()
            pytest.fail(f"the Betaflight build did not finish within {WAIT_S:.0f} s; its log: {_log}")
        if code != 0:
            tail = _log.read_text(errors="replace").strip().splitlines()[-3:] if _log else []
            pytest.fail(f"the Betaflight build failed (exit {code}); its log: {_log}: {' | '.join(tail)}")
        if _log is not None:  # built: the cache keeps each build's own log
            _log.unlink(missing_ok=True)
    found = {v: _found(v) for v in variants()}
    lockstep = found[variants()[0]]
    if lockstep is None:
        pytest.fail(f"no Betaflight SITL binary after the build; its log: {_log}")
    return found


def _found(variant):
    """The variant's binary, None when there is none (or the one given is of the other kind)."""
    from mjrotor.firmware.betaflight.build import find_binary
    from mjrotor.firmware.errors import FirmwareSetupError

    try:
        return find_binary(variant)
    except FirmwareSetupError:
        return None


def stop() -> None:
    """Stop a build still running (the session ends)."""
    global _proc
    if _proc is not None and _proc.poll() is None:
        try:
            os.killpg(_proc.pid, signal.SIGTERM)
            deadline = time.monotonic() + 5
            while _proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.1)
            if _proc.poll() is None:
                os.killpg(_proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        _proc.wait()
    _proc = None
