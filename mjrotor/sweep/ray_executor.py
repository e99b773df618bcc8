"""The Ray executor: the same tasks as the local pool, as Ray tasks on a cluster.

``address`` is passed to ``ray.init`` (``auto``, ``ray://head:10001``, ...); without one a
local Ray instance with ``jobs`` CPUs is started for the sweep and stopped after it. Every
node needs the same mjrotor (and its propeller database), MuJoCo and numpy as the driver:
each task carries the driver's :func:`~mjrotor.sweep.environment.fingerprint` and a worker
whose own differs refuses to run, so a table never mixes numbers from different software.
Results come back to the driver, which writes them (recordings too): workers need no shared disk.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..util.errors import InputError
from .worker import EnvironmentMismatch, Task, TaskResult, failed_result, run_task

OnResult = Callable[[Task, TaskResult], None]


def _ray():
    try:
        import ray
    except ImportError:
        raise InputError(
            "the Ray executor needs ray: pip install 'mjrotor[ray]' (or pip install 'ray>=2.40')"
        ) from None
    return ray


class RayExecutor:
    name = "ray"

    def __init__(self, jobs: int | None = None, address: str | None = None) -> None:
        self.jobs = jobs
        self.address = address
        _ray()  # fail before any run if ray is missing

    def describe(self) -> str:
        where = self.address or f"a local instance with {self.jobs} CPUs"
        return f"ray ({where})"

    def run(self, tasks: Sequence[Task], on_result: OnResult) -> None:
        ray = _ray()
        started = not ray.is_initialized()
        if started:
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if self.address is None and self.jobs:
                kwargs["num_cpus"] = self.jobs
            try:
                ray.init(address=self.address, **kwargs)
            except (ConnectionError, ValueError, RuntimeError) as exc:
                raise InputError(f"cannot connect to Ray at {self.address or '(local)'}: {exc}") from None
        try:
            remote = ray.remote(num_cpus=1, max_retries=1)(run_task)
            refs = {remote.remote(t): t for t in tasks}
            pending = list(refs)
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    task = refs.pop(ref)
                    on_result(task, self._result(ray, ref, task))
        finally:
            if started:
                ray.shutdown()

    @staticmethod
    def _result(ray, ref, task: Task) -> TaskResult:
        try:
            return ray.get(ref)
        except ray.exceptions.RayTaskError as exc:
            cause = getattr(exc, "cause", None)
            if isinstance(cause, EnvironmentMismatch):
                raise cause from None
            return failed_result(task, f"ray task error: {cause or exc}")
        except ray.exceptions.RayError as exc:  # worker died, node lost, ...
            return failed_result(task, f"ray: {type(exc).__name__}: {exc}")
