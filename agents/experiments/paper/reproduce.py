"""Run the reproduction and write its results: tables (Markdown + CSV), figures, claims, summary.

The runs go through :func:`agents.experiments.sweep.run_sweep`: each run's record is saved as
it finishes (``runs/<label>_seed<k>.json``), motor-babbling data once per seed
(``babbling/``), so an interrupted reproduction loses only the runs in flight, and
``resume=True`` reruns exactly the runs whose description (settings, code, inputs) changed.
Every file is written under a temporary name and renamed into place; ``provenance.json``
records the libraries, the code version, the git commit and the machine.
"""

from __future__ import annotations

import importlib.util
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from agents.experiments.paper import figures, learners, tables
from agents.experiments.paper.claims import Claim, claims, payload_claims
from agents.experiments.paper.records import Series, collect
from agents.experiments.paper.runs import Settings, plan, residual_policies
from agents.experiments.paper.summary import summary_markdown
from agents.experiments.provenance import provenance
from agents.experiments.sweep import RunRecord, run_sweep
from agents.files import atomic_path, atomic_write_json, atomic_write_text, check_output_path

DEFAULT_COMMAND = "crs-gym reproduce"


def _traces(records: list[RunRecord]) -> dict[str, dict[str, np.ndarray]]:
    return {r.spec.label: r.trace for r in records if r.trace is not None}


def _tables(
    series: dict[str, Series],
    settings: Settings,
    training: dict[str, Any],
    compute: dict[str, float] | None = None,
) -> tuple[dict[str, tables.Table], list[Claim]]:
    checked = claims(series)
    payload_checked = payload_claims(series, settings.payload_cycle)
    out = {
        "table1": tables.table1(series),
        "table2": tables.table2(series),
        "claims": tables.claims_table(checked),
        "payload": tables.payload_table(series, settings.payload_cycle, settings.payload_kg),
        "payload_claims": tables.claims_table(payload_checked),
        "comparison": tables.comparison_table(series, training),
        "paper_vs_run": tables.paper_vs_run(series),
        "sensing": tables.sensing_table(series),
    }
    if settings.learners:
        out["learners"] = learners.learners_table(series)
        out["learners_verdicts"] = learners.verdicts_table(series, settings.payload_cycle, compute)
    return out, checked + payload_checked


def _figures(
    series: dict[str, Series],
    traces: dict[str, dict[str, np.ndarray]],
    settings: Settings,
    out: Path,
) -> dict[str, Path]:
    tc = float(settings.env_kwargs.get("Tc", 8.0))
    extra = (
        {"learners": figures.fig_learners(series, out / "learners.png")}
        if settings.learners
        else {}
    )
    return extra | {
        "fig1": figures.fig1(traces, out / "fig1_ff_vs_ct.png"),
        "fig2": figures.fig2(series, out / "fig2_lwpr_init.png"),
        "fig3": figures.fig3(traces, settings.cycles - 1, tc, out / "fig3_pd_vs_lwpr.png"),
        "payload": figures.fig_payload(
            series, settings.payload_cycle, settings.payload_kg, out / "payload.png"
        ),
    }


def reproduce(
    settings: Settings,
    out: Path,
    workers: int = 2,
    command: str = DEFAULT_COMMAND,
    resume: bool = False,
    backend: str = "local",
    address: str | None = None,
) -> list[Claim]:
    """Run every run of :func:`agents.experiments.paper.runs.plan`, write all results to ``out``.

    :param settings: the experiment's size.
    :param out: the results folder.
    :param workers: parallel processes (or CPUs of a local Ray instance).
    :param command: the command line, quoted in the summary.
    :param resume: reuse the runs an earlier invocation saved in ``out`` whose key (their whole
        description and the code version) matches; rerun the others.
    :param backend: ``"local"`` or ``"ray"`` (:mod:`agents.experiments.backends`).
    :param address: a running Ray cluster for ``backend="ray"``.
    :return: the checked claims.
    :raises RuntimeError: naming the runs that failed, after the rest finished and were saved.
    """
    out = check_output_path(out, directory=True)
    origin = provenance()  # before any output: writing results into a checkout dirties it
    residuals = residual_policies(settings)
    specs = plan(settings, residuals)
    store = importlib.util.find_spec("pyarrow") is not None
    sweep = run_sweep(
        specs, out, backend, workers, address, resume=resume, store=store, progress=True
    )
    if sweep.failures:
        raise RuntimeError(
            f"{len(sweep.failures)} of {len(specs)} runs failed:\n" + "\n".join(sweep.failures)
        )
    series = collect(sweep.records)
    compute = learners.compute_p99(settings) if settings.learners else None
    table_set, checked = _tables(series, settings, residuals.training(), compute)
    for name, table in table_set.items():
        table.write(out / name)
    atomic_write_text(out / "per_cycle.csv", tables.csv_text(tables.per_cycle_rows(series)))
    traces = _traces(sweep.records)
    with atomic_path(out / "traces.npz") as tmp:
        # numpy's stub matches the arrays' names against its allow_pickle: bool argument
        arrays = {f"{label}/{k}": v for label, t in traces.items() for k, v in t.items()}
        np.savez_compressed(tmp, **arrays)  # type: ignore[arg-type]
    figure_files = _figures(series, traces, settings, out)
    wall = sweep.wall_time_s
    summary = summary_markdown(
        settings, table_set, figure_files, wall, command,
        reused=sweep.reused, skipped=residuals.skipped,
    )  # fmt: skip
    atomic_write_text(out / "summary.md", summary)
    atomic_write_json(
        out / "run_info.json",
        {
            "settings": asdict(settings),
            "plant": settings.plant,
            "gains": settings.gains or "controller defaults",
            "wall_time_s": wall,
            "command": command,
            "backend": backend,
            "runs": len(specs),
            "reused": sweep.reused,
            "unreadable_records_rerun": sweep.corrupt,
            "skipped": residuals.skipped,
            "terminations": {k: s.terminations for k, s in series.items() if s.terminations},
        },
    )
    atomic_write_json(out / "provenance.json", origin)
    return checked
