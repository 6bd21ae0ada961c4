"""The reproduction: claim checks on known numbers, and a small end-to-end run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.experiments.paper import Settings, plan, reproduce
from agents.experiments.paper.report import Series, claims, pm
from agents.experiments.paper.reproduce import README_END, README_START, update_readme


def _series(joint_avg: list[float], task: tuple[float, float, float] = (1.0, 2.0, 0.5)) -> Series:
    """A one-seed series whose cycles have the given average joint error and task profile."""
    n = len(joint_avg)
    joint = np.repeat(np.array(joint_avg)[None, :, None], 3, axis=2)
    task_arr = np.broadcast_to(np.array(task), (1, n, 3)).copy()
    return Series(joint, task_arr, None, np.array([1.0]), [])


def _paper_like() -> dict[str, Series]:
    """Numbers ordered as the paper reports them."""
    return {
        "ff": _series([1.38, 1.38]),
        "ct": _series([1.55, 1.55]),
        "pd": _series([3.0, 3.0], task=(5.0, 6.0, 9.0)),
        "lwpr-mb": _series([1.5, 1.2, 1.00]),
        "lwpr-rbd": _series([1.7, 1.3, 1.02], task=(1.0, 2.0, 0.4)),
        "lwpr-gravity": _series([1.9, 1.4, 1.05]),
    }


def test_every_claim_holds_on_paper_like_numbers() -> None:
    checked = claims(_paper_like())
    assert all(c.holds for c in checked), [c.claim for c in checked if not c.holds]


@pytest.mark.parametrize(
    "label, values, claim_fragment",
    [
        ("ct", [1.0, 1.0], "FF beats CT"),
        ("lwpr-mb", [2.0, 1.2, 1.0], "MB is best"),
        ("lwpr-gravity", [1.6, 1.4, 1.05], "RBD beats gravity"),
        ("lwpr-gravity", [1.9, 1.4, 2.0], "converge"),
    ],
)
def test_a_claim_fails_when_the_numbers_say_so(label, values, claim_fragment) -> None:
    series = _paper_like()
    series[label] = _series(values)
    failed = [c.claim for c in claims(series) if not c.holds]
    assert any(claim_fragment in c for c in failed), failed


def test_mean_and_spread_format() -> None:
    assert pm([1.0, 3.0]) == "2.00 ± 1.41"
    assert pm([0.5]) == "0.50"


def test_plan_covers_the_paper_and_the_payload_run() -> None:
    jobs = plan(Settings(cycles=4, fixed_cycles=1, seeds=(0, 1), babble_points=500))
    labels = {j.label for j in jobs}
    assert {
        "pd",
        "ff",
        "ct",
        "lwpr-mb",
        "lwpr-rbd",
        "lwpr-gravity",
        "ff-payload",
        "lwpr-rbd-payload",
    } <= labels
    payload = [j for j in jobs if j.label == "ff-payload"]
    assert all(j.payload_schedule == {2: 1.0} for j in payload)
    mb = next(j for j in jobs if j.label == "lwpr-mb" and j.seed == 1)
    assert mb.options["babbling"] == {"points": 500, "seed": 1}


@pytest.mark.parametrize(
    "kwargs",
    [{"cycles": 1}, {"seeds": ()}, {"seeds": (0, 0)}, {"babble_points": 10}, {"payload_kg": 0.0}],
)
def test_bad_settings_raise(kwargs) -> None:
    with pytest.raises(ValueError):
        Settings(**kwargs)


def test_a_small_reproduction_writes_every_result(tmp_path) -> None:
    settings = Settings(
        cycles=2,
        fixed_cycles=1,
        seeds=(0,),
        babble_points=300,
        env_kwargs={"Tc": 2.0, "sensor_noise": 1.0},
    )
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n{README_START}\nOLD-BODY-7\n{README_END}\nend\n")
    checked = reproduce(settings, tmp_path / "out", workers=1, readme=readme)
    out = tmp_path / "out"
    for name in ("table1", "table2", "claims", "payload", "comparison"):
        assert (out / f"{name}.md").read_text().startswith("|")
        assert (out / f"{name}.csv").exists()
    for png in ("fig1_ff_vs_ct", "fig2_lwpr_init", "fig3_pd_vs_lwpr", "payload"):
        assert (out / f"{png}.png").stat().st_size > 10_000
    runs = list((out / "runs").glob("*.json"))
    assert len(runs) == len(plan(settings))
    run = json.loads(runs[0].read_text())
    assert {"job", "run"} <= set(run) and run["run"]["cycles"]
    assert len(checked) >= 10
    text = readme.read_text()
    assert "OLD-BODY-7" not in text and "Table 1" in text and "out/fig2_lwpr_init.png" in text
    assert text.endswith("end\n")
    # an interrupted or repeated reproduction reuses what was saved and gives the same tables
    table2 = (out / "table2.md").read_text()
    (out / "table2.md").unlink()
    reproduce(settings, out, workers=1, resume=True)
    assert (out / "table2.md").read_text() == table2
    assert f"({len(runs)} runs reused" in (out / "summary.md").read_text()


def test_update_readme_needs_its_markers(tmp_path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text("no markers\n")
    with pytest.raises(ValueError, match="markers"):
        update_readme(readme, "body")
