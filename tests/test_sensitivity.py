"""The sensitivity study: its variants reach the runs, shared runs run once, claims are checked
per variant, and the table, figure and command say which outcome changes where."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.experiments.commands.sensitivity import main
from agents.experiments.paper.claims import claims
from agents.experiments.paper.runs import Settings
from agents.experiments.paper.sensitivity import (
    VARIANTS,
    Variant,
    flips,
    member_series,
    run_sensitivity,
    sensitivity_figure,
    sensitivity_plan,
    sensitivity_table,
    table1_residuals,
    table1_table,
    variant_settings,
)
from agents.experiments.runspec import RunSpec
from agents.experiments.sweep import RunRecord
from tests.test_claims import paper_run

SMALL = Settings(cycles=2, fixed_cycles=1, seeds=(0,), babble_points=100)
BY_NAME = {v.name: v for v in VARIANTS}


def test_each_variant_changes_only_its_own_setting() -> None:
    rigid = variant_settings(SMALL, BY_NAME["rigid"])
    assert rigid.plant == {"base": "paper", "stiffness": 0.0}
    assert rigid.env_kwargs == SMALL.env_kwargs and rigid.lwpr_ff == {}
    tc = variant_settings(SMALL, BY_NAME["tc-6"])
    assert tc.env_kwargs == {**SMALL.env_kwargs, "Tc": 6.0} and tc.plant == "paper"
    init_d = variant_settings(SMALL, BY_NAME["init-D-8"])
    assert init_d.lwpr_ff == {"lwpr": {"init_D": 8.0}} and init_d.plant == "paper"
    with pytest.raises(ValueError, match="plant variants need a preset plant"):
        variant_settings(Settings(plant={"base": "paper"}), BY_NAME["rigid"])


def test_the_plan_labels_runs_by_variant_and_runs_a_shared_run_once() -> None:
    study = sensitivity_plan(SMALL, [BY_NAME[n] for n in ("default", "init-D-8", "noise-0")])
    labels = {s.label for s in study.specs}
    assert len(labels) == len(study.specs)
    assert not any(s.label.endswith("-payload") or s.trace_cycles for s in study.specs)
    # a learner variant changes only LWPR-FF: PD, FF and CT are the default's runs
    assert dict(study.members["init-D-8"])["ff"] == "default~ff"
    assert dict(study.members["init-D-8"])["lwpr-rbd"] == "init-D-8~lwpr-rbd"
    assert dict(study.members["noise-0"])["ff"] == "noise-0~ff"  # the task changes every run
    spec = {s.label: s for s in study.specs}
    assert spec["init-D-8~lwpr-rbd"].options["lwpr"] == {"init_D": 8.0}
    assert spec["noise-0~pd"].env_kwargs["sensor_noise"] == 0.0
    assert len(study.specs) == 6 + 3 + 6
    with pytest.raises(ValueError, match="distinct"):
        sensitivity_plan(SMALL, [BY_NAME["default"], BY_NAME["default"]])


def _records(swap: bool) -> list[RunRecord]:
    """Records holding the paper's numbers (tests.test_claims.paper_run); ``swap`` exchanges
    FF's and CT's so that FF no longer beats CT."""
    records = []
    for label, s in paper_run().items():
        if swap and label in ("ff", "ct"):
            label = "ct" if label == "ff" else "ff"
        cycles = [
            {
                "rms_joint_deg": list(j),
                "rms_task_mm": list(t),
                "num_rfs": None,
                "rms_joint_deg_link": list(j),
                "rms_task_mm_link": list(t),
            }
            for j, t in zip(s.joint[0], s.task[0], strict=True)
        ]
        run = {"cycles": cycles, "wall_time_s": 1.0, "termination": None}
        records.append(RunRecord(RunSpec(f"{'b' if swap else 'a'}~{label}", "pd"), "k", run))
    return records


def test_claims_are_checked_per_variant_and_the_outputs_show_the_flips(tmp_path) -> None:
    records = _records(False) + _records(True)
    labels = [r.spec.label.split("~")[1] for r in _records(False)]
    members = {n: [(label, f"{n}~{label}") for label in labels] for n in ("a", "b")}
    checked = {n: claims(s) for n, s in member_series(records, members).items()}
    assert all(c.holds for c in checked["a"])  # the paper's numbers: every claim
    failed = [c.claim for c in checked["b"] if not c.holds]
    assert failed and all("FF" in c or "CT" in c for c in failed), failed
    variants = [Variant("a", "baseline", "x"), Variant("b", "task", "y")]
    assert flips(checked, "a") == {c: ["b"] for c in failed}
    table = sensitivity_table(checked, variants).markdown()
    assert "| claims that hold (of 19) | 19 | " + str(19 - len(failed)) + " |" in table
    assert "**no** -" in table
    png = sensitivity_figure(checked, variants, tmp_path / "s.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_grid_says_which_variant_leaves_table1() -> None:
    labels = [r.spec.label.split("~")[1] for r in _records(False)]
    members = {n: [(label, f"{n}~{label}") for label in labels] for n in ("a", "b")}
    series = member_series(_records(False) + _records(True), members)
    assert table1_residuals(series["a"]) == pytest.approx([0.0] * 6)  # the paper's own numbers
    swapped = table1_residuals(series["b"])  # FF's errors are CT's: FF 2 is 1.05 / 0.88 - 1
    assert swapped[1] == pytest.approx(1.05 / 0.88 - 1) and swapped[4] == pytest.approx(
        0.88 / 1.05 - 1
    )
    checked = {n: claims(s) for n, s in series.items()}
    table1 = {n: table1_residuals(s) for n, s in series.items()}
    variants = [Variant("a", "baseline", "x"), Variant("b", "task", "y")]
    rows = sensitivity_table(checked, variants, table1).rows
    assert rows[0][1:] == ["+0% (fits)", "**+19% (leaves Table 1)**"]
    assert rows[0][0].startswith("Table 1: the largest of the six residuals")
    assert len(rows) == len(checked["a"]) + 2
    own = table1_table(table1, ["a", "b"])
    assert own.header[1:4] == ["FF 1 (deg)", "FF 2 (deg)", "FF 3 (deg)"]
    paper_row = ["Table 1 (the paper)", "1.75", "0.88", "1.51", "1.82", "1.05", "1.78", ""]
    assert own.rows[0] == paper_row
    assert own.rows[1][1:] == ["1.750 (+0%)", "0.880 (+0%)", "1.510 (+0%)", "1.820 (+0%)",
                               "1.050 (+0%)", "1.780 (+0%)", "yes"]  # fmt: skip
    # b's FF is the paper's CT (and the reverse): FF 2 reads 1.05, 19 % above 0.88.
    assert own.rows[2][1:3] == ["1.820 (+4%)", "1.050 (+19%)"] and own.rows[2][-1] == "**no**"


def test_the_command_rejects_unknown_variants_and_bad_outputs(tmp_path, capsys) -> None:
    assert main(["--only", "default", "tc-99", "--out", str(tmp_path / "o")]) == 2
    assert "unknown variant(s) ['tc-99']; valid:" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["--quick", "--out", str(blocker / "o")]) == 2
    assert "crs-gym sensitivity: error:" in capsys.readouterr().err


@pytest.mark.slow
def test_a_small_study_runs_end_to_end(tmp_path: Path) -> None:
    variants = [BY_NAME["default"], BY_NAME["no-delay"]]
    checked = run_sensitivity(SMALL, tmp_path, variants, workers=2)
    assert set(checked) == {"default", "no-delay"}
    assert all(len(cs) == 19 for cs in checked.values())
    assert all(np.isfinite(c.margin) for cs in checked.values() for c in cs)
    table = (tmp_path / "sensitivity.md").read_text()
    assert table.count("\n") == 19 + 4  # header, rule, Table 1's fit, 19 claims, the count
    assert table.splitlines()[2].startswith("| Table 1: the largest of the six residuals")
    assert (tmp_path / "sensitivity.png").stat().st_size > 0
    own = (tmp_path / "table1.md").read_text().splitlines()  # header, rule, the paper, 2 variants
    assert len(own) == 5 and [r.split(" | ")[0] for r in own[3:]] == ["| default", "| no-delay"]
    records = [json.loads(p.read_text()) for p in (tmp_path / "runs").glob("*.json")]
    assert len(records) == 12
    plants = {json.dumps(r["description"]["env_kwargs"]["plant"]) for r in records}
    assert plants == {'"paper"', json.dumps({"base": "paper", "delay_steps": 0.0})}
