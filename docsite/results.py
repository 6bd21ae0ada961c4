"""Pages made from the committed results (``results/``) when the site is built.

Each page of :data:`RESULT_PAGES` is one committed Markdown file, as the command that made it
wrote it, under a title; its relative links are rewritten to the copies of their targets that
the site carries under ``results/``. :func:`measured_markdown` renders the benchmark JSON files
as tables. Nothing here holds a number of its own: a re-run that rewrites ``results/`` changes
the pages at the next build.
"""

from __future__ import annotations

import json
import posixpath
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class ResultPage:
    """One site page made from one results file.

    :param page: the page's path in the site's sources (``reproduction/paper.md``).
    :param source: the results file, relative to the repository root.
    :param title: the page's heading (the file's own ``# `` heading is kept if it has one).
    :param intro: a sentence placed under the title: what made the file.
    """

    page: str
    source: str
    title: str
    intro: str


RESULT_PAGES: tuple[ResultPage, ...] = (
    ResultPage("reproduction/paper.md", "results/summary.md",
               "The `paper` plant (default)",
               "`results/summary.md`, written by `crs-gym reproduce`."),
    ResultPage("reproduction/ideal.md", "results/ideal/summary.md",
               "The `ideal` plant", "`results/ideal/summary.md`, written by "
               "`crs-gym reproduce --plant ideal --out results/ideal`."),
    ResultPage("reproduction/sensitivity.md", "results/sensitivity/sensitivity.md",
               "Sensitivity: the claims under one change", "`results/sensitivity/sensitivity.md`, "
               "written by `crs-gym sensitivity --cycles 20 --babble-points 20000`."),
    ResultPage("reproduction/sensitivity-table1.md", "results/sensitivity/table1.md",
               "Sensitivity: each variant's own Table 1", "`results/sensitivity/table1.md`, "
               "written by the same run: whether a variant still fits Table 1 (a plant variant "
               "is not re-fitted)."),
    ResultPage("reproduction/sensitivity-variants.md", "results/sensitivity/variants.md",
               "Sensitivity: the variants", "`results/sensitivity/variants.md`, written by "
               "`crs-gym sensitivity`."),
    ResultPage("reproduction/identifiability.md", "results/identifiability/identifiability.md",
               "Identifiability: what Table 1 determines",
               "`results/identifiability/identifiability.md`, written by `crs-gym "
               "identifiability` from the fits of `crs-gym calibrate --identification` "
               "(`results/identifiability/fits/`)."),
    ResultPage("reproduction/preset-fit.md", "results/identifiability/fits/presliding.md",
               "The shipped preset's fit (`presliding`)",
               "`results/identifiability/fits/presliding.md`, written by `crs-gym calibrate "
               "--identification presliding`; the `paper` preset is this fit."),
    ResultPage("reproduction/calibration.md", "results/calibration/report.md",
               "Calibration report (the earlier default)", "`results/calibration/report.md`, "
               "written by `crs-gym calibrate` for the earlier default, the `friction` "
               "identification; the shipped `paper` preset's fit is "
               "`results/identifiability/fits/presliding.md`."),
    ResultPage("reproduction/refit.md", "results/calibration/refit_encoders_nominal.md",
               "Re-identification from the encoders",
               "`results/calibration/refit_encoders_nominal.md`."),
    ResultPage("reproduction/babbling-model.md", "results/babbling_model.md",
               "What motor babbling leaves in the model", "`results/babbling_model.md`, "
               "written by `crs-gym babbling-model`."),
    ResultPage("benchmarks/lwpr-cross.md", "results/lwpr_cross.md",
               "LWPR accuracy: the cross data sets", "`results/lwpr_cross.md`, written by "
               "`crs-gym lwpr-cross`."),
    ResultPage("benchmarks/learners.md", "results/learners/learners.md",
               "Learners: LWPR and I-SSGPR on the same streams", "`results/learners/learners.md`, "
               "written by `crs-gym benchmark learners`."),
    ResultPage("benchmarks/sweep.md", "results/sweep_bench.md",
               "Sweep backends, Tc = 8 s", "`results/sweep_bench.md`, written by "
               "`crs-gym sweep bench --runs 24`."),
    ResultPage("benchmarks/sweep-short.md", "results/sweep_bench_short.md",
               "Sweep backends, Tc = 2 s", "`results/sweep_bench_short.md`, written by "
               "`crs-gym sweep bench --runs 24 --tc 2`."),
)  # fmt: skip

#: The page :func:`measured_markdown` fills, and the JSON files it reads.
MEASURED_PAGE = "benchmarks/measured.md"
MEASURED_SOURCES = (
    "results/bench_env.json",
    "results/bench_lwpr.json",
    "results/bench_agents.json",
)

_LINK = re.compile(r"(!?\[[^\]]*\]\()([^)\s]+)(\))")


def _is_relative(target: str) -> bool:
    return not re.match(r"^([a-z][a-z0-9+.-]*:|/|#)", target)


def page_markdown(root: Path, spec: ResultPage) -> tuple[str, set[str]]:
    """The page of ``spec`` and the repository files its links need in the site.

    :param root: the repository root.
    :returns: the Markdown, and the paths (relative to ``root``) of the files it links to; each
        is linked at the same path in the site, relative to the page.
    :raises FileNotFoundError: the results file, or a file it links to, does not exist.
    """
    source = root / spec.source
    if not source.is_file():
        raise FileNotFoundError(f"results file {spec.source!r} (page {spec.page}) does not exist")
    text = source.read_text()
    needed: set[str] = set()

    def relink(match: re.Match[str]) -> str:
        target = match.group(2)
        if not _is_relative(target):
            return match.group(0)
        path = posixpath.normpath(posixpath.join(posixpath.dirname(spec.source), target))
        if not (root / path).is_file():
            raise FileNotFoundError(f"{spec.source} links to {target!r}: {path} does not exist")
        needed.add(path)
        relative = posixpath.relpath(path, posixpath.dirname(spec.page) or ".")
        return f"{match.group(1)}{relative}{match.group(3)}"

    body = _LINK.sub(relink, text)
    head = "" if body.lstrip().startswith("# ") else f"# {spec.title}\n\n"
    return f"{head}*Generated from {spec.intro}*\n\n{body}", needed


def _rows(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows] + [""]


def _env_section(data: dict[str, Any]) -> list[str]:
    rows = []
    for plant, entry in data["plants"].items():
        raw, lean = entry["vs_raw"], entry["vs_lean"]
        rows.append([f"`{plant}`", f"{entry['steps_per_cpu_s']:,.0f}",
                     f"{raw['cpu_ratio_median']:.2f} ({raw['cpu_ratio_q1']:.2f}-"
                     f"{raw['cpu_ratio_q3']:.2f})",
                     f"{lean['cpu_ratio_median']:.2f} ({lean['cpu_ratio_q1']:.2f}-"
                     f"{lean['cpu_ratio_q3']:.2f})",
                     f"{raw['wall_ratio_median']:.2f}"])  # fmt: skip
    return [
        "## The env against raw PyBullet loops (`crs-gym benchmark env`)\n",
        f"`{data['env_id']}`, CPU time in {data['chunk']}-step chunks taken in turn, "
        f"{data['rounds']} rounds: median of the per-round ratios (quartiles).\n",
        *_rows(["plant", "env steps per CPU-s", "env / raw", "env / lean", "wall, env / raw"],
               rows),
    ]  # fmt: skip


def _lwpr_section(data: dict[str, Any]) -> list[str]:
    keys = ("updates_per_s", "updates_per_s_batch", "predictions_per_s", "predictions_per_s_batch")
    rows = []
    for case in data["results"]:
        rfs = " / ".join(str(n) for n in case["project"]["num_rfs"])
        ratios = [f"{case['ratio'][k]:.2f}" if "ratio" in case else "–" for k in keys]
        rows.append([case["case"], rfs, *ratios])
    note = "" if data["reference"] else " (no reference library was given: no ratios)"
    return [
        "## LWPR against the reference C library (`crs-gym benchmark lwpr`)\n",
        f"Rate ratio project / C{note}; above 1 the project is faster.\n",
        *_rows(["case", "RFs per output", "updates per call", "updates batch",
                "predictions per call", "predictions batch"], rows),
    ]  # fmt: skip


def _agents_section(data: dict[str, Any]) -> list[str]:
    rows = []
    for agent in data["agents"]:
        rfs = "–" if agent["num_rfs"] is None else " / ".join(str(n) for n in agent["num_rfs"])
        rows.append([agent["label"], f"{agent['agent_median_us']:.1f}",
                     f"{agent['agent_p99_us']:.1f}", f"{agent['env_median_us']:.1f}",
                     f"{agent['total_median_us']:.1f}",
                     f"{agent['total_q1_us']:.1f}-{agent['total_q3_us']:.1f}",
                     f"{agent['total_max_chunk_us']:,.1f}", rfs])  # fmt: skip
    return [
        "## Agents per control step (`crs-gym benchmark agents`)\n",
        f"CPU µs per 1 ms step on `{data['env_id']}`, {data['n_cycles']} cycle(s), medians over "
        f"{data['chunk']}-step chunks; the real-time budget is {data['budget_us']:,.0f} µs.\n",
        *_rows(["agent", "act + observe", "act + observe, p99 of steps", "env step", "total",
                "total, quartiles",
                "slowest chunk", "RFs per output"], rows),
    ]  # fmt: skip


def measured_markdown(root: Path) -> str:
    """The benchmark JSON files of :data:`MEASURED_SOURCES` as tables, one section each.

    :raises FileNotFoundError: one of the files does not exist.
    """
    sections = (_env_section, _lwpr_section, _agents_section)
    lines = ["# Benchmark files\n",
             "*Generated from " + ", ".join(f"`{s}`" for s in MEASURED_SOURCES)
             + ", the last run of each benchmark; the ranges over several runs are on "
             "[Benchmarks](index.md).*\n"]  # fmt: skip
    for name, section in zip(MEASURED_SOURCES, sections, strict=True):
        path = root / name
        if not path.is_file():
            raise FileNotFoundError(f"benchmark file {name!r} does not exist")
        lines.extend(section(json.loads(path.read_text())))
    return "\n".join(lines)
