"""The compiled update and prediction kernels make no reference-counting calls.

Numba reference-counts every array view (``F[d]``, a slice, a row of a 2-D array) with a call
of ``NRT_incref``; the kernels index raw pointers instead (:mod:`agents.lwpr.ptr`). Each entry
point is compiled afresh here (the cached copies keep no LLVM text) for the signatures the
model calls it with, and its optimised LLVM module, which holds every function it calls, is
searched for ``NRT_incref``. The detector is shown to work on functions that make views,
directly and in a callee.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from numba import njit, types

from agents.lwpr import kernels, prior_kernel
from agents.lwpr import predict_kernels as pk

VEC = types.float64[::1]
MAT = types.float64[:, ::1]
CUBE = types.float64[:, :, ::1]


def refcount_calls(dispatcher: Callable, signature: tuple) -> int:
    """Number of ``NRT_incref`` mentions in the optimised LLVM module of a fresh compilation
    of ``dispatcher``'s Python function for ``signature``."""
    fresh = njit(cache=False, error_model="numpy")(dispatcher.py_func)  # type: ignore[attr-defined]
    fresh.compile(signature)
    return fresh.inspect_llvm(signature).count("NRT_incref")


@njit(cache=False)
def _row_sum(v):
    return v[0] + v[-1]


def _makes_views(A):
    total = 0.0
    for k in range(A.shape[0]):
        total += A[k].sum()
    return total


def _calls_a_view_maker(A):
    total = 0.0
    for k in range(A.shape[0]):
        total += _row_sum_of(A, k)
    return total


@njit(cache=False)
def _row_sum_of(A, k):
    row = A[k]
    return _row_sum(row)


_makes_views.py_func = _makes_views  # type: ignore[attr-defined]
_calls_a_view_maker.py_func = _calls_a_view_maker  # type: ignore[attr-defined]


@pytest.mark.parametrize("fn", [_makes_views, _calls_a_view_maker])
def test_the_detector_finds_views(fn: Callable) -> None:
    """A loop over rows of a 2-D array, and one whose callee takes the row: both count."""
    assert refcount_calls(fn, (MAT,)) > 0


@pytest.mark.parametrize(
    ("name", "dispatcher", "signature"),
    [
        ("update", kernels.update, (VEC, VEC, VEC, VEC)),
        ("update_many", kernels.update_many, (VEC, MAT, MAT, MAT, types.int64)),
        ("predict", pk.predict, (VEC, VEC, MAT)),
        ("predict_many", pk.predict_many, (VEC, MAT, types.boolean, CUBE)),
        ("max_weights", pk.max_weights, (VEC, VEC, VEC)),
        (
            "init_prior_rf",
            prior_kernel.init_prior_rf,
            (VEC, types.int64, VEC, types.float64, VEC, types.float64),
        ),
    ],
)
def test_kernels_make_no_reference_counting_calls(name: str, dispatcher, signature) -> None:
    assert refcount_calls(dispatcher, signature) == 0, name


def test_the_model_calls_the_kernels_with_these_signatures() -> None:
    """The signatures above are those the model's calls compile (so the test checks the code
    that runs)."""
    from agents.lwpr import LWPR

    m = LWPR(2, 1)
    m.update(np.zeros(2), np.zeros(1))
    m.update_many(np.zeros((3, 2)), np.zeros((3, 1)))
    m.predict(np.zeros(2))
    m.predict_many(np.zeros((3, 2)))
    assert kernels.update.signatures == [(VEC, VEC, VEC, VEC)]
    assert (VEC, MAT, MAT, MAT, types.int64) in kernels.update_many.signatures
    assert pk.predict.signatures == [(VEC, VEC, MAT)]
    assert (VEC, MAT, types.boolean, CUBE) in pk.predict_many.signatures
