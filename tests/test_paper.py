"""The reproduction: claim checks on known numbers, and small end-to-end runs: what the tables
hold, resume after a settings change and after a corrupt record, and life without the rl extra."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.babbling import BabblingData
from agents.experiments.babbling import collect_babbling
from agents.experiments.paper import Settings, plan
from agents.experiments.paper.babbling_model import babbling_model_report, report_markdown
from agents.experiments.paper.learners import COMPUTE, plan_learners
from agents.experiments.paper.reproduce import reproduce
from agents.experiments.paper.runs import POLICY_DIR, Residuals, residual_policies
from agents.experiments.paper.summary import (
    TABLE_NAMES,
    summary_markdown,
)
from agents.experiments.paper.tables import Table, pm
from agents.experiments.runspec import BabblingSpec, code_version, collect_babbling_file
from crs_gym.presets import plant_digest
from tests.helpers import without_packages

ROOT = Path(__file__).resolve().parents[1]
TINY = Settings(
    cycles=2,
    fixed_cycles=1,
    seeds=(0,),
    babble_points=300,
    env_kwargs={"Tc": 2.0, "sensor_noise": 1.0},
)


def test_mean_and_spread_format() -> None:
    assert pm([1.0, 3.0]) == "2.00 ± 1.41"
    assert pm([0.5]) == "0.50"


def test_plan_covers_the_paper_and_the_payload_run() -> None:
    residuals = Residuals(policies={"residual-ff": Path("x")})
    specs = plan(Settings(cycles=4, fixed_cycles=1, seeds=(0, 1), babble_points=500), residuals)
    by_name = {s.name: s for s in specs}
    labels = ["pd", "ff", "ct", "lwpr-mb", "lwpr-rbd", "lwpr-gravity", "ff-payload"]
    labels += ["lwpr-rbd-payload", "residual-ff"]
    labels += ["issgpr-mb", "issgpr-rbd", "issgpr-gravity", "issgpr-rbd-payload"]
    labels += ["lwpr-rbd-circle", "issgpr-rbd-circle", "ff-circle"]
    assert sorted(by_name) == sorted(f"{label}_seed{k}" for label in labels for k in (0, 1))
    assert by_name["ff-payload_seed1"].payload_schedule == {2: 1.0}
    mb = by_name["lwpr-mb_seed1"].babbling
    assert mb is not None and (mb.seed, mb.n_points) == (1, 500)
    for init in ("mb", "rbd", "gravity", "rbd-payload"):  # twins: only the learner differs
        lwpr, issgpr = by_name[f"lwpr-{init}_seed1"], by_name[f"issgpr-{init}_seed1"]
        assert (lwpr.agent, issgpr.agent) == ("lwpr-ff", "issgpr-ff")
        assert issgpr.options == lwpr.options
        same = ("env_id", "env_kwargs", "seed", "cycles", "payload_schedule", "babbling")
        assert all(getattr(issgpr, f) == getattr(lwpr, f) for f in same)
    for label, agent in (("lwpr", "lwpr-ff"), ("issgpr", "issgpr-ff"), ("ff", "ff")):
        run = by_name[f"{label}-rbd-circle_seed1" if label != "ff" else "ff-circle_seed1"]
        assert (run.agent, run.env_id, run.cycles) == (agent, "crs_gym/A460Circle-v0", 1)
        trained = (run.pretrain_env_id, run.pretrain_cycles)
        assert trained == ((None, 0) if label == "ff" else ("crs_gym/A460Figure8-v0", 4))
    skipped = plan(Settings(cycles=4, seeds=(0,), babble_points=500, learners=False))
    assert not any(s.agent == "issgpr-ff" for s in skipped)
    assert len(skipped) == 8  # PD, FF, CT, three LWPR-FF, two payload runs
    conditions = {"Tc": 8.0, "sensor_noise": 1.0, "plant": "paper"}
    conditions["env_id"] = "crs_gym/A460Figure8-v0"
    conditions["plant_sha256"] = plant_digest("paper")  # the policy checks the plant by content
    assert by_name["residual-ff_seed0"].options == {"path": "x", "conditions": conditions}
    assert [s for s in specs if s.agent == "residual"] == [
        by_name["residual-ff_seed0"],
        by_name["residual-ff_seed1"],
    ]
    assert not any(s.agent == "residual" for s in plan(Settings(), Residuals()))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"cycles": 1}, "cycles=1 must be an int >= 2"),
        ({"seeds": ()}, r"seeds=\(\) must be distinct"),
        ({"seeds": (0, 0)}, r"seeds=\(0, 0\) must be distinct"),
        ({"babble_points": 10}, "babble_points=10 must be an int >= 100"),
        ({"payload_kg": 0.0}, "payload_kg=0.0 must be > 0"),
        ({"lwpr_ff": {"init": "rbd"}}, r"names \['init'\], which the plan sets"),
    ],
)
def test_bad_settings_raise(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        Settings(**kwargs)


def test_a_twin_is_its_lwpr_ff_run_with_the_other_learner() -> None:
    extra = {"learn_from_s": 1.0, "lwpr": {"init_D": 2.0}}
    settings = Settings(cycles=4, seeds=(0,), gains={"kp": 5.0, "kd": 1.0}, lwpr_ff=extra)
    by_name = {s.name: s for s in plan(settings)}
    for init in ("mb", "rbd", "gravity", "rbd-payload"):
        lwpr, twin = by_name[f"lwpr-{init}_seed0"], by_name[f"issgpr-{init}_seed0"]
        assert lwpr.options == {**twin.options, **extra}  # LWPR's own options only
        assert twin.options["init"] == init.removesuffix("-payload")
        assert dataclasses.replace(lwpr, label=twin.label, agent=twin.agent,
                                   options=twin.options, trace_cycles=()) == twin  # fmt: skip
    pd = by_name["pd_seed0"]
    with pytest.raises(ValueError, match="'pd_seed0' \\(pd\\) is not an LWPR-FF run"):
        plan_learners(settings, 0, [pd])
    with pytest.raises(ValueError, match="has seed 0, expected 1"):
        plan_learners(settings, 1, [by_name["lwpr-rbd_seed0"]])


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> tuple[Path, Path, list]:
    """One small reproduction."""
    base = tmp_path_factory.mktemp("repro")
    checked = reproduce(TINY, base / "out", workers=1)
    return base / "out", checked


def _records(out: Path) -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in (out / "runs").glob("*.json")}


def _md_rows(path: Path) -> dict[str, list[str]]:
    lines = path.read_text().splitlines()[2:]
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines]
    return {row[0]: row[1:] for row in cells}


def test_tables_hold_the_runs_numbers(tiny) -> None:
    out, checked = tiny
    records = _records(out)
    assert sorted(records) == sorted(s.name for s in plan(TINY, _residuals_of(records)))
    ff = np.array([c["rms_joint_deg"] for c in records["ff_seed0"]["run"]["cycles"]])
    table1 = _md_rows(out / "table1.md")
    assert table1["FF"][:4] == [f"{v:.2f}" for v in [*ff.mean(axis=0), ff.mean()]]
    assert table1["FF"][4] == "1.75 / 0.88 / 1.51 / 1.38"
    mb = records["lwpr-mb_seed0"]["run"]["cycles"]
    table2 = _md_rows(out / "table2.md")
    assert table2["MB Final"][:3] == [f"{v:.2f}" for v in mb[-1]["rms_task_mm"]]
    claims_md = (out / "claims.md").read_text() + (out / "payload_claims.md").read_text()
    assert len(checked) == 22 and all(c.claim in claims_md for c in checked)
    learners = _md_rows(out / "learners.md")
    issgpr_mb = records["issgpr-mb_seed0"]["run"]["cycles"]
    assert learners["I-SSGPR-FF MB Final"][:3] == [f"{v:.2f}" for v in issgpr_mb[-1]["rms_task_mm"]]
    assert learners["LWPR-FF MB Final"] == table2["MB Final"][:4]
    verdicts = _md_rows(out / "learners_verdicts.md")
    for init, name in (("rbd", "RBD"), ("gravity", "Grav"), ("mb", "MB")):
        errors = [np.mean(records[f"{p}-{init}_seed0"]["run"]["cycles"][-1]["rms_task_mm"])
                  for p in ("lwpr", "issgpr")]  # fmt: skip
        row = verdicts[f"{name}: last cycle"]
        assert row[:2] == [f"{e:.2f}" for e in errors]
        assert row[2] == ("LWPR-FF" if errors[0] <= errors[1] else "I-SSGPR-FF")
        assert row[3] == f"{max(errors) / min(errors):.2f}x"
    compute = verdicts[COMPUTE]  # measured after the runs: CPU µs of act + observe
    p99 = [float(v) for v in compute[:2]]
    assert all(5.0 < v < 50_000.0 for v in p99)
    assert compute[2] in ("LWPR-FF", "I-SSGPR-FF")
    assert float(compute[3].removesuffix("x")) == pytest.approx(max(p99) / min(p99), rel=0.02)
    for label, row in (("issgpr-rbd-circle", "I-SSGPR-FF RBD, frozen, circle"),
                       ("ff-circle", "FF (fixed), circle")):  # fmt: skip
        circle = np.array([c["rms_task_mm"] for c in records[f"{label}_seed0"]["run"]["cycles"]])
        assert learners[row][3] == f"{circle.mean():.2f}"
    assert records["lwpr-rbd-circle_seed0"]["description"]["pretrain"] == {
        "env_id": "crs_gym/A460Figure8-v0", "cycles": 2}  # fmt: skip
    csv_rows = (out / "per_cycle.csv").read_text().splitlines()
    assert len(csv_rows) == 1 + sum(len(r["run"]["cycles"]) for r in records.values())


def _residuals_of(records: dict[str, dict]) -> Residuals:
    return Residuals(
        policies={
            r["label"]: Path(r["options"]["path"])
            for r in records.values()
            if r["description"]["agent"] == "residual"
        }
    )


def test_records_figures_and_provenance(tiny) -> None:
    out, _ = tiny
    record = _records(out)["lwpr-mb_seed0"]
    assert record["description"]["babbling"]["n_points"] == 300
    babbling = Path(record["options"]["babble_data"])
    assert babbling.parent == out / "babbling"
    with np.load(babbling) as data:
        assert data["X"].shape == (300, 9)
    with np.load(out / "traces.npz") as traces:
        assert set(np.unique(traces["lwpr-rbd/cycle"])) == {0, 1}
    for png in ("fig1_ff_vs_ct", "fig2_lwpr_init", "fig3_pd_vs_lwpr", "payload", "learners"):
        assert (out / f"{png}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = (out / "summary.md").read_text()
    assert "![Fig. 1: FF vs CT](fig1_ff_vs_ct.png)" in summary  # beside the figures
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["libraries"]["numpy"] == np.__version__
    assert prov["libraries"]["python"] == ".".join(map(str, sys.version_info[:3]))
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    assert prov["git_commit"].startswith(head.stdout.strip())
    assert f"{prov['machine']['cores']} core" in summary and prov["machine"]["cpu"] in summary
    assert not list(out.rglob(".*.tmp*")), "temporary files left behind"


def test_resume_reruns_exactly_the_runs_whose_settings_changed(tiny, tmp_path) -> None:
    out = tmp_path / "out"
    shutil.copytree(tiny[0], out)
    before = _records(out)
    heavier = Settings(**{**TINY.__dict__, "payload_kg": 2.0})
    reproduce(heavier, out, workers=1, resume=True)
    after = _records(out)
    changed = sorted(k for k in after if after[k]["key"] != before[k]["key"])
    assert changed == ["ff-payload_seed0", "issgpr-rbd-payload_seed0", "lwpr-rbd-payload_seed0"]
    assert after["ff-payload_seed0"]["description"]["payload_schedule"] == {"1": 2.0}
    info = json.loads((out / "run_info.json").read_text())
    assert info["reused"] == len(after) - 3
    assert (info["plant"], info["gains"]) == ("paper", "controller defaults")
    assert "Plant: `paper`" in (out / "summary.md").read_text()
    assert "(+2 kg)" in (out / "payload.md").read_text()
    assert f"({len(after) - 3} runs reused" in (out / "summary.md").read_text()


def test_a_corrupt_record_is_named_and_rerun(tiny, tmp_path, capsys) -> None:
    out = tmp_path / "out"
    shutil.copytree(tiny[0], out)
    path = out / "runs" / "ct_seed0.json"
    good = json.loads(path.read_text())
    path.write_text(path.read_text()[: len(path.read_text()) // 2])  # a half-written file
    table1 = (out / "table1.md").read_text()
    reproduce(TINY, out, workers=1, resume=True)
    assert str(path) in capsys.readouterr().err
    info = json.loads((out / "run_info.json").read_text())
    assert (
        len(info["unreadable_records_rerun"]) == 1
        and str(path) in info["unreadable_records_rerun"][0]
    )
    assert info["reused"] == info["runs"] - 1
    assert json.loads(path.read_text())["run"]["cycles"] == good["run"]["cycles"]
    assert (out / "table1.md").read_text() == table1


@pytest.mark.slow
def test_the_ray_backend_gives_the_same_tables(tiny, tmp_path) -> None:
    out = tmp_path / "ray"
    reproduce(TINY, out, workers=2, backend="ray")
    for name in (*TABLE_NAMES, "per_cycle"):
        got, want = ((d / f"{name}.csv").read_text().splitlines() for d in (out, tiny[0]))
        if name == "learners_verdicts":  # its last row, the compute, is timed afresh
            assert got[-1].startswith(f'"{COMPUTE}",')
            got, want = got[:-1], want[:-1]
        assert got == want
    assert json.loads((out / "run_info.json").read_text())["backend"] == "ray"


def test_without_the_rl_extra_everything_runs(tmp_path) -> None:
    """Residual inference needs neither stable-baselines3 nor torch: with both absent, the
    reproduction still runs every run, the residual policies included (and ``--no-learners``
    leaves out the learner comparison's runs)."""
    code = without_packages("torch", "stable_baselines3") + (
        "from agents.experiments.commands.reproduce import main\n"
        "code = main(sys.argv[1:])\n"
        "assert 'torch' not in sys.modules and 'stable_baselines3' not in sys.modules\n"
        "raise SystemExit(code)\n"
    )
    args = ["--cycles", "2", "--fixed-cycles", "1", "--seeds", "1", "--babble-points", "300"]
    args += ["--Tc", "2", "--workers", "1", "--out", str(tmp_path / "out"), "--no-learners"]
    proc = subprocess.run(
        [sys.executable, "-c", code, *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    names = {p.stem for p in (tmp_path / "out" / "runs").glob("*.json")}
    shipped = sorted(p.name for p in POLICY_DIR.glob("residual_*"))
    assert len(shipped) == 3
    assert {f"{n.replace('_', '-')}_seed0" for n in shipped} <= names and len(names) == 11
    info = json.loads((tmp_path / "out" / "run_info.json").read_text())
    assert info["skipped"] == {}
    assert "Not run here" not in (tmp_path / "out" / "summary.md").read_text()


def test_a_policy_that_does_not_load_is_skipped_with_the_reason(tmp_path) -> None:
    good, broken = tmp_path / "residual_ff", tmp_path / "residual_broken"
    shutil.copytree(POLICY_DIR / "residual_ff", good)
    broken.mkdir()
    shutil.copy(POLICY_DIR / "residual_ff" / "train.json", broken / "train.json")
    found = residual_policies(TINY, policy_dir=tmp_path)
    assert found.policies == {"residual-ff": good}
    assert list(found.skipped) == ["residual-broken"]
    assert "policy.safetensors" in found.skipped["residual-broken"]
    labels = {s.label for s in plan(TINY, found)}
    assert "residual-ff" in labels and "residual-broken" not in labels
    tables = {name: Table(["a"], [["1"]]) for name in TABLE_NAMES}
    figs = {name: Path(f"{name}.png") for name in ("fig1", "fig2", "fig3", "payload")}
    text = summary_markdown(TINY, tables, figs, 60.0, "cmd", skipped=found.skipped)
    assert f"Not run here: `residual-broken` ({found.skipped['residual-broken']})" in text


def test_bad_output_paths_fail_before_any_work(tmp_path, capsys) -> None:
    from agents.experiments.commands.reproduce import main

    afile = tmp_path / "f"
    afile.write_text("x")
    assert main(["--quick", "--out", str(afile)]) == 2
    assert f"output folder {str(afile)!r} exists and is not a folder" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_babbling_model_report_rebuilds_the_runs_mb_exactly(tiny) -> None:
    """Rebuilt from its record, MB gives the run's own first and last cycle to the last bit
    (same options, babbling file, env and seed); with the reset its forgetting factors start
    at init_lambda (0.999) where babbling had annealed them upward."""
    out = tiny[0]
    rows = babbling_model_report(out, workers=1)
    assert [(r["init"], r["reset_lambda"]) for r in rows] == [
        ("mb", False), ("mb", True), ("rbd", False)
    ]  # fmt: skip
    as_run, reset, rbd = rows
    recorded = {k: [c["rms_task_mm_avg"] for c in v["run"]["cycles"]]
                for k, v in _records(out).items()}  # fmt: skip
    mb = recorded["lwpr-mb_seed0"]
    assert (as_run["first_mm"], as_run["last_mm"]) == (mb[0], mb[-1])
    assert rbd["first_mm"] == recorded["lwpr-rbd_seed0"][0]
    assert reset["lambda_median"] == [0.999] * 3
    # With the library's init_D (25) most RFs of a 300-point babbling set hold only the point
    # that made them, so the median may stay at init_lambda; it is never below it.
    assert all(0.999 <= lam < 1.0 for lam in as_run["lambda_median"])
    assert as_run["after_babbling"]["rfs"] == reset["after_babbling"]["rfs"]
    text = report_markdown(rows)
    assert f"{as_run['first_mm']:.2f} / {as_run['last_mm']:.2f}" in text


def test_babbling_runs_under_the_experiments_own_gains(tmp_path) -> None:
    """With gains named (the ideal preset's runs), the babbling PD uses them too: the data set
    equals one collected directly with those gains, and differs from the default gains' one."""
    gains = {"kp": [200.0] * 3, "kd": [4.0] * 3}
    settings = Settings(cycles=2, fixed_cycles=1, seeds=(0,), babble_points=200, gains=gains,
                        env_kwargs={"Tc": 2.0, "sensor_noise": 1.0})  # fmt: skip
    mb, twin = [s.babbling for s in plan(settings) if s.babbling is not None]
    assert twin == mb  # LWPR-FF's and I-SSGPR-FF's mb runs: one data set
    assert mb.gains == gains and mb.description()["gains"] == gains
    path = collect_babbling_file(mb, tmp_path / "b.npz", code_version())
    own = BabblingData.load(path)
    env = ("crs_gym/A460Figure8-v0", settings.run_env_kwargs)
    direct = collect_babbling(*env, n_points=200, seed=0, progress=False, **gains)
    default = collect_babbling(*env, n_points=200, seed=0, progress=False)
    np.testing.assert_array_equal(own.Y, direct.Y)
    assert not np.array_equal(own.Y, default.Y)
    with pytest.raises(ValueError, match=r"babbling gains \['ki'\] unknown"):
        BabblingSpec(10, gains={"ki": 1.0})
