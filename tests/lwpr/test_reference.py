"""Agreement with the reference C library 1.2.6 (its traces and benchmark results, kept in
``tests/data/lwpr``; provenance in its README).

With the reference's settings every ``update`` return value of the cross2d traces agrees with
the reference to a few 1e-15 over all 10,000 updates and the RF counts are identical
throughout; the cross25d trace agrees equally with ``prune="larger"`` (the C code's pruning
rule) and parts at the first pruning (update 205) with the paper's rule. The tests assert 1e-9
over the first 1,000 updates to leave room for other rounding orders (CPUs, compilers).

Accuracy bounds come from the reference's results over 10 seeds (mean ``m``, standard
deviation ``s``): a mean over ``k`` seeds must not exceed ``m + 2 s / sqrt(k)``
(:func:`agents.lwpr.bench.cross.nmse_bound`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.lwpr.bench.cross import REFERENCE, nmse_bound
from agents.lwpr.bench.data import load_reference, load_trace, reference_settings, run_reference


@pytest.mark.parametrize("settings", ["matlab_demo", "c_demo_settings"])
def test_cross2d_trace_matches_reference(settings: str, data_dir: Path) -> None:
    ref = load_trace(f"cross2d_{settings}", data_dir)
    overrides = json.loads(str(ref["settings"]))
    data, _ = load_reference("cross2d", 0, data_dir)
    model, _, yp = run_reference("cross2d", 0, data_dir, **reference_settings(overrides))
    diff = np.abs(yp[:, 0] - ref["yp_train"][:, 0])
    assert diff[:1000].max() < 1e-9
    assert diff.max() < 1e-6
    np.testing.assert_array_equal(model.num_rfs[0], ref["num_rfs"][-1, 0])
    y, conf = model.predict_many(data["Xt"], return_conf=True)
    np.testing.assert_allclose(y, ref["Yp_test"], atol=1e-8)
    np.testing.assert_allclose(conf, ref["conf_test"], rtol=1e-6)


def test_cross25d_trace_matches_reference_with_c_pruning(data_dir: Path) -> None:
    ref = load_trace("cross25d_matlab_nD_demo", data_dir)
    model, _, yp = run_reference("cross25d", 0, data_dir, prune="larger")
    diff = np.abs(yp[:, 0] - ref["yp_train"][:, 0])
    assert diff.max() < 1e-6
    assert model.num_rfs[0] == int(ref["num_rfs"][-1, 0])


def test_cross25d_paper_pruning_agrees_until_first_prune(data_dir: Path) -> None:
    ref = load_trace("cross25d_matlab_nD_demo", data_dir)
    first_prune = int(np.flatnonzero(np.diff(ref["num_rfs"][:, 0]) < 0)[0]) + 1
    _, _, yp = run_reference("cross25d", 0, data_dir)
    diff = np.abs(yp[:, 0] - ref["yp_train"][:, 0])
    assert diff[: first_prune + 1].max() < 1e-9
    assert diff[first_prune + 1 :].max() > 1e-6  # the rules differ: the trajectories part


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cross2d_nmse_as_reference(seed: int, data_dir: Path) -> None:
    """Each seed within three reference standard deviations of the reference mean, and an
    RF count in the reference's range over its seeds (34-44)."""
    model, err, _ = run_reference("cross2d", seed, data_dir)
    mean, sd, _ = REFERENCE["cross2d"]
    assert err <= mean + 3 * sd
    assert 34 <= model.num_rfs[0] <= 44


@pytest.mark.slow
def test_cross2d_all_seeds(data_dir: Path) -> None:
    runs = [run_reference("cross2d", s, data_dir) for s in range(10)]
    errs = [e for _, e, _ in runs]
    rfs = [m.num_rfs[0] for m, _, _ in runs]
    assert np.mean(errs) <= nmse_bound("cross2d", 10)
    assert abs(np.mean(rfs) - REFERENCE["cross2d"][2]) <= 2.0
    assert all(34 <= k <= 44 for k in rfs)


# Measured mean nMSE over seeds 0-2 (bounds: cross20d 0.0155, cross25d 0.0691): with the C
# code's pruning rule cross20d 0.0109 and cross25d 0.0687; with the paper's rule and w_prune 0.9
# (the authors' Matlab default) cross20d 0.0144; with the paper's rule and the reference's
# w_prune 0.7 cross20d 0.128 (seed 1 collapses to 0.348 through ~1000 prunings, most of them
# removing the RF that had seen more data) and cross25d 0.0946 (0.141 / 0.081 / 0.061).
_PAPER_RULE_MISSES = (
    "the paper's pruning rule with the reference's w_prune 0.7 prunes the RF that has seen "
    "more data in most prunings; measured mean nMSE over seeds 0-2: {}"
)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("cross20d", {"prune": "larger"}),
        ("cross20d", {"prune": "smaller", "w_prune": 0.9}),
        ("cross25d", {"prune": "larger"}),
        pytest.param(
            "cross20d",
            {"prune": "smaller"},
            marks=pytest.mark.xfail(
                strict=True, reason=_PAPER_RULE_MISSES.format("0.128 (bound 0.0155)")
            ),
        ),
        pytest.param(
            "cross25d",
            {"prune": "smaller"},
            marks=pytest.mark.xfail(
                strict=True, reason=_PAPER_RULE_MISSES.format("0.0946 (bound 0.0691)")
            ),
        ),
    ],
)
def test_high_dimensional_cross(name: str, overrides: dict, data_dir: Path) -> None:
    errs = [run_reference(name, s, data_dir, **overrides)[1] for s in range(3)]
    assert np.mean(errs) <= nmse_bound(name, 3)
