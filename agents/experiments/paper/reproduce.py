"""Run the reproduction and write its results: tables (Markdown + CSV), figures, claims, summary.

Every run's per-cycle metrics are saved as it finishes (``runs/<label>_seed<k>.json``), so an
interrupted reproduction loses nothing that has finished.
"""

from __future__ import annotations

import csv
import json
import re
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from agents.experiments.paper import figures, report
from agents.experiments.paper.runs import (
    Job,
    JobResult,
    Settings,
    plan,
    residual_policies,
    run_jobs,
)

README_START, README_END = "<!-- results:start -->", "<!-- results:end -->"


def _residual_training() -> dict[str, Any]:
    return {
        label: json.loads((path / "train.json").read_text())
        for label, path in residual_policies().items()
    }


def _run_file(job: Job, out: Path) -> Path:
    return out / "runs" / f"{job.label}_seed{job.seed}.json"


def _job_key(job: Job) -> str:
    return json.dumps(asdict(job), sort_keys=True, default=str)


def _save_run(result: JobResult, out: Path) -> None:
    path = _run_file(result.job, out)
    path.parent.mkdir(parents=True, exist_ok=True)
    if result.trace is not None:
        np.savez_compressed(path.with_suffix(".npz"), **result.trace)
    payload = {"job": json.loads(_job_key(result.job)), "run": result.run}
    path.write_text(json.dumps(payload, default=str))


def _load_run(job: Job, out: Path) -> JobResult | None:
    """A finished run of exactly this job saved by an earlier invocation, or None."""
    path = _run_file(job, out)
    if not path.exists():
        return None
    saved = json.loads(path.read_text())
    if json.dumps(saved["job"], sort_keys=True) != _job_key(job):
        return None
    trace = None
    if job.trace_cycles:
        if not path.with_suffix(".npz").exists():
            return None
        with np.load(path.with_suffix(".npz")) as data:
            trace = {k: data[k] for k in data.files}
    return JobResult(job, saved["run"], trace)


def _traces(results: list[JobResult]) -> dict[str, dict[str, np.ndarray]]:
    return {r.job.label: r.trace for r in results if r.trace is not None}


def summary_markdown(
    settings: Settings,
    tables: dict[str, report.Table],
    figure_files: dict[str, Path],
    wall_time_s: float,
    command: str,
    image_prefix: str = "",
    reused: int = 0,
) -> str:
    """The results page: the paper's tables and figures side by side with this run's.

    :param reused: how many runs came from an earlier invocation (``resume``).
    """

    def img(key: str, alt: str) -> str:
        return f"![{alt}]({image_prefix}{figure_files[key].name})"

    seeds = len(settings.seeds)
    lines = [
        f"Simulated CRS A460, figure-8 at Tc = {settings.env_kwargs.get('Tc', 8.0):g} s, "
        f"{settings.cycles} learning cycles, {seeds} seed{'s' if seeds > 1 else ''} "
        f"(mean ± std over seeds), encoder noise {settings.env_kwargs.get('sensor_noise', 1.0):g} "
        f"count, {settings.babble_points:,} motor-babbling points. Made by `{command}` in "
        f"{wall_time_s / 60:.1f} min on this 2-core machine"
        + (f" ({reused} runs reused from an earlier invocation)." if reused else "."),
        "",
        "### Table 1: FF vs CT, RMS joint error (deg)",
        "",
        tables["table1"].markdown(),
        img("fig1", "Fig. 1: FF vs CT"),
        "",
        "### Table 2: LWPR-FF initialisation, task-space RMS error (mm), first and last cycle",
        "",
        tables["table2"].markdown(),
        img("fig2", "Fig. 2: per-cycle error by initialisation"),
        "",
        "### Fig. 3: PD vs LWPR-FF (RBD init), task space",
        "",
        img("fig3", "Fig. 3: PD vs LWPR-FF"),
        "",
        "### The paper's claims, checked",
        "",
        tables["claims"].markdown(),
        f"### Beyond the paper: a {settings.payload_kg:g} kg payload from cycle "
        f"{settings.payload_cycle} (avg task RMS, mm)",
        "",
        tables["payload"].markdown(),
        tables["payload_claims"].markdown(),
        img("payload", "Payload added mid-run"),
        "",
        "### All controllers",
        "",
        tables["comparison"].markdown(),
    ]
    return "\n".join(lines) + "\n"


def update_readme(readme: Path, body: str) -> None:
    """Replace the text between the results markers of ``readme`` with ``body``."""
    text = readme.read_text()
    if README_START not in text or README_END not in text:
        raise ValueError(f"{readme} has no {README_START} ... {README_END} markers")
    pattern = re.compile(re.escape(README_START) + ".*?" + re.escape(README_END), re.DOTALL)
    readme.write_text(pattern.sub(lambda _: f"{README_START}\n{body}{README_END}", text))


def reproduce(
    settings: Settings,
    out: Path,
    workers: int = 2,
    command: str = "scripts/reproduce_paper.py",
    readme: Path | None = None,
    resume: bool = False,
) -> list[report.Claim]:
    """Run every job of :func:`agents.experiments.paper.runs.plan`, write all results into ``out``.

    :param readme: also put the summary into this README between its results markers.
    :param resume: reuse the runs an earlier invocation saved in ``out/runs`` for exactly the
        same job (agent, options, cycles, seed, schedule); run only the others.
    :return: the checked claims.
    """
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    jobs = plan(settings)
    reused = [r for r in (_load_run(j, out) for j in jobs) if r is not None] if resume else []
    done = {_job_key(r.job) for r in reused}
    todo = [j for j in jobs if _job_key(j) not in done]
    results = reused + run_jobs(todo, settings, workers, on_done=lambda r: _save_run(r, out))
    wall = time.perf_counter() - start
    series = report.collect(results)
    checked = report.claims(series)
    payload_checked = report.payload_claims(series, settings)
    tables = {
        "table1": report.table1(series),
        "table2": report.table2(series),
        "claims": report.claims_table(checked),
        "payload": report.payload_table(series, settings),
        "payload_claims": report.claims_table(payload_checked),
        "comparison": report.comparison_table(series, _residual_training()),
    }
    for name, table in tables.items():
        table.write(out / name)
    with (out / "per_cycle.csv").open("w", newline="") as f:
        csv.writer(f).writerows(report.per_cycle_rows(series))
    traces = _traces(results)
    np.savez_compressed(
        out / "traces.npz",
        **{f"{label}/{key}": v for label, t in traces.items() for key, v in t.items()},
    )
    figure_files = {
        "fig1": figures.fig1(traces, out / "fig1_ff_vs_ct.png"),
        "fig2": figures.fig2(series, out / "fig2_lwpr_init.png"),
        "fig3": figures.fig3(traces, settings.cycles - 1, out / "fig3_pd_vs_lwpr.png"),
        "payload": figures.fig_payload(series, settings, out / "payload.png"),
    }
    body = summary_markdown(settings, tables, figure_files, wall, command, reused=len(reused))
    (out / "summary.md").write_text(body)
    meta = {
        "settings": asdict(settings),
        "wall_time_s": wall,
        "command": command,
        "terminations": {k: s.terminations for k, s in series.items() if s.terminations},
    }
    (out / "run_info.json").write_text(json.dumps(meta, indent=2))
    if readme is not None:
        prefix = out.resolve().relative_to(readme.resolve().parent).as_posix() + "/"
        update_readme(
            readme,
            summary_markdown(settings, tables, figure_files, wall, command, prefix, len(reused)),
        )
    return checked + payload_checked
