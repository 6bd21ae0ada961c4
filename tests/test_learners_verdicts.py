"""The learner comparison's verdicts (:mod:`agents.experiments.paper.learners`) on hand-made
series: each criterion's cycle, the winner, the margin, and the compute row."""

from __future__ import annotations

import numpy as np
import pytest

from agents.experiments.paper import learners
from agents.experiments.paper.records import Series


def _series(task_avg: list[list[float]]) -> Series:
    """A series whose every axis has the given (seeds, cycles) average task error."""
    task = np.repeat(np.asarray(task_avg, dtype=float)[:, :, None], 3, axis=2)
    seeds = task.shape[0]
    return Series(task / 10, task, None, np.ones(seeds), [], task / 10, task)


def _both(lwpr: list[list[float]], issgpr: list[list[float]], runs: list[str]) -> dict:
    out = {}
    for run in runs:
        out[f"lwpr-{run}"] = _series(lwpr)
        out[f"issgpr-{run}"] = _series(issgpr)
    return out


RUNS = ["rbd", "gravity", "mb", "rbd-payload", "rbd-circle"]


def test_each_criterion_reads_its_cycle_and_the_lower_wins_by_the_ratio() -> None:
    # two seeds, four cycles; the payload arrives in cycle 2
    lwpr = [[8.0, 4.0, 6.0, 2.0], [10.0, 6.0, 8.0, 4.0]]  # first 9, payload 7, last 3, all 6
    issgpr = [[6.0, 5.0, 5.0, 4.0], [6.0, 5.0, 7.0, 4.0]]  # first 6, payload 6, last 4, all 5.25
    got = {v["criterion"]: v for v in learners.verdicts(_both(lwpr, issgpr, RUNS), 2)}
    assert got["RBD: first cycle"]["LWPR-FF"] == pytest.approx(9.0)
    assert got["RBD: first cycle"]["winner"] == "I-SSGPR-FF"
    assert got["RBD: first cycle"]["margin"] == pytest.approx(9.0 / 6.0)
    assert got["MB: last cycle"]["winner"] == "LWPR-FF"
    assert got["MB: last cycle"]["margin"] == pytest.approx(4.0 / 3.0)
    payload = got["payload (RBD): its first cycle"]
    assert (payload["LWPR-FF"], payload["I-SSGPR-FF"]) == pytest.approx((7.0, 6.0))
    transfer = got["transfer to the circle (RBD, frozen)"]
    assert (transfer["LWPR-FF"], transfer["I-SSGPR-FF"]) == pytest.approx((6.0, 5.25))
    assert learners.COMPUTE not in got


def test_the_compute_row_compares_the_p99s_and_the_table_prints_them() -> None:
    series = _both([[5.0, 3.0]], [[4.0, 3.5]], RUNS)
    compute = {"LWPR-FF": 310.0, "I-SSGPR-FF": 248.0}
    rows = learners.verdicts(series, 1, compute)
    assert len(rows) == len(learners.CRITERIA) + 1
    last = rows[-1]
    assert last["criterion"] == learners.COMPUTE and last["winner"] == "I-SSGPR-FF"
    assert last["margin"] == pytest.approx(310.0 / 248.0)
    table = learners.verdicts_table(series, 1, compute)
    assert table.rows[-1] == [learners.COMPUTE, "310", "248", "I-SSGPR-FF", "1.25x"]
    assert table.rows[0][1:] == ["5.00", "4.00", "I-SSGPR-FF", "1.25x"]
    assert len(learners.verdicts_table(series, 1).rows) == len(learners.CRITERIA)


def test_the_compute_row_needs_both_learners() -> None:
    with pytest.raises(ValueError, match=r"compute=\{'LWPR-FF': 300.0\} must give the p99"):
        learners.verdicts(_both([[5.0]], [[4.0]], RUNS), 0, {"LWPR-FF": 300.0})
