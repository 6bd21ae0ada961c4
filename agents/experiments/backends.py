"""Where the runs of a sweep execute: a local process pool (the default) or a Ray cluster.

Both run the same picklable ``fn(task)`` on each task and yield ``(index, value, error)`` as
each finishes, so the caller saves results as they stream in and reports failures after the
rest. ``local`` needs nothing beyond the standard library (1 worker: in this process);
``ray`` (the ``scale`` extra) submits each task as a Ray task of 1 CPU, to a running cluster
with ``address`` (``"auto"`` or ``"HOST:PORT"``) or to a local one started for the sweep.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import agents

BACKENDS = ("local", "ray")
Outcome = tuple[int, Any, BaseException | None]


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


def run_tasks(
    fn: Callable[[Any], Any],
    tasks: Sequence[Any],
    backend: str = "local",
    workers: int = 1,
    address: str | None = None,
) -> Iterator[Outcome]:
    """Run ``fn(task)`` for every task; yield ``(index, value, None)`` or ``(index, None,
    error)`` in the order they finish.

    :param fn: a module-level function (it is pickled to the workers).
    :param tasks: its arguments, each picklable.
    :param backend: ``"local"`` or ``"ray"``.
    :param workers: local processes, or the CPUs of a local Ray instance.
    :param address: a running Ray cluster (``"auto"``, ``"HOST:PORT"``); None starts one.
    """
    check_backend(backend, workers, address)
    if not tasks:
        return
    if backend == "ray":
        yield from _run_ray(fn, tasks, workers, address)
    elif workers == 1:
        for index, task in enumerate(tasks):
            try:
                value = fn(task)
            except Exception as err:  # reported per run by the caller
                yield index, None, err
            else:
                yield index, value, None
    else:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = {pool.submit(fn, task): i for i, task in enumerate(tasks)}
            for future in as_completed(futures):
                error = future.exception()
                yield futures[future], None if error else future.result(), error


def _code_root() -> str:
    """The folder holding the ``agents`` package this driver imported (for Ray's workers)."""
    return str(Path(agents.__file__).resolve().parents[1])


def _run_ray(
    fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int, address: str | None
) -> Iterator[Outcome]:
    import ray

    started = False
    if not ray.is_initialized():
        path = os.pathsep.join(p for p in (_code_root(), os.environ.get("PYTHONPATH")) if p)
        runtime_env = {"env_vars": {"PYTHONPATH": path}}
        if address is None:
            ray.init(
                num_cpus=workers,
                include_dashboard=False,
                runtime_env=runtime_env,
                log_to_driver=False,
            )
        else:
            ray.init(address=address, runtime_env=runtime_env, log_to_driver=False)
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(fn)
        refs = {remote.remote(task): i for i, task in enumerate(tasks)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    value = ray.get(ref)
                except ray.exceptions.RayTaskError as err:
                    yield refs[ref], None, err.cause if err.cause is not None else err
                except ray.exceptions.RayError as err:
                    yield refs[ref], None, err
                else:
                    yield refs[ref], value, None
    finally:
        if started:
            ray.shutdown()
