"""Benchmark of the sweep engine: the same sweep on each backend with 1 and 2 workers.

The runs are LWPR-FF (RBD), 2 cycles each, at the paper's Tc = 8 s by default (``tc``: 2 s
for the short case). Measured per configuration (``local`` or ``ray`` x workers): the sweep's
wall time, runs per minute, the mean in-run time (the runs' own ``wall_time_s``) and, from
when each run finished, its two parts (:func:`steady_split`)::

    wall = fixed + runs * per_run / workers

``per_run`` is the steady cost of a run once the workers are up (the run, its env and agent,
saving its record, the backend's dispatch); ``fixed`` is what a sweep pays once (worker
processes, their imports, numba's cache, the first runs' extra). The backend's own cost per
run is also read directly: each worker's idle time between the end of one run and the start
of its next (results sent back, the next run sent out), from the workers' clocks. The
configurations alternate in rounds and each keeps its fastest round, so bursts of load from
other programs on the machine hit all of them alike. Derived: the speed-up of 2 workers over
1 per backend, and Ray's overhead against the local pool at the same worker count: per run
from the idle times, from the steady per-run costs, and over the whole sweep::

    overhead per run (whole sweep) = (T_ray - T_local) * workers / runs

as a share of the mean in-run time (target: below 5 % of a 2-cycle run). Ray's start-up
(``ray.init``) is timed separately: a sweep pays it once. From the measured costs,
:func:`study_plan` estimates a sensitivity study (settings x the paper's per-seed plan).
"""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.experiments.backends import idle_between_tasks, start_ray
from agents.experiments.provenance import machine, provenance
from agents.experiments.runspec import RunSpec
from agents.experiments.sweep import run_sweep
from agents.optional import require

#: The benchmark's runs: LWPR-FF (RBD), 2 cycles of a figure-8 at the paper's Tc, one seed each.
BENCH_TC = 8.0
BENCH_CYCLES = 2
LEAD_IN_S = 1.0
#: The env's step (s) and the babbling's steps per point and ramp (their defaults).
STEP_S = 1e-3
BABBLING_STEPS_PER_POINT = 10
BABBLING_RAMP_S = 2.0


@dataclass
class Timing:
    """One configuration's fastest round.

    :param backend: ``"local"`` or ``"ray"``.
    :param workers: parallel workers.
    :param wall_s: the sweep's duration (s), without Ray's start-up.
    :param run_s: mean in-run time (s).
    :param startup_s: Ray's ``ray.init`` (s; 0 for local).
    :param per_run_s: steady cost of a run (s of one worker), :func:`steady_split`.
    :param fixed_s: what the sweep paid once (s), :func:`steady_split`.
    :param idle_s: a worker's mean idle time between two runs (s): the backend's own cost per
        run (:func:`agents.experiments.backends.idle_between_tasks`).
    """

    backend: str
    workers: int
    wall_s: float
    run_s: float
    startup_s: float
    per_run_s: float
    fixed_s: float
    idle_s: float


def bench_specs(n_runs: int, tc: float = BENCH_TC) -> list[RunSpec]:
    """``n_runs`` independent 2-cycle runs at ``tc`` (seeds 0..n-1)."""
    kwargs = {"Tc": tc, "sensor_noise": 1.0}
    return [
        RunSpec("bench", "lwpr-ff", {"init": "rbd"}, env_kwargs=kwargs, seed=s, cycles=BENCH_CYCLES)
        for s in range(n_runs)
    ]


def steady_split(finished_s: list[float], wall_s: float, workers: int) -> tuple[float, float]:
    """``(per_run, fixed)`` of a sweep of equal runs from when each finished.

    The runs after the first ``workers`` finish in the steady state, one every
    ``per_run / workers``: ``per_run = (t_last - t_workers) * workers / (runs - workers)``,
    with ``t_k`` the ``k``-th finish time; ``fixed = wall - runs * per_run / workers``.

    :param finished_s: finish times (s from the sweep's start).
    :param wall_s: the sweep's duration (s).
    :param workers: parallel workers.
    :raises ValueError: for fewer than ``workers + 1`` runs.
    """
    t = sorted(finished_s)
    if len(t) <= workers:
        raise ValueError(f"{len(t)} runs cannot split a sweep of {workers} workers: need more")
    per_run = (t[-1] - t[workers - 1]) * workers / (len(t) - workers)
    return per_run, wall_s - len(t) * per_run / workers


def _time_one(backend: str, workers: int, specs: list[RunSpec]) -> Timing:
    startup = 0.0
    if backend == "ray":
        t0 = time.perf_counter()
        start_ray(workers)
        startup = time.perf_counter() - t0
    out = tempfile.mkdtemp(prefix="sweep-bench-")
    try:
        t0 = time.perf_counter()
        result = run_sweep(specs, out, backend, workers, progress=False)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)
        if backend == "ray":
            ray = require("ray", "backend='ray'")

            ray.shutdown()
    if result.failures:
        raise RuntimeError("benchmark runs failed:\n" + "\n".join(result.failures))
    run_s = float(np.mean([r.run["wall_time_s"] for r in result.records]))
    per_run, fixed = steady_split(result.finished_s, result.wall_time_s, workers)
    idle = float(np.mean(idle_between_tasks(result.spans)))
    return Timing(backend, workers, wall, run_s, startup, per_run, fixed, idle)


def benchmark(
    n_runs: int = 24,
    rounds: int = 2,
    backends: tuple[str, ...] = ("local", "ray"),
    workers: tuple[int, ...] = (1, 2),
    tc: float = BENCH_TC,
) -> dict[str, Any]:
    """Time the sweep on every (backend, workers), alternating, ``rounds`` times each.

    :param n_runs: runs per sweep (at least 24 for the published numbers).
    :param rounds: rounds over all configurations; each keeps its fastest.
    :param backends: backends to time.
    :param workers: worker counts to time.
    :param tc: the runs' figure-8 period (s).
    :return: JSON-ready timings, derived ratios and provenance.
    """
    if not (isinstance(n_runs, int) and n_runs >= 2 * max(workers) + 2):
        raise ValueError(f"n_runs={n_runs!r} must be an int >= {2 * max(workers) + 2}")
    if not (isinstance(rounds, int) and rounds >= 1):
        raise ValueError(f"rounds={rounds!r} must be an int >= 1")
    if not (np.isfinite(tc) and tc > 0):
        raise ValueError(f"tc={tc!r} must be a period > 0 (s)")
    specs = bench_specs(n_runs, tc)
    warm = tempfile.mkdtemp(prefix="sweep-warm-")
    run_sweep(specs[:1], warm, progress=False)  # numba's cache, and this process's imports
    shutil.rmtree(warm, ignore_errors=True)
    best: dict[tuple[str, int], Timing] = {}
    for _ in range(rounds):
        for backend in backends:
            for w in workers:
                t = _time_one(backend, w, specs)
                if (backend, w) not in best or t.wall_s < best[(backend, w)].wall_s:
                    best[(backend, w)] = t
    timings = [
        {**t.__dict__, "runs_per_min": 60 * n_runs / t.wall_s, "runs": n_runs}
        for t in best.values()
    ]
    derived: dict[str, Any] = {}
    for backend in backends:
        if (backend, 1) in best and (backend, 2) in best:
            derived[f"speedup_{backend}_2v1"] = (
                best[(backend, 1)].wall_s / best[(backend, 2)].wall_s
            )
    for w in workers:
        if ("ray", w) in best and ("local", w) in best:
            ray_t, local_t = best[("ray", w)], best[("local", w)]
            idle = ray_t.idle_s - local_t.idle_s
            derived[f"ray_idle_overhead_per_run_s_w{w}"] = idle
            derived[f"ray_idle_overhead_share_w{w}"] = idle / local_t.run_s
            steady = ray_t.per_run_s - local_t.per_run_s
            derived[f"ray_steady_overhead_per_run_s_w{w}"] = steady
            derived[f"ray_steady_overhead_share_w{w}"] = steady / local_t.run_s
            per_run = (ray_t.wall_s - local_t.wall_s) * w / n_runs
            derived[f"ray_overhead_per_run_s_w{w}"] = per_run
            derived[f"ray_overhead_share_w{w}"] = per_run / local_t.run_s
            derived[f"ray_extra_fixed_s_w{w}"] = ray_t.fixed_s - local_t.fixed_s
    sim_s = LEAD_IN_S + BENCH_CYCLES * tc
    local_1 = best.get(("local", 1), min(best.values(), key=lambda t: t.wall_s))
    return {
        "runs": n_runs,
        "rounds": rounds,
        "run": {"agent": "lwpr-ff", "init": "rbd", "Tc": tc, "cycles": BENCH_CYCLES},
        "timings": timings,
        "derived": derived,
        "cost_per_simulated_s": local_1.run_s / sim_s,
        "outside_run_s": local_1.per_run_s - local_1.run_s,
        "provenance": provenance(),
    }


def paper_plan_seconds() -> list[float]:
    """Simulated seconds of every task of the paper's plan for one seed, full length
    (:func:`agents.experiments.paper.runs.plan`): its runs and its babbling data set."""
    from agents.experiments.paper import runs

    settings = runs.Settings(seeds=(0,))
    out = []
    for spec in runs.plan(settings, runs.residual_policies(settings)):
        out.append(LEAD_IN_S + spec.cycles * float(spec.env_kwargs.get("Tc", BENCH_TC)))
        if spec.babbling is not None:
            steps = spec.babbling.n_points * BABBLING_STEPS_PER_POINT
            out.append(BABBLING_RAMP_S + steps * STEP_S)
    return out


def study_plan(
    result: dict[str, Any],
    tasks_s: list[float],
    settings: int = 30,
    cluster_cores: int = 64,
) -> dict[str, float]:
    """Hours for a study of ``settings`` settings, each running tasks of ``tasks_s``
    simulated seconds (the paper's plan for one seed: :func:`paper_plan_seconds`).

    Every simulated second is priced at the measured LWPR-FF cost and every task adds the
    measured cost outside a run (env, agent, record); PD, FF and CT cost less a step, so it
    is an upper estimate for them. Here: the tasks' sum over the measured speed-up of 2
    workers (1 on a single core), plus the local pool's fixed cost; on the cluster,
    ``cluster_cores`` actors with Ray's measured steady overhead per run, bounded below by
    the longest task (the study's tasks are independent but for a babbling data set and the
    run that starts from it, which this does not chain).

    :param result: :func:`benchmark`'s output.
    :param tasks_s: simulated seconds of each task of one setting.
    :param settings: settings of the study.
    :param cluster_cores: the cluster's CPUs.
    """
    if not (isinstance(settings, int) and settings >= 1):
        raise ValueError(f"settings={settings!r} must be an int >= 1")
    if not (isinstance(cluster_cores, int) and cluster_cores >= 1):
        raise ValueError(f"cluster_cores={cluster_cores!r} must be an int >= 1")
    if not tasks_s or min(tasks_s) <= 0:
        raise ValueError(f"tasks_s={tasks_s!r} must be simulated durations > 0 (s)")
    d = result["derived"]
    runs = [result["outside_run_s"] + result["cost_per_simulated_s"] * t for t in tasks_s]
    total_s = settings * sum(runs)
    speedup = max(d.get("speedup_local_2v1", 1.0), 1.0) if machine()["cores"] >= 2 else 1.0
    fixed = next(t["fixed_s"] for t in result["timings"] if t["backend"] == "local")
    overhead = max(0.0, d.get("ray_steady_overhead_per_run_s_w2", 0.0))
    cluster_s = max(
        (total_s + settings * len(runs) * overhead) / cluster_cores, max(runs) + overhead
    )
    return {
        "study_settings": settings,
        "study_tasks": settings * len(runs),
        "setting_simulated_s": float(sum(tasks_s)),
        "setting_s": float(sum(runs)),
        "longest_task_s": float(max(runs)),
        "here_h": (total_s / speedup + max(fixed, 0.0)) / 3600,
        "cluster_cores": cluster_cores,
        "cluster_h": cluster_s / 3600,
    }


def markdown(result: dict[str, Any], plan: dict[str, float]) -> str:
    """The benchmark and the plan as Markdown tables."""
    m = result["provenance"]["machine"]
    run = result["run"]
    lines = [
        f"{result['runs']} runs of LWPR-FF (RBD), {run['cycles']} cycles at Tc = {run['Tc']:g} s, "
        f"fastest of {result['rounds']} alternating rounds, on {m['cpu']} ({m['cores']} cores).",
        "",
        "| backend | workers | sweep (s) | runs/min | mean run (s) | steady per run (s) "
        "| fixed (s) | idle between runs (ms) | Ray start-up (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for t in result["timings"]:
        lines.append(
            f"| {t['backend']} | {t['workers']} | {t['wall_s']:.1f} | {t['runs_per_min']:.1f} | "
            f"{t['run_s']:.2f} | {t['per_run_s']:.2f} | {t['fixed_s']:.1f} | "
            f"{1e3 * t['idle_s']:.1f} | {t['startup_s']:.1f} |"
        )
    lines.append("")
    for key, value in result["derived"].items():
        shown = f"{value:.1%}" if "share" in key else f"{value:.3g}"
        lines.append(f"- `{key}`: {shown}")
    lines += [
        "",
        f"Cost outside a run (env, agent, record): {result['outside_run_s']:.2f} s; in a run: "
        f"{result['cost_per_simulated_s']:.3f} s per simulated s.",
        "",
        f"Plan: {plan['study_settings']} settings x the paper's plan for one seed "
        f"({plan['study_tasks']} tasks, {plan['setting_simulated_s']:.0f} simulated s and about "
        f"{plan['setting_s'] / 60:.1f} min of one core per setting, the longest task "
        f"{plan['longest_task_s']:.0f} s): {plan['here_h']:.1f} h here, "
        f"{plan['cluster_h'] * 60:.0f} min on {plan['cluster_cores']} cores.",
    ]
    return "\n".join(lines) + "\n"
