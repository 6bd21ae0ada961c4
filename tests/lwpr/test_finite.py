"""Updates that would make the state non-finite are refused and leave the model unchanged;
:meth:`LWPR.update_many` is :meth:`LWPR.update` row by row."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.lwpr import LWPR


def trained(**kw: object) -> LWPR:
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (500, 2))
    Y = np.sin(3 * X[:, :1])
    m = LWPR(2, 1, init_D=10.0, w_gen=0.2, **kw)
    for x, y in zip(X, Y, strict=True):
        m.update(x, y)
    return m


def raw_state(m: LWPR) -> bytes:
    """Every byte of the model's state buffer (header, parameters, workspace, RF rows)."""
    return m._S.tobytes()


@pytest.mark.parametrize("kw", [{}, {"diag_only": False, "meta": True}])
@pytest.mark.parametrize(
    ("x", "y", "match"),
    [
        ([0.1, 0.2], [1e160], r"y\[0\]=1e\+160 is not finite or beyond"),
        ([0.1, 0.2], [-1e300], r"y\[0\]=-1e\+300"),
        ([0.1, 0.2], [np.nan], r"y\[0\]=nan"),
        ([0.1, 0.2], [np.inf], r"y\[0\]=inf"),
        ([1e160, 0.2], [0.0], r"x\[0\]=1e\+160"),
        ([0.1, -1e300], [0.0], r"x\[1\]=-1e\+300"),
        ([0.1, np.nan], [0.0], r"x\[1\]=nan"),
    ],
)
def test_overflowing_update_is_refused_and_changes_nothing(
    kw: dict, x: list, y: list, match: str, state_of, same_state
) -> None:
    m = trained(**kw)
    before, saved = raw_state(m), state_of(m)
    with pytest.raises(ValueError, match=match):
        m.update(np.array(x), np.array(y))
    assert raw_state(m) == before
    same_state(saved, state_of(m))
    assert np.all(np.isfinite(m.predict(np.array([0.1, 0.2]), return_conf=True)[1]))


def test_limit_applies_to_normalised_values() -> None:
    m = LWPR(1, 1, norm_out=1e-10)
    with pytest.raises(ValueError, match=r"y\[0\]=1000000000000000.0 .*normalised"):
        m.update(np.zeros(1), np.array([1e15]))
    assert m.n_data == 0


@pytest.mark.parametrize("kw", [{}, {"diag_only": False, "meta": True}])
def test_outliers_at_the_limit_keep_the_state_finite(kw: dict) -> None:
    """Thousands of accepted outliers at the input limit (1e20): every number of the state
    stays finite and predictions stay finite."""
    m = trained(**kw)
    rng = np.random.default_rng(1)
    for t in range(2000):
        x = rng.uniform(-1, 1, 2) * (1e20 if t % 3 == 0 else 1.0)
        m.update(x, np.array([1e20 * rng.choice([-1.0, 1.0])]))
    assert np.all(np.isfinite(m._F))
    y, conf = m.predict_many(rng.uniform(-1, 1, (50, 2)), return_conf=True)
    assert np.all(np.isfinite(y)) and np.all(np.isfinite(conf))


@pytest.mark.parametrize("kw", [{}, {"diag_only": False, "meta": True}, {"prune": "larger"}])
def test_update_many_equals_update_row_by_row(kw: dict, state_of, same_state) -> None:
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, (3000, 2))
    Y = np.stack([np.sin(3 * X[:, 0]), X[:, 0] * X[:, 1]], axis=1)
    a = LWPR(2, 2, init_D=25.0, w_gen=0.3, w_prune=0.8, **kw)
    b = LWPR(2, 2, init_D=25.0, w_gen=0.3, w_prune=0.8, **kw)
    yp_a = np.array([a.update(x, y) for x, y in zip(X, Y, strict=True)])
    yp_b = np.concatenate([b.update_many(X[:7], Y[:7]), b.update_many(X[7:], Y[7:])])
    np.testing.assert_array_equal(yp_a, yp_b)
    assert a.num_rfs == b.num_rfs and sum(a.num_rfs) > 16  # the batch grew the RF storage
    same_state(state_of(a), state_of(b))


def test_update_many_checks_every_row_first(state_of, same_state, tmp_path: Path) -> None:
    m = trained()
    before = state_of(m)
    X = np.zeros((5, 2))
    Y = np.zeros((5, 1))
    Y[3, 0] = 1e160
    with pytest.raises(ValueError, match=r"Y\[3\]\[0\]=1e\+160"):
        m.update_many(X, Y)
    with pytest.raises(ValueError, match=r"X has shape \(5, 3\)"):
        m.update_many(np.zeros((5, 3)), Y)
    with pytest.raises(ValueError, match="X has 4 rows but Y has 5"):
        m.update_many(X[:4], Y)
    same_state(before, state_of(m))
