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

from agents.paper import figures, report
from agents.paper.runs import JobResult, Settings, plan, residual_policies, run_jobs

README_START, README_END = "<!-- results:start -->", "<!-- results:end -->"


def _residual_training() -> dict[str, Any]:
    return {
        label: json.loads((path / "train.json").read_text())
        for label, path in residual_policies().items()
    }


def _save_run(result: JobResult, out: Path) -> None:
    runs = out / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    payload = {"job": asdict(result.job), "run": result.run}
    (runs / f"{result.job.label}_seed{result.job.seed}.json").write_text(
        json.dumps(payload, default=str)
    )


def _traces(results: list[JobResult]) -> dict[str, dict[str, np.ndarray]]:
    return {r.job.label: r.trace for r in results if r.trace is not None}


def summary_markdown(
    settings: Settings,
    tables: dict[str, report.Table],
    figure_files: dict[str, Path],
    wall_time_s: float,
    command: str,
    image_prefix: str = "",
) -> str:
    """The results page: the paper's tables and figures side by side with this run's."""

    def img(key: str, alt: str) -> str:
        return f"![{alt}]({image_prefix}{figure_files[key].name})"

    seeds = len(settings.seeds)
    lines = [
        f"Simulated CRS A460, figure-8 at Tc = {settings.env_kwargs.get('Tc', 8.0):g} s, "
        f"{settings.cycles} learning cycles, {seeds} seed{'s' if seeds > 1 else ''} "
        f"(mean ± std over seeds), encoder noise {settings.env_kwargs.get('sensor_noise', 1.0):g} "
        f"count, {settings.babble_points:,} motor-babbling points. Made by `{command}` in "
        f"{wall_time_s / 60:.1f} min on this 2-core machine.",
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
) -> list[report.Claim]:
    """Run every job of :func:`agents.paper.runs.plan`, write all results into ``out``.

    :param readme: also put the summary into this README between its results markers.
    :return: the checked claims.
    """
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    results = run_jobs(plan(settings), settings, workers, on_done=lambda r: _save_run(r, out))
    wall = time.perf_counter() - start
    series = report.collect(results)
    checked = report.claims(series)
    tables = {
        "table1": report.table1(series),
        "table2": report.table2(series),
        "claims": report.claims_table(checked),
        "payload": report.payload_table(series, settings),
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
    body = summary_markdown(settings, tables, figure_files, wall, command)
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
            readme, summary_markdown(settings, tables, figure_files, wall, command, prefix)
        )
    return checked
