"""A pool of long-lived Ray actors that run a sweep's tasks one at a time each.

A Ray task per run pays, on every worker process Ray starts for it, the process start and the
imports of a run (the env, PyBullet, SciPy, the agents, the LWPR library: about 1-2 s, see
``crs-gym sweep bench``). The pool instead starts one actor of 1 CPU per worker, which runs
``warm()`` once and then many tasks; a task goes to an actor only once that actor is ready and
idle, so an actor that cannot be placed (a cluster busy with other jobs) holds no task while
the others work, and each outcome comes back as soon as its task ends.

A task that raises is reported for that task; so is a task whose actor process dies (a crash
of the simulator, the OOM killer): the dead actor is replaced by a fresh one and the other
tasks go on. An actor that fails to start (its ``warm()`` raises) is dropped; when none is
left, every remaining task fails with that error.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Hashable
from typing import Any

from agents.experiments.backends import Outcome
from agents.optional import require


class _Worker:
    """The actor: runs ``warm()`` when it starts, then ``fn(task)`` per call."""

    def __init__(self, fn: Callable[[Any], Any], warm: Callable[[], None] | None) -> None:
        self.fn = fn
        if warm is not None:
            warm()

    def ready(self) -> int:
        """The actor's process id, once its warm-up is done."""
        return os.getpid()

    def run(self, task: Any) -> Any:
        """``fn(task)``."""
        return self.fn(task)


class RayPool:
    """``size`` actors of 1 CPU running ``fn``; tasks queue here until an actor is free.

    Needs Ray to be initialised (:func:`agents.experiments.backends.start_ray`).

    :param fn: a module-level function (pickled once per actor).
    :param warm: a module-level function each actor runs once when it starts, or None.
    :param size: the actors.
    """

    def __init__(
        self, fn: Callable[[Any], Any], warm: Callable[[], None] | None, size: int
    ) -> None:
        ray = require("ray", "backend='ray'")

        if not (isinstance(size, int) and size >= 1):
            raise ValueError(f"size={size!r} must be an int >= 1")
        self._actor_class = ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)(_Worker)
        self.fn, self.warm = fn, warm
        self._starting: dict[Any, Any] = {}  # ready() ref -> actor
        self._idle: list[Any] = []
        self._running: dict[Any, tuple[Hashable, Any]] = {}  # run() ref -> (tag, actor)
        self._queue: deque[tuple[Hashable, Any]] = deque()
        self._failed: list[Outcome] = []  # tasks failed without running (no actor left)
        self._start_error: BaseException | None = None
        for _ in range(size):
            self._start_actor()

    def _start_actor(self) -> None:
        actor = self._actor_class.remote(self.fn, self.warm)
        self._starting[actor.ready.remote()] = actor

    @property
    def pending(self) -> int:
        """Tasks submitted and not yet returned by :meth:`wait_one`."""
        return len(self._queue) + len(self._running) + len(self._failed)

    def submit(self, tag: Hashable, task: Any) -> None:
        """Queue ``fn(task)``; it starts on the next free actor."""
        self._queue.append((tag, task))
        self._dispatch()

    def _dispatch(self) -> None:
        while self._idle and self._queue:
            actor = self._idle.pop()
            tag, task = self._queue.popleft()
            self._running[actor.run.remote(task)] = (tag, actor)
        if self._queue and not (self._idle or self._starting or self._running):
            error = self._start_error or RuntimeError("no Ray actor is left to run the tasks")
            self._failed += [(tag, None, error) for tag, _ in self._queue]
            self._queue.clear()

    def wait_one(self) -> Outcome:
        """Block until a task finishes; its ``(tag, value, error)`` (``error`` None on success)."""
        ray = require("ray", "backend='ray'")

        while True:
            if self._failed:
                return self._failed.pop(0)
            if not self._running and not self._queue:
                raise RuntimeError("wait_one() with no task pending")
            (ref,), _ = ray.wait([*self._running, *self._starting], num_returns=1)
            if ref in self._starting:
                actor = self._starting.pop(ref)
                try:
                    ray.get(ref)
                except ray.exceptions.RayError as err:
                    self._start_error = _cause(err)
                    ray.kill(actor)
                else:
                    self._idle.append(actor)
                self._dispatch()
                continue
            tag, actor = self._running.pop(ref)
            try:
                value, error = ray.get(ref), None
            except ray.exceptions.RayActorError as err:  # the process died: replace it
                value, error = None, err
                ray.kill(actor)
                self._start_actor()
            except ray.exceptions.RayError as err:
                value, error = None, _cause(err)
                self._idle.append(actor)
            else:
                self._idle.append(actor)
            self._dispatch()
            return tag, value, error

    def shutdown(self) -> None:
        """Stop every actor (tasks still queued or running are dropped)."""
        ray = require("ray", "backend='ray'")

        running = [actor for _, actor in self._running.values()]
        for actor in [*self._idle, *self._starting.values(), *running]:
            ray.kill(actor)
        self._idle.clear()
        self._starting.clear()
        self._running.clear()
        self._queue.clear()


def _cause(err: BaseException) -> BaseException:
    """The exception a Ray task raised (Ray wraps it), else the Ray error itself."""
    cause = getattr(err, "cause", None)
    return cause if isinstance(cause, BaseException) else err
