"""Exit statuses of every mjrotor command, and the one wrapper that turns errors into them.

0 ok; 1 a simulation failed (for a sweep: some of its runs failed) or the output could not be written
(a full disk); 2 bad input; 130 interrupted.
A user's error prints one line on stderr (``error: ...``) and no traceback; an error that is not
one of mjrotor's own (a bug) keeps its traceback.
"""

from __future__ import annotations

import argparse
import atexit
import os
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

from ..util.errors import MjrotorError, OutputError, SimulationError
from ..util.libwarnings import captured_warnings

EXIT_OK = 0
EXIT_FAILED = 1  # a simulation failed (a sweep: some runs failed)
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C

EPILOG = "Exit status: 0 ok, 1 simulation failed, 2 bad input, 130 interrupted."


def end_process(status: int) -> None:
    """End the command's process with ``status`` once its work is done: the exit handlers run and
    the output is flushed as at a normal exit, but the interpreter's teardown of every module
    (which, with numba's compiler loaded, costs a good part of a second) is skipped. Only for
    the command line's own process (``mjrotor ...``, ``python -m mjrotor ...``), never for a
    ``main([...])`` called from Python."""
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can be written anyway
            pass
    os._exit(status)


def print_error(message: str) -> None:
    """The one line of a command that failed (library warnings captured meanwhile are not shown)."""
    _FAILED_WITH_ERROR.append(True)
    print(f"error: {message}", file=sys.stderr, flush=True)


def one_line_errors(parser: argparse.ArgumentParser) -> None:
    """Make ``parser`` (and its sub-commands' parsers) report a bad argument in one line, naming the
    command, instead of argparse's usage block followed by the message."""

    def error(message: str, parser: argparse.ArgumentParser = parser) -> NoReturn:
        print_error(f"{parser.prog}: {message} (--help lists the options)")
        sys.exit(EXIT_BAD_INPUT)

    parser.error = error  # type: ignore[method-assign]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                one_line_errors(sub)


def run_command(
    parser: argparse.ArgumentParser,
    argv: Sequence[str] | None,
    body: Callable[[argparse.Namespace], int],
    *,
    interrupted: str = "interrupted",
) -> int:
    """Parse ``argv`` and run ``body(args)``, mapping its errors to an exit status.

    argparse's own exits (``--help``, a bad flag: usage and message already printed) return
    their status instead of raising ``SystemExit``, so ``main([...])`` can be called from Python.
    ``interrupted`` is the message printed on Ctrl-C.
    """
    one_line_errors(parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    with captured_warnings() as (said, outermost):
        if outermost:
            _FAILED_WITH_ERROR.clear()
        code = _run_body(body, args, interrupted)
        if outermost:
            if code in (EXIT_OK, EXIT_FAILED) and not _FAILED_WITH_ERROR:
                said.print_notes()
            _FAILED_WITH_ERROR.clear()
    return code


_FAILED_WITH_ERROR: list[bool] = []  # set when a command ended with its one-line error (no notes then)


def _run_body(body: Callable[[argparse.Namespace], int], args: argparse.Namespace, interrupted: str) -> int:
    try:
        return body(args)
    except KeyboardInterrupt:
        print_error(interrupted)
        return EXIT_INTERRUPTED
    except SimulationError as exc:
        print_error(f"simulation failed: {exc}")
        return EXIT_FAILED
    except OutputError as exc:
        print_error(str(exc))
        return EXIT_FAILED
    except MjrotorError as exc:
        print_error(str(exc))
        return EXIT_BAD_INPUT
    except Exception as exc:
        if type(exc).__name__ == "FatalError" and type(exc).__module__.startswith("mujoco"):
            # MuJoCo's own fatal errors (its arena overflowing mid-flight): one line, not a traceback
            text = " ".join(str(exc).split()).split(" max =")[0][:200]
            print_error(f"simulation failed: MuJoCo stopped: {text} (a scene with many contacts may need "
                        "<size memory=...>)")
            return EXIT_FAILED
        raise
