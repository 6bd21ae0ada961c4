"""The compiled update and prediction kernels make no reference-counting calls and have no
vectorised loops.

Numba reference-counts every array view (``F[d]``, a slice, a row of a 2-D array) with a call
of ``NRT_incref``; the kernels index raw pointers instead (:mod:`agents.lwpr.ptr`). Each entry
point is compiled afresh here (the cached copies keep no LLVM text) for the signature the
model calls it with (:data:`agents.lwpr.entry.ENTRY_POINTS`), as
:func:`agents.lwpr.entry.compile_entry_points` compiles it (without the loop vectoriser), and
its optimised LLVM module, which holds every function it calls, is searched for
``NRT_incref`` and for the loop vectoriser's ``vector.body`` blocks. Both detectors are shown
to work: on functions that make views, directly and in a callee, and on a loop that LLVM
vectorises when it may.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest
from numba import njit

from agents.lwpr import entry
from agents.lwpr.entry import ENTRY_POINTS, MAT, VEC


def optimised_llvm(dispatcher: Callable, signature: tuple, scalar: bool = True) -> str:
    """The optimised LLVM module of a fresh compilation of ``dispatcher``'s Python function
    for ``signature``, without the loop vectoriser if ``scalar`` (as the model's kernels)."""
    fresh = njit(cache=False, error_model="numpy")(dispatcher.py_func)  # type: ignore[attr-defined]
    if scalar:
        with entry.scalar_loops():
            fresh.compile(signature)
    else:
        fresh.compile(signature)
    return fresh.inspect_llvm(signature)


def refcount_calls(dispatcher: Callable, signature: tuple) -> int:
    """Number of ``NRT_incref`` mentions in :func:`optimised_llvm`."""
    return optimised_llvm(dispatcher, signature).count("NRT_incref")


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


def _scales(a, b, out):
    for i in range(a.shape[0]):
        out[i] = 2.0 * a[i] + b[i]


_scales.py_func = _scales  # type: ignore[attr-defined]


def test_the_vector_loop_detector_finds_a_vectorised_loop() -> None:
    """An element-wise loop is vectorised by default and not inside ``scalar_loops``."""
    sig = (VEC, VEC, VEC)
    assert "vector.body" in optimised_llvm(_scales, sig, scalar=False)
    assert "vector.body" not in optimised_llvm(_scales, sig)


@pytest.mark.parametrize(
    ("dispatcher", "signature"), ENTRY_POINTS, ids=[d.__name__ for d, _ in ENTRY_POINTS]
)
def test_kernels_make_no_refcount_calls_and_have_no_vector_loops(dispatcher, signature) -> None:
    llvm = optimised_llvm(dispatcher, signature)
    assert llvm.count("NRT_incref") == 0
    assert "vector.body" not in llvm
