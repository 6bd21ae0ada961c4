"""The benchmark script runs and reports what it says (its numbers are not checked here)."""

from __future__ import annotations

import json

import pytest

from agents.issgpr import bench


def test_bench_reports_median_and_p99_of_each_call(capsys: pytest.CaptureFixture[str]) -> None:
    bench.main(["--n-features", "5", "--n", "30", "--warm", "10", "--chunk", "7"])
    result = json.loads(capsys.readouterr().out)
    assert result["n_features"] == 5 and result["n_timed"] == 30
    for call in ("update", "predict", "predict_var"):
        assert 0 < result[f"{call}_median_us"] <= result[f"{call}_p99_us"]
