"""Where the runs of a sweep execute: a local process pool (the default) or a Ray cluster.

Both run the same picklable ``fn(task)`` on each task (:class:`Executor`) and hand back
``(tag, value, error)`` as each finishes, so the caller saves results as they stream in,
submits the tasks that waited for them, and reports failures after the rest. ``local`` needs
nothing beyond the standard library (1 worker: in this process); ``ray`` (the ``scale``
extra) submits each task as a Ray task of 1 CPU, to a running cluster with ``address``
(``"auto"`` or ``"HOST:PORT"``) or to a local one started for the sweep.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Hashable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

import agents

BACKENDS = ("local", "ray")
#: Ray's setting of its workers' scheduling priority (read by the raylet it starts).
WORKER_NICENESS = "RAY_worker_niceness"
Outcome = tuple[Hashable, Any, BaseException | None]


def check_backend(backend: str, workers: int, address: str | None) -> None:
    """Validate the backend arguments before any work.

    :raises ValueError: for an unknown backend, a bad worker count or an address without Ray.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r} must be one of {list(BACKENDS)}")
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers={workers!r} must be an int >= 1")
    if address is not None and backend != "ray":
        raise ValueError(f"address={address!r} needs backend='ray'")
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError as err:
            raise ValueError("backend='ray' needs Ray: pip install 'crs-gym[scale]'") from err


class Executor:
    """Runs ``fn(task)`` on a backend; tasks may be submitted while others run.

    Use as a context manager: :meth:`submit` tasks under a tag, then :meth:`wait_one` returns
    ``(tag, value, error)`` of the next task to finish (``error`` None on success) while
    :attr:`pending` is non-zero.

    :param fn: a module-level function (it is pickled to the workers).
    :param backend: ``"local"`` or ``"ray"``.
    :param workers: local processes (1: in this process), or the CPUs of a local Ray instance.
    :param address: a running Ray cluster (``"auto"``, ``"HOST:PORT"``); None starts one.
    """

    def __init__(
        self,
        fn: Callable[[Any], Any],
        backend: str = "local",
        workers: int = 1,
        address: str | None = None,
    ) -> None:
        check_backend(backend, workers, address)
        self.fn, self.backend, self.workers, self.address = fn, backend, workers, address
        self._queue: list[tuple[Hashable, Any]] = []  # in-process: not yet run
        self._futures: dict[Any, Hashable] = {}
        self._pool: ProcessPoolExecutor | None = None
        self._remote: Any = None
        self._started_ray = False

    def __enter__(self) -> Executor:
        if self.backend == "ray":
            self._remote, self._started_ray = _ray_remote(self.fn, self.workers, self.address)
        elif self.workers > 1:
            context = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        if self._started_ray:
            import ray

            ray.shutdown()

    @property
    def pending(self) -> int:
        """Tasks submitted and not yet returned by :meth:`wait_one`."""
        return len(self._queue) + len(self._futures)

    def submit(self, tag: Hashable, task: Any) -> None:
        """Start ``fn(task)`` (in-process: queue it); its outcome comes back under ``tag``."""
        if self._remote is not None:
            self._futures[self._remote.remote(task)] = tag
        elif self._pool is not None:
            self._futures[self._pool.submit(self.fn, task)] = tag
        else:
            self._queue.append((tag, task))

    def wait_one(self) -> Outcome:
        """Block until a task finishes; its ``(tag, value, error)``."""
        if self._queue:
            tag, task = self._queue.pop(0)
            try:
                return tag, self.fn(task), None
            except Exception as err:  # reported per task by the caller
                return tag, None, err
        if not self._futures:
            raise RuntimeError("wait_one() with no task pending")
        if self._remote is not None:
            return self._wait_ray()
        done, _ = wait(self._futures, return_when=FIRST_COMPLETED)
        future = next(iter(done))
        tag = self._futures.pop(future)
        error = future.exception()
        return tag, None if error else future.result(), error

    def _wait_ray(self) -> Outcome:
        import ray

        (ref,), _ = ray.wait(list(self._futures), num_returns=1)
        tag = self._futures.pop(ref)
        try:
            return tag, ray.get(ref), None
        except ray.exceptions.RayTaskError as err:
            return tag, None, err.cause if err.cause is not None else err
        except ray.exceptions.RayError as err:
            return tag, None, err


def _code_root() -> str:
    """The folder holding the ``agents`` package this driver imported (for Ray's workers)."""
    return str(Path(agents.__file__).resolve().parents[1])


def start_ray(workers: int, address: str | None = None) -> bool:
    """Connect to a Ray cluster (``address``) or start a local one of ``workers`` CPUs, unless
    Ray is running in this process already; True when this call started it.

    Ray's workers get this checkout first on their ``PYTHONPATH``, so they run the driver's
    code (each task checks it against the driver's code version). A local instance runs its
    workers at normal priority (``RAY_worker_niceness=0`` unless set): Ray's default of 15
    starves them on a machine shared with other programs, which the local pool does not.
    """
    import ray

    if ray.is_initialized():
        return False
    if address is None:
        os.environ.setdefault(WORKER_NICENESS, "0")
    path = os.pathsep.join(p for p in (_code_root(), os.environ.get("PYTHONPATH")) if p)
    options: dict[str, Any] = {
        "runtime_env": {"env_vars": {"PYTHONPATH": path}},
        "log_to_driver": False,
    }
    if address is None:
        ray.init(num_cpus=workers, include_dashboard=False, **options)
    else:
        ray.init(address=address, **options)
    return True


def _ray_remote(fn: Callable[[Any], Any], workers: int, address: str | None) -> tuple[Any, bool]:
    """``fn`` as a Ray remote function of 1 CPU, and whether Ray was started here."""
    import ray

    started = start_ray(workers, address)
    return ray.remote(num_cpus=1, max_retries=0)(fn), started
