"""Benchmark of the sweep engine: the same short sweep on each backend with 1 and 2 workers.

Measured per configuration (``local`` or ``ray`` x workers): the sweep's wall time, runs per
minute, and the mean in-run time (the runs' own ``wall_time_s``). The configurations alternate
in rounds and each keeps its fastest round, so bursts of load from other programs on the
machine hit all of them alike. Derived: the speed-up of 2 workers over 1 per backend, and
Ray's per-run overhead against the local pool at the same worker count::

    overhead per run = (T_ray - T_local) * workers / runs

as a share of the mean in-run time (target: below 5 % of a 2-cycle run). Ray's start-up
(``ray.init``) is timed separately: a sweep pays it once. From the measured cost per simulated
second, :func:`study_plan` estimates a larger study here and on a bigger cluster.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.experiments.backends import start_ray
from agents.experiments.provenance import machine, provenance
from agents.experiments.runspec import RunSpec
from agents.experiments.sweep import run_sweep

#: The benchmark's runs: LWPR-FF (RBD), 2 cycles of a 2 s figure-8, one seed each.
BENCH_TC = 2.0
BENCH_CYCLES = 2
LEAD_IN_S = 1.0


@dataclass
class Timing:
    """One configuration's fastest round.

    :param backend: ``"local"`` or ``"ray"``.
    :param workers: parallel workers.
    :param wall_s: the sweep's duration (s), without Ray's start-up.
    :param run_s: mean in-run time (s).
    :param startup_s: Ray's ``ray.init`` (s; 0 for local).
    """

    backend: str
    workers: int
    wall_s: float
    run_s: float
    startup_s: float


def bench_specs(n_runs: int) -> list[RunSpec]:
    """``n_runs`` independent short runs (seeds 0..n-1)."""
    kwargs = {"Tc": BENCH_TC, "sensor_noise": 1.0}
    return [
        RunSpec("bench", "lwpr-ff", {"init": "rbd"}, env_kwargs=kwargs, seed=s, cycles=BENCH_CYCLES)
        for s in range(n_runs)
    ]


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
            import ray

            ray.shutdown()
    if result.failures:
        raise RuntimeError("benchmark runs failed:\n" + "\n".join(result.failures))
    run_s = float(np.mean([r.run["wall_time_s"] for r in result.records]))
    return Timing(backend, workers, wall, run_s, startup)


def benchmark(
    n_runs: int = 24,
    rounds: int = 2,
    backends: tuple[str, ...] = ("local", "ray"),
    workers: tuple[int, ...] = (1, 2),
) -> dict[str, Any]:
    """Time the sweep on every (backend, workers), alternating, ``rounds`` times each.

    :param n_runs: runs per sweep (at least 24 for the published numbers).
    :param rounds: rounds over all configurations; each keeps its fastest.
    :param backends: backends to time.
    :param workers: worker counts to time.
    :return: JSON-ready timings, derived ratios and provenance.
    """
    if not (isinstance(n_runs, int) and n_runs >= 2):
        raise ValueError(f"n_runs={n_runs!r} must be an int >= 2")
    if not (isinstance(rounds, int) and rounds >= 1):
        raise ValueError(f"rounds={rounds!r} must be an int >= 1")
    specs = bench_specs(n_runs)
    run_sweep(specs[:1], tempfile.mkdtemp(prefix="sweep-warm-"), progress=False)  # compile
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
            per_run = (ray_t.wall_s - local_t.wall_s) * w / n_runs
            derived[f"ray_overhead_per_run_s_w{w}"] = per_run
            derived[f"ray_overhead_share_w{w}"] = per_run / local_t.run_s
    sim_s = LEAD_IN_S + BENCH_CYCLES * BENCH_TC
    run_s = min(t.run_s for t in best.values())
    return {
        "runs": n_runs,
        "rounds": rounds,
        "run": {"agent": "lwpr-ff", "init": "rbd", "Tc": BENCH_TC, "cycles": BENCH_CYCLES},
        "timings": timings,
        "derived": derived,
        "cost_per_simulated_s": run_s / sim_s,
        "provenance": provenance(),
    }


def study_plan(
    result: dict[str, Any],
    n_runs: int = 500,
    cycles: int = 20,
    tc: float = 8.0,
    cluster_cores: int = 64,
) -> dict[str, float]:
    """Hours for a study of ``n_runs`` runs of ``cycles`` cycles at ``tc`` from the measured cost.

    Here: the faster of 1 worker and 2 workers (the measured speed-up; on a machine shared
    with other programs a second worker may not get a second core); on the cluster:
    ``cluster_cores`` one-CPU tasks at perfect scaling plus Ray's measured per-run overhead
    (the runs are independent, and the longest run bounds the tail).

    :param result: :func:`benchmark`'s output.
    :param n_runs: runs of the study.
    :param cycles: cycles per run.
    :param tc: the trajectory's period (s).
    :param cluster_cores: the cluster's CPUs.
    """
    run_s = result["cost_per_simulated_s"] * (LEAD_IN_S + cycles * tc)
    speedup = result["derived"].get("speedup_local_2v1", 1.0)
    overhead = max(0.0, result["derived"].get("ray_overhead_per_run_s_w2", 0.0))
    cores = machine()["cores"]
    here_s = n_runs * run_s / (max(speedup, 1.0) if cores >= 2 else 1.0)
    waves = -(-n_runs // cluster_cores)
    cluster_s = waves * (run_s + overhead)
    return {
        "study_runs": n_runs,
        "study_cycles": cycles,
        "study_tc_s": tc,
        "run_s": run_s,
        "here_h": here_s / 3600,
        "cluster_cores": cluster_cores,
        "cluster_h": cluster_s / 3600,
    }


def markdown(result: dict[str, Any], plan: dict[str, float]) -> str:
    """The benchmark and the plan as Markdown tables."""
    m = result["provenance"]["machine"]
    lines = [
        f"{result['runs']} runs of LWPR-FF (RBD), {BENCH_CYCLES} cycles at Tc = {BENCH_TC:g} s, "
        f"fastest of {result['rounds']} alternating rounds, on {m['cpu']} ({m['cores']} cores).",
        "",
        "| backend | workers | sweep (s) | runs/min | mean run (s) | Ray start-up (s) |",
        "|---|---|---|---|---|---|",
    ]
    for t in result["timings"]:
        lines.append(
            f"| {t['backend']} | {t['workers']} | {t['wall_s']:.1f} | {t['runs_per_min']:.1f} | "
            f"{t['run_s']:.2f} | {t['startup_s']:.1f} |"
        )
    d = result["derived"]
    lines.append("")
    for key, value in d.items():
        shown = f"{value:.1%}" if "share" in key else f"{value:.3g}"
        lines.append(f"- `{key}`: {shown}")
    lines += [
        "",
        f"Plan: {plan['study_runs']} runs of {plan['study_cycles']} cycles at Tc = "
        f"{plan['study_tc_s']:g} s ({plan['run_s']:.0f} s each): {plan['here_h']:.1f} h here, "
        f"{plan['cluster_h'] * 60:.0f} min on {plan['cluster_cores']} cores.",
    ]
    return "\n".join(lines) + "\n"
