"""The entry points: one compiled signature each, every other argument type converted.

:meth:`LWPR.update` and :meth:`LWPR.predict` hand their arguments straight to a kernel that
numba may compile for float64 C-contiguous vectors only; anything else is refused at dispatch
and converted. These tests feed other types and layouts and compare with a twin model that
gets float64 vectors, and check that no entry point of :mod:`agents.lwpr.entry` is compiled
for anything but its one signature, whatever the model is given.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from agents.lwpr import LWPR
from agents.lwpr.entry import ENTRY_POINTS


def _as(kind: str, v: np.ndarray):
    """``v`` (float64, exact in float32) as another argument type or layout."""
    if kind == "list":
        return v.tolist()
    if kind == "tuple":
        return tuple(v.tolist())
    if kind == "float32":
        return v.astype(np.float32)
    if kind == "strided":
        return np.repeat(v, 2)[::2]
    ro = v.copy()
    ro.flags.writeable = False
    return ro


KINDS = ["list", "tuple", "float32", "strided", "read-only"]


@pytest.mark.parametrize("kind", KINDS)
def test_other_argument_types_learn_as_float64(kind: str) -> None:
    rng = np.random.default_rng(3)
    X = np.round(rng.uniform(-1, 1, (300, 2)) * 4) / 4  # quarters: exact in float32
    Y = np.round(np.sin(X[:, :1] * 2) * 4) / 4
    a = LWPR(2, 1, init_D=10.0, w_gen=0.2)
    b = LWPR(2, 1, init_D=10.0, w_gen=0.2)
    for x, y in zip(X, Y, strict=True):
        np.testing.assert_array_equal(
            a.update(x.copy(), y.copy()), b.update(_as(kind, x), _as(kind, y))
        )
    q = np.array([0.25, -0.5])
    np.testing.assert_array_equal(a.predict(q), b.predict(_as(kind, q)))
    conf_a = a.predict(q, return_conf=True)[1]
    conf_b = b.predict(_as(kind, q), return_conf=1)[1]  # type: ignore[call-overload]
    np.testing.assert_array_equal(conf_a, conf_b)
    assert a.num_rfs == b.num_rfs and a.num_rfs[0] > 1


def test_numba_compiles_one_signature_per_entry_point() -> None:
    """Vectors and matrices of every kind, with and without a prior (which calls the
    prior's kernels): each entry point keeps the one signature it was compiled for."""
    m = LWPR(2, 1)
    with_prior = LWPR(2, 1, prior=lambda x: np.array([x.sum()]))
    for kind in KINDS:
        v = _as(kind, np.array([0.25, -0.5]))
        for model in (m, with_prior):
            model.update(v, [0.0])
            model.predict(v, return_conf=True)
        X = np.array(_as(kind, np.linspace(-1.0, 1.0, 6))).reshape(3, 2)
        if kind == "read-only":
            X.flags.writeable = False
        m.update_many(X, np.zeros((3, 1)))
        m.predict_many(X, return_conf=True)
    assert with_prior.num_rfs[0] >= 1
    for dispatcher, signature in ENTRY_POINTS:
        assert dispatcher.signatures == [signature], dispatcher.__name__


@pytest.mark.parametrize(
    ("x", "y", "match"),
    [
        (np.zeros(3), np.zeros(1), r"x has shape \(3,\), expected \(2,\)"),
        (np.zeros(2), np.zeros(2), r"y has shape \(2,\), expected \(1,\)"),
        (np.zeros((1, 2)), np.zeros(1), r"x has shape \(1, 2\), expected \(2,\)"),
        (["a", "b"], np.zeros(1), "could not convert"),
    ],
)
def test_wrong_arguments_raise_and_change_nothing(x, y, match: str) -> None:
    m = LWPR(2, 1)
    m.update(np.array([0.1, 0.2]), np.array([0.3]))
    before = m._S.tobytes()
    with pytest.raises(ValueError, match=match):
        m.update(x, y)
    assert m._S.tobytes() == before


@pytest.mark.parametrize("x", [np.zeros(3), np.zeros((1, 2)), np.zeros(1)])
def test_wrong_query_shapes_raise(x: np.ndarray) -> None:
    with pytest.raises(ValueError, match=re.escape(f"x has shape {x.shape}, expected (2,)")):
        LWPR(2, 1).predict(x)
