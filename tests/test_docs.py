"""The docs site's generated pages, its link check, and the tutorials' code as written."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

from agents.experiments.cli import COMMANDS
from docsite.cli_reference import HELP_TIMES, command_parser, help_times_markdown, subparsers
from docsite.linkcheck import nav_pages, page_html, problems
from docsite.results import (
    MEASURED_PAGE,
    MEASURED_SOURCES,
    RESULT_PAGES,
    ResultPage,
    measured_markdown,
    page_markdown,
)

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def _nav() -> list[str]:
    return list(nav_pages(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"]))


def _code(page: str, lang: str = "python") -> str:
    return "\n".join(re.findall(rf"```{lang}\n(.*?)```", (DOCS / page).read_text(), re.DOTALL))


def test_every_nav_page_is_written_or_generated() -> None:
    generated = {spec.page for spec in RESULT_PAGES} | {MEASURED_PAGE, "cli.md"}
    for page in _nav():
        assert (DOCS / page).is_file() != (page in generated), page
    written = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")}
    assert written <= set(_nav()), written - set(_nav())


def test_a_results_page_is_the_file_with_its_links_moved(tmp_path: Path) -> None:
    (tmp_path / "results" / "sub").mkdir(parents=True)
    (tmp_path / "results" / "sub" / "fig.png").write_bytes(b"png")
    (tmp_path / "results" / "sub" / "report.md").write_text(
        "| a |\n|---|\n| 1.23 |\n\n![f](fig.png) [web](https://x.org/a.png) [here](#a)\n"
    )
    spec = ResultPage("reproduction/report.md", "results/sub/report.md", "Report", "a file.")
    text, needed = page_markdown(tmp_path, spec)
    assert text.startswith("# Report\n")
    assert "| 1.23 |" in text
    assert "![f](../results/sub/fig.png)" in text
    assert "[web](https://x.org/a.png) [here](#a)" in text
    assert needed == {"results/sub/fig.png"}
    (tmp_path / "results" / "sub" / "fig.png").unlink()
    with pytest.raises(FileNotFoundError, match=r"fig\.png"):
        page_markdown(tmp_path, spec)


def test_every_results_page_has_its_file_and_shows_it() -> None:
    for spec in RESULT_PAGES:
        text, _ = page_markdown(ROOT, spec)
        source = (ROOT / spec.source).read_text()
        table_rows = [line for line in source.splitlines() if line.startswith("| ")]
        assert table_rows and all(row in text for row in table_rows), spec.source


def test_the_benchmark_tables_are_the_json_files() -> None:
    text = measured_markdown(ROOT)
    env, lwpr, agents = (json.loads((ROOT / name).read_text()) for name in MEASURED_SOURCES)
    for plant, entry in env["plants"].items():
        ratio = entry["vs_raw"]["cpu_ratio_median"]
        assert f"| `{plant}` | {entry['steps_per_cpu_s']:,.0f} | {ratio:.2f} (" in text
    for case in lwpr["results"]:
        assert f"| {case['case']} |" in text
        assert f"{case['ratio']['updates_per_s_batch']:.2f}" in text
    for agent in agents["agents"]:
        row = f"| {agent['label']} | {agent['agent_median_us']:.1f} | {agent['agent_p99_us']:.1f} |"
        assert row in text


def test_the_cli_page_shows_every_helps_measured_time() -> None:
    """``results/cli_help_times.json`` (``scripts/cli_help_times.py --out``) times every help
    of the parsers, each under the 2 s the CLI promises, and the page shows each time."""
    data = json.loads(HELP_TIMES.read_text())
    sweep = {sub.prog for sub in subparsers(command_parser("sweep"))}
    helps = {"crs-gym --help", "crs-gym --version", *(f"crs-gym {c} --help" for c in COMMANDS)}
    assert set(data["times_s"]) == helps | {f"{prog} --help" for prog in sweep}
    assert data["timed"] == "crs-gym" and "median" in data["statistic"]
    assert all(0 < seconds < 2.0 for seconds in data["times_s"].values()), data["times_s"]
    page = help_times_markdown(HELP_TIMES)
    for name, seconds in data["times_s"].items():
        assert f"| `{name}` | {seconds:.2f} |" in page


def test_the_cli_reference_has_every_command_and_option() -> None:
    parser = command_parser("reproduce")
    assert parser.prog == "crs-gym reproduce"
    assert {"--quick", "--plant", "--resume"} <= set(parser._option_string_actions)
    subs = [sub.prog for sub in subparsers(command_parser("sweep"))]
    assert {"crs-gym sweep run", "crs-gym sweep plot", "crs-gym sweep export"} <= set(subs)
    assert command_parser("benchmark", ["lwpr"]).prog.startswith("crs-gym benchmark")
    with pytest.raises(ValueError, match="unknown command 'nope'"):
        command_parser("nope")
    assert set(COMMANDS) >= {"reproduce", "sweep", "benchmark"}


def _site(root: Path, pages: dict[str, str]) -> Path:
    for name, body in pages.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(f"<html><body>{body}</body></html>")
    return root


def test_the_link_check_passes_a_whole_site(tmp_path: Path) -> None:
    site = _site(tmp_path, {
        "index.html": '<a href="guide/">g</a><a href="guide/#top">t</a><img src="img/a.png">'
                      '<a href="https://example.org/x">x</a><a href="#here" id="here">h</a>',
        "guide/index.html": '<h1 id="top">G</h1><a href="../">home</a>',
        "404.html": '<a href="/guide/">served at any path</a>',
        "img/a.png": "",
    })  # fmt: skip
    assert problems(site, ["index.md", "guide.md"]) == []


def test_the_link_check_finds_what_is_broken(tmp_path: Path) -> None:
    site = _site(tmp_path, {
        "index.html": '<img src="img/missing.png"><a href="guide/#nowhere">x</a>'
                      '<a href="/guide/">abs</a><a href="../../up.html">up</a>',
        "guide/index.html": "<h1 id='top'>G</h1>",
    })  # fmt: skip
    found = problems(site, ["index.md", "guide.md", "tutorials/gone.md"])
    assert found[0] == "nav page tutorials/gone.md: tutorials/gone/index.html was not built"
    text = "\n".join(found)
    assert "'img/missing.png' -> img/missing.png does not exist" in text
    assert "no id 'nowhere' on guide/index.html" in text
    assert "absolute path '/guide/'" in text
    assert "'../../up.html' leaves the site" in text
    assert len(found) == 5


def test_page_html_is_where_mkdocs_writes_a_page() -> None:
    assert page_html("index.md") == "index.html"
    assert page_html("guide/env.md") == "guide/env/index.html"
    assert page_html("reproduction/index.md") == "reproduction/index.html"


def test_the_ray_tutorial_sweep_file_is_the_sweep_it_describes(tmp_path: Path) -> None:
    from agents.experiments.sweepfile import read_sweep_file, specs_from_fields

    path = tmp_path / "init.toml"
    path.write_text(_code("tutorials/ray-cluster.md", "toml"))
    specs = specs_from_fields(read_sweep_file(path))
    assert len(specs) == 12
    assert {spec.agent for spec in specs} == {"lwpr-ff"}
    assert {spec.label for spec in specs} == {
        f"lwpr-ff_init={init}_Tc={tc}" for init in ("rbd", "gravity") for tc in (6.0, 8.0)
    }


@pytest.mark.slow
def test_the_own_agent_tutorial_runs_and_pid_beats_pd() -> None:
    namespace: dict = {}
    exec(compile(_code("tutorials/own-agent.md"), "own-agent.md", "exec"), namespace)
    pid, pd = namespace["pid"].cycles, namespace["pd"].cycles
    assert len(pid) == len(pd) == 2
    assert pid[-1].rms_task_mm_avg < pd[-1].rms_task_mm_avg


@pytest.mark.slow
def test_the_own_learner_tutorial_runs_and_learns() -> None:
    namespace: dict = {}
    exec(compile(_code("tutorials/own-learner.md"), "own-learner.md", "exec"), namespace)
    cycles = namespace["result"].cycles
    assert len(cycles) == 3
    assert cycles[-1].rms_task_mm_avg < cycles[0].rms_task_mm_avg
    with pytest.raises(ValueError, match=r"lam=1\.5"):
        namespace["ForgettingRLS"](9, 3, lam=1.5)


@pytest.mark.slow
def test_the_sb3_tutorial_runs() -> None:
    namespace: dict = {}
    exec(compile(_code("tutorials/sb3.md"), "sb3.md", "exec"), namespace)
    assert namespace["model"].num_timesteps >= namespace["TIMESTEPS"]
    assert namespace["steps"] > 0
