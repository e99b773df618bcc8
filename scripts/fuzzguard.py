"""What every fuzz family shares: one example run under a time limit and classified, and the paths
that are no plain file (scripts/fuzz.py, scripts/fuzz_families.py, scripts/fuzz_logs.py).

Outcomes: ``accepted`` (what ``run()`` returns), ``refused`` (an MjrotorError of one line, at most
:data:`MAX_MESSAGE` characters, naming the file where one is asked for), ``diverged`` (a one-line
SimulationError, where a family allows it), or a defect (:data:`DEFECTS`): ``crash`` (any other
exception), ``nan`` (the run's own verdict), ``hang`` (over the time limit), ``bad_message``.
"""

from __future__ import annotations

import os
import random
import signal
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

MAX_MESSAGE = 400  # characters: an error quotes at most a short excerpt of a file
DEFECTS = ("crash", "nan", "hang", "bad_message")


class Hang(Exception):
    pass


def _alarm(signum: int, frame: Any) -> None:  # pragma: no cover - signal handler
    raise Hang()


def guarded(run: Callable[[], tuple[str, str]], timeout: float, named: Callable[[str], bool] | None = None, *,
            allowance: int = 0, diverges: bool = False, quiet: bool = False) -> tuple[str, str]:
    """Run ``run()`` under a SIGALRM limit of ``timeout`` s and classify what it raises: a refusal
    must satisfy ``named(message)`` (None: anything) and be at most MAX_MESSAGE + ``allowance``
    characters; with ``diverges`` a one-line SimulationError is ``diverged``; ``quiet`` ignores
    Python warnings while it runs."""
    from mjrotor.util.errors import MjrotorError, SimulationError

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        with warnings.catch_warnings():
            if quiet:
                warnings.simplefilter("ignore")
            return run()
    except Hang:
        return "hang", f"over {timeout:g} s"
    except MjrotorError as exc:
        signal.setitimer(signal.ITIMER_REAL, 0)
        msg = str(exc)
        if diverges and isinstance(exc, SimulationError):  # the flight's own report (time, last good state)
            return ("bad_message", msg[:300]) if "\n" in msg else ("diverged", msg[:160])
        if "\n" in msg or len(msg) > MAX_MESSAGE + allowance or (named is not None and not named(msg)):
            return "bad_message", msg[:300]
        return "refused", msg[:160]
    except Exception as exc:  # the defect looked for
        signal.setitimer(signal.ITIMER_REAL, 0)
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        return "crash", f"{type(exc).__name__}: {str(exc)[:160]} ({Path(tb.filename).name}:{tb.lineno})"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def special_path(kind: str, p: Path, tmp: Path, rnd: random.Random | None = None) -> Path:
    """A path that is no plain file, of ``kind``, at ``p`` (or a system path): ``dir``, ``fifo``,
    ``dev_zero``/``dev_null`` (the devices themselves), ``link_zero``/``link_null`` (links to them),
    ``loop`` (a link to itself), ``dangling`` (a link to nothing), ``missing``, ``empty``,
    ``proc_status``, ``etc_passwd``, ``proc_link`` (a link to a /proc or /etc file, drawn from
    ``rnd``), ``sparse`` (64 MiB of nothing)."""
    if kind == "dir":
        p.mkdir()
    elif kind == "fifo":
        os.mkfifo(p)
    elif kind in ("dev_zero", "dev_null"):
        return Path(f"/dev/{kind[4:]}")
    elif kind in ("link_zero", "link_null"):
        p.symlink_to(f"/dev/{kind[5:]}")
    elif kind == "loop":
        p.symlink_to(p)
    elif kind == "dangling":
        p.symlink_to(tmp / "nowhere")
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "proc_status":
        return Path("/proc/self/status")
    elif kind == "etc_passwd":
        return Path("/etc/passwd")
    elif kind == "proc_link":
        assert rnd is not None
        p.symlink_to(rnd.choice(("/proc/self/environ", "/proc/self/maps", "/etc/passwd")))
    elif kind == "sparse":
        with open(p, "wb") as fh:
            fh.truncate(64 * 1024 * 1024)
    elif kind != "missing":
        raise ValueError(f"unknown kind of special path {kind!r}")
    return p
