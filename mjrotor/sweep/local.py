"""The local executor: a process pool on this machine (all cores by default).

Workers are started with ``spawn`` (no state inherited from the driver; safe with threads and
with MuJoCo) and rebuild every airframe from its spec themselves. ``jobs = 1`` runs the tasks
in this process. A worker that dies (a crash in native code, out of memory) breaks the pool: a
new one is started for the tasks left, the tasks that were in flight are retried point by
point, and a point that kills its worker twice is recorded as failed. A worker whose driver
dies (SIGKILL included) ends itself within half a second.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from .worker import EnvironmentMismatch, Task, TaskResult, failed_result, run_task

OnResult = Callable[[Task, TaskResult], None]
PARENT_POLL_S = 0.5  # how often a worker checks that its driver is alive
EXIT_ORPHANED = 70  # a worker's exit status when its driver died
MAX_ATTEMPTS = 2  # a single point that kills its worker this many times is recorded as failed
# keep numerical libraries single-threaded in workers: the pool already uses every core
DIED_WHY = ("a crash in native code, out of memory, or a script that starts the sweep without "
            "`if __name__ == \"__main__\":`, which every worker runs again as it starts")
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def default_jobs() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class LocalExecutor:
    name = "local"

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = max(1, jobs or default_jobs())
        self._pool: ProcessPoolExecutor | None = None

    def describe(self) -> str:
        return f"local, {self.jobs} job{'s' if self.jobs != 1 else ''}"

    def warm(self) -> None:
        """Start the workers now (they import MuJoCo and mjrotor while the driver validates)."""
        if self.jobs > 1 and self._pool is None:
            self._pool = self._new_pool(self.jobs)
            for _ in range(self.jobs):
                self._pool.submit(_warm_worker)

    def close(self) -> None:
        """Stop workers that were started (warm) and never given a task: terminated, not left to
        finish starting after the driver has gone (a spawned child then fails to reach its parent's
        semaphores and prints a traceback)."""
        if self._pool is not None:
            pool, self._pool = self._pool, None
            for process in list((getattr(pool, "_processes", None) or {}).values()):
                process.terminate()
            pool.shutdown(wait=True, cancel_futures=True)

    def run(self, tasks: Sequence[Task], on_result: OnResult) -> None:
        if self.jobs == 1 or len(tasks) <= 1:
            self.close()
            for task in tasks:
                on_result(task, _run_inline(task))
            return
        attempts: dict[int, int] = {}
        pending = list(tasks)
        while pending:
            pending = self._pool_round(pending, attempts, on_result)

    @staticmethod
    def _new_pool(workers: int) -> ProcessPoolExecutor:
        _refuse_in_a_starting_worker()
        for key, value in WORKER_ENV.items():
            os.environ.setdefault(key, value)
        return ProcessPoolExecutor(
            max_workers=workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_die_with,
            initargs=(os.getpid(),),
        )

    def _pool_round(self, tasks: list[Task], attempts: dict[int, int], on_result: OnResult) -> list[Task]:
        """Run tasks until done or the pool breaks; return the tasks still to run."""
        pool, self._pool = self._pool or self._new_pool(min(self.jobs, len(tasks))), None
        futures = {pool.submit(run_task, t): t for t in tasks}
        left: list[Task] = []
        try:
            not_done = set(futures)
            while not_done:
                done, not_done = wait(not_done, return_when=FIRST_COMPLETED)
                for fut in done:
                    task = futures[fut]
                    try:
                        result = fut.result()
                    except BrokenProcessPool:
                        left.extend(self._retry(task, attempts, on_result))
                        continue
                    except EnvironmentMismatch:
                        raise
                    except Exception as exc:  # noqa: BLE001 - a bug outside a run's own handling
                        result = failed_result(task, f"worker error: {type(exc).__name__}: {exc}")
                    on_result(task, result)
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        return left

    def _retry(self, task: Task, attempts: dict[int, int], on_result: OnResult) -> list[Task]:
        """A task lost with a broken pool: retry it point by point, give up on a point after
        MAX_ATTEMPTS losses."""
        out = []
        for p in task.points:
            n = attempts.get(p.index, 0) + 1
            attempts[p.index] = n
            single = Task((p,), task.backend, task.record, task.nthread, task.fingerprint)
            if n >= MAX_ATTEMPTS and len(task.points) == 1:
                on_result(
                    single,
                    failed_result(
                        single,
                        f"the worker process died running this point ({DIED_WHY}), twice",
                    ),
                )
            else:
                out.append(single)
        return out


def _refuse_in_a_starting_worker() -> None:
    """End a worker that is importing the driver's script and reached a pool of its own.

    Workers are started with ``spawn``, which runs the driver's ``__main__`` script again (as
    ``__mp_main__``) before the worker takes tasks; a script that calls ``run_sweep`` at its top
    level, without ``if __name__ == "__main__":``, would start a sweep inside each worker.
    multiprocessing refuses that with a long traceback; this says what to change, in one line,
    and ends the worker (the driver then reports its points as lost with :data:`DIED_WHY`)."""
    # ``_inheriting`` is multiprocessing's own mark of a process still importing its parent's
    # script (the test behind its RuntimeError "an attempt has been made to start a new process
    # before the current process has finished its bootstrapping phase")
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        script = _importing_script() or "the script"
        print(f"mjrotor: a sweep worker, importing {script} as it starts, reached a sweep of its own: "
              f"put the call that starts the sweep under `if __name__ == \"__main__\":` "
              "(workers are started with spawn, which runs the script again)", file=sys.stderr)
        raise SystemExit(1)


def _importing_script() -> str | None:
    """The file of the script a starting worker is running again (its frames' ``__mp_main__``)."""
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_globals.get("__name__") == "__mp_main__":
            return frame.f_code.co_filename
        frame = frame.f_back  # type: ignore[assignment]
    return None


def _die_with(driver: int, poll_s: float = PARENT_POLL_S) -> None:
    """In a worker: end this process as soon as the driver ``driver`` is gone (killed with
    SIGKILL, it cannot stop its pool): a watcher thread polls the parent pid, which changes when
    the worker is orphaned."""

    def watch() -> None:
        while os.getppid() == driver:
            time.sleep(poll_s)
        os._exit(EXIT_ORPHANED)

    threading.Thread(target=watch, name="mjrotor-die-with-driver", daemon=True).start()


def _warm_worker() -> None:
    """Import what every run needs (MuJoCo, the scenarios and controllers, the propeller database)."""
    from ..performance.design import analyze  # noqa: F401
    from ..scenarios.registry import scenario_names

    scenario_names()
    try:
        from ..propulsion import load_database

        load_database()
    except Exception:  # noqa: BLE001 - a run will report it
        pass


def _run_inline(task: Task) -> TaskResult:
    try:
        return run_task(task)
    except EnvironmentMismatch:
        raise
    except Exception as exc:  # noqa: BLE001
        return failed_result(task, f"worker error: {type(exc).__name__}: {exc}")
