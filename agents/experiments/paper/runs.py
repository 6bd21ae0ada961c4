"""The runs behind the paper's Tables 1-2 and Figures 1-3 (Sec. 5.3), and running them in parallel.

A :class:`Job` is one :func:`agents.experiments.runner.run_agent` call: an agent (name and
options), a number of cycles, a seed and an optional payload schedule.
:func:`plan` lists the jobs of an
experiment; :func:`run_jobs` runs them in worker processes (each builds its own env and agent,
so runs are independent and reproducible from their seed) and returns one :class:`JobResult`
per job.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm.auto import tqdm

from agents.experiments.babbling import collect_babbling
from agents.experiments.runner import DEFAULT_ENV_ID, build_agent, run_agent

#: Where shipped residual policies live (issue 6); used when present.
POLICY_DIR = Path(__file__).resolve().parents[1] / "policies"
INITS = ("mb", "rbd", "gravity")


@dataclass(frozen=True)
class Settings:
    """The size of an experiment.

    :param cycles: cycles of each learning run (the paper: 50).
    :param fixed_cycles: cycles of each run of a fixed controller (PD, FF, CT, residual), whose
        error does not change from cycle to cycle once past the first.
    :param seeds: seeds; each sets the encoder noise and the motor babbling.
    :param babble_points: motor-babbling points for ``mb`` (the paper: about 50,000).
    :param payload_kg: payload of the robustness run, added at the start of cycle
        ``cycles // 2``.
    :param env_id: the task.
    :param env_kwargs: ``gym.make`` arguments of every run (``Tc``, ``sensor_noise``, ...).
    """

    cycles: int = 50
    fixed_cycles: int = 5
    seeds: tuple[int, ...] = (0, 1, 2)
    babble_points: int = 50_000
    payload_kg: float = 1.0
    env_id: str = DEFAULT_ENV_ID
    env_kwargs: dict[str, Any] = field(default_factory=lambda: {"Tc": 8.0, "sensor_noise": 1.0})

    def __post_init__(self) -> None:
        if not (isinstance(self.cycles, int) and self.cycles >= 2):
            raise ValueError(f"cycles={self.cycles!r} must be an int >= 2 (first and last)")
        if not (isinstance(self.fixed_cycles, int) and self.fixed_cycles >= 1):
            raise ValueError(f"fixed_cycles={self.fixed_cycles!r} must be an int >= 1")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds={self.seeds!r} must be distinct, at least one")
        if not (isinstance(self.babble_points, int) and self.babble_points >= 100):
            raise ValueError(f"babble_points={self.babble_points!r} must be an int >= 100")
        if not (np.isfinite(self.payload_kg) and self.payload_kg > 0):
            raise ValueError(f"payload_kg={self.payload_kg!r} must be > 0")

    @property
    def payload_cycle(self) -> int:
        """The cycle at whose start the payload is added."""
        return self.cycles // 2


@dataclass(frozen=True)
class Job:
    """One run: ``label`` names it in the results (e.g. ``"lwpr-rbd"``)."""

    label: str
    agent: str
    options: dict[str, Any]
    cycles: int
    seed: int
    payload_schedule: dict[int, float] | None = None
    #: cycles whose per-step trace is kept (for the figures), every ``trace_every``-th step
    trace_cycles: tuple[int, ...] = ()
    trace_every: int = 10

    @property
    def cost(self) -> float:
        """Rough relative run time, to start the long jobs first."""
        per_cycle = 3.0 if self.agent == "lwpr-ff" else 1.0
        babbling = self.options.get("babbling", {}).get("points", 0) / 8000.0
        return self.cycles * per_cycle + babbling


@dataclass
class JobResult:
    """A job and what its run measured (``run`` is :meth:`RunResult.to_dict`)."""

    job: Job
    run: dict[str, Any]
    trace: dict[str, NDArray[Any]] | None


def residual_policies() -> dict[str, Path]:
    """The shipped residual policies by run label, e.g. ``{"residual-ff": .../residual_ff}``."""
    return {
        path.name.replace("_", "-"): path
        for path in sorted(POLICY_DIR.glob("residual_*"))
        if (path / "train.json").exists()
    }


def _residual_jobs(settings: Settings, seed: int) -> list[Job]:
    return [
        Job(label, "residual", {"path": str(path)}, settings.fixed_cycles, seed)
        for label, path in residual_policies().items()
    ]


def plan(settings: Settings) -> list[Job]:
    """Every job of the reproduction, longest first.

    Per seed: PD, FF and CT (Table 1, Fig. 1, Fig. 3), LWPR-FF with each initialisation over
    ``cycles`` (Table 2, Fig. 2, Fig. 3), FF and LWPR-FF (RBD) with a payload added halfway
    (the robustness experiment), and the residual policies that ship with the package.
    """
    first, last = 0, settings.cycles - 1
    jobs: list[Job] = []
    for seed in settings.seeds:
        traced = seed == settings.seeds[0]
        fixed_trace = (0,) if traced else ()
        for name in ("pd", "ff", "ct"):
            jobs.append(Job(name, name, {}, settings.fixed_cycles, seed, trace_cycles=fixed_trace))
        for init in INITS:
            options: dict[str, Any] = {"init": init}
            if init == "mb":
                # collected by run_job as the run's first step, on the run's own env settings
                options["babbling"] = {"points": settings.babble_points, "seed": seed}
            trace = (first, last) if traced else ()
            jobs.append(Job(f"lwpr-{init}", "lwpr-ff", options, settings.cycles, seed, None, trace))
        schedule = {settings.payload_cycle: settings.payload_kg}
        jobs.append(Job("ff-payload", "ff", {}, settings.cycles, seed, schedule))
        jobs.append(
            Job("lwpr-rbd-payload", "lwpr-ff", {"init": "rbd"}, settings.cycles, seed, schedule)
        )
        jobs.extend(_residual_jobs(settings, seed))
    return sorted(jobs, key=lambda j: -j.cost)


def run_job(job: Job, settings: Settings) -> JobResult:
    """Collect the job's babbling data if it has any, build its agent and env, run it, keep the
    trace of the asked-for cycles."""
    options = dict(job.options)
    babbling = options.pop("babbling", None)
    if babbling is not None:
        options["babble_data"] = collect_babbling(
            settings.env_id,
            settings.env_kwargs,
            n_points=babbling["points"],
            seed=babbling["seed"],
            progress=False,
        )
    agent = build_agent(job.agent, settings.env_id, settings.env_kwargs, **options)
    result = run_agent(
        agent,
        settings.env_id,
        job.cycles,
        job.seed,
        settings.env_kwargs,
        progress=False,
        record=bool(job.trace_cycles),
        payload_schedule=job.payload_schedule,
    )
    trace = None
    if result.trace is not None:
        keep = np.isin(result.trace["cycle"], job.trace_cycles)
        keep &= np.arange(keep.size) % job.trace_every == 0
        trace = {k: v[keep] for k, v in result.trace.items()}
    return JobResult(job, result.to_dict(), trace)


def run_jobs(
    jobs: list[Job],
    settings: Settings,
    workers: int,
    on_done: Callable[[JobResult], None] | None = None,
) -> list[JobResult]:
    """Run ``jobs`` in ``workers`` processes (1: in this process), with a progress bar.

    A job that fails does not stop the others; once all have ended, the failures are raised
    together, after ``on_done`` has seen every result that did arrive.

    :param on_done: called with each result as it arrives (e.g. to save it at once).
    :raises RuntimeError: naming the jobs that failed and why.
    """
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers={workers!r} must be an int >= 1")
    results: list[JobResult | None] = [None] * len(jobs)
    failures: list[str] = []
    bar = tqdm(total=len(jobs), desc="runs", unit="run")
    start = time.perf_counter()

    def done(index: int, outcome: Callable[[], JobResult]) -> None:
        job = jobs[index]
        try:
            results[index] = outcome()
        except Exception as err:  # a failed run is reported, not allowed to sink the others
            failures.append(f"{job.label} seed {job.seed}: {type(err).__name__}: {err}")
        else:
            if on_done is not None:
                on_done(results[index])
        bar.set_postfix_str(f"{job.label} seed {job.seed}")
        bar.update()

    try:
        if workers == 1:
            for index, job in enumerate(jobs):
                done(index, lambda job=job: run_job(job, settings))
        else:
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
                futures = {pool.submit(run_job, job, settings): i for i, job in enumerate(jobs)}
                for future in as_completed(futures):
                    done(futures[future], future.result)
    finally:
        bar.close()
    bar.write(f"{len(jobs)} runs in {time.perf_counter() - start:.0f} s")
    if failures:
        raise RuntimeError(f"{len(failures)} of {len(jobs)} runs failed:\n" + "\n".join(failures))
    return [r for r in results if r is not None]
