"""``crs-gym benchmark learners``: the quick size end to end, its output paths, its parts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.experiments.commands import bench_learners, benchmark
from agents.experiments.learner_bench import CRITERIA, QUICK, SAMPLE_EVERY, array_bytes, ff_points
from agents.issgpr import ISSGPR


def test_the_quick_size_writes_its_table_and_numbers(tmp_path: Path, capsys) -> None:
    out = tmp_path / "learners.md"
    assert benchmark.main(["learners", "--quick", "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["learners.json", "learners.md"]
    report = json.loads(out.with_suffix(".json").read_text())
    assert [s["stream"] for s in report["streams"]] == ["cross2d s0", "arm"]
    arm = report["streams"][1]["learners"]
    assert set(arm) == {"LWPR (LWPR-FF defaults)"} | {
        f"I-SSGPR {kind} D={d}" for kind in ("cfg", "fit") for d in QUICK.n_features
    }
    for r in arm.values():
        assert set(r["test_nmse"]) == {"figure-8", "circle", "figure-8 Tc 6 s", "figure-8 1 kg"}
        assert all(len(v) == 3 and np.all(np.isfinite(v)) for v in r["test_nmse"].values())
        assert 0 < r["update_median_us"] <= r["update_p99_us"]
        assert r["n_updates"] == QUICK.babble_points + 200  # one 2 s cycle at 100 Hz
    text = out.read_text()
    assert text.count("### ") == 2
    for c in CRITERIA:
        assert text.count(f"- {c.name}: ") == 2
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["learners.txt", "missing/learners.md"])
def test_a_bad_out_is_refused_before_any_work(
    tmp_path: Path, capsys, monkeypatch, name: str
) -> None:
    def never(*args, **kwargs):
        raise AssertionError("the benchmark ran although --out is bad")

    monkeypatch.setattr(bench_learners, "run_benchmark", never)
    (tmp_path / "missing").write_text("a file, not a folder")
    assert bench_learners.main(["--quick", "--out", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crs-gym benchmark learners: error: ") and err.count("\n") == 1


def test_out_is_required(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        bench_learners.main(["--quick"])
    assert exc.value.code == 2 and "--out" in capsys.readouterr().err


def test_memory_counts_the_model_arrays_once() -> None:
    model = ISSGPR(9, 3, n_features=50, lengthscales=1.0, signal_std=1.0, noise_std=0.1)
    F = 100
    expected = 8 * (50 * 9 + F * F + 2 * 3 * F + (F + 3) + F + model._prm.size)
    assert array_bytes(model) == expected
    assert array_bytes([model, model]) == expected


def test_ff_points_sample_every_tenth_step_of_the_cycles() -> None:
    X, Y = ff_points("crs_gym/A460Figure8-v0", {"Tc": 2.0}, 1, seed=0)
    assert X.shape == (2000 // SAMPLE_EVERY, 9) and Y.shape == (200, 3)
    assert np.all(np.abs(Y) <= 32.0)
