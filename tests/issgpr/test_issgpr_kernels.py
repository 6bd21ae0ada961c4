"""The rank-1 Cholesky update against numpy, and the compiled entry points: no reference
counting and no allocation in their code.

Numba reference-counts arrays it makes (views it cannot prove short-lived, new arrays) with
calls of ``NRT_incref`` / ``NRT_decref``, and allocates with ``NRT_MemInfo_alloc*``. Each entry
point is compiled afresh (the cached copies keep no LLVM text) for the signature the model
calls it with (:data:`agents.issgpr.entry.ENTRY_POINTS`); its optimised LLVM module holds the
kernel and every function it calls, and the bodies of all of them but the CPython wrapper
(which unboxes the arguments once per call, outside the kernel) are searched for those calls.
(Numba prunes the reference counts of short-lived views itself; the detectors are shown to
find a view kept in a list and an allocation in a loop.)
"""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np
import pytest
from numba import njit

from agents.issgpr import kernels
from agents.issgpr.entry import ENTRY_POINTS, MAT

_REFCOUNT = re.compile(r"@NRT_(incref|decref)\(")
_ALLOC = re.compile(r"@NRT_MemInfo_alloc|@NRT_Allocate")


def kernel_llvm(fn: Callable, signature: tuple) -> str:
    """The optimised LLVM of a fresh compilation of ``fn`` for ``signature``: the bodies of
    its functions other than the CPython wrapper and the runtime's own helpers."""
    py = getattr(fn, "py_func", fn)
    fresh = njit(cache=False, error_model="numpy")(py)
    fresh.compile(signature)
    kept, keep = [], False
    for line in fresh.inspect_llvm(signature).splitlines():
        if line.startswith("define"):
            name = line.split("@", 1)[1].split("(", 1)[0]
            keep = not (name.startswith(("_ZN7cpython", "NRT_")))
        elif line.startswith("}"):
            keep = False
        elif keep:
            kept.append(line)
    return "\n".join(kept)


def _keeps_a_view(A, out):
    rows = [A[0]]
    for k in range(A.shape[0]):
        out[k, 0] = rows[0][k]


def _allocates(A, out):
    for k in range(A.shape[0]):
        tmp = np.empty(A.shape[1])
        tmp[0] = A[k, 0]
        out[k, 0] = tmp[0]


def test_the_detectors_find_views_and_allocations() -> None:
    assert _REFCOUNT.search(kernel_llvm(_keeps_a_view, (MAT, MAT)))
    assert _ALLOC.search(kernel_llvm(_allocates, (MAT, MAT)))


@pytest.mark.parametrize(
    ("dispatcher", "signature"), ENTRY_POINTS, ids=[d.__name__ for d, _ in ENTRY_POINTS]
)
def test_entry_points_neither_refcount_nor_allocate(dispatcher, signature) -> None:
    llvm = kernel_llvm(dispatcher, signature)
    assert not _REFCOUNT.search(llvm)
    assert not _ALLOC.search(llvm)


@pytest.mark.parametrize("s", [1.0, 0.93])
def test_rank_one_update_matches_numpys_cholesky(s: float) -> None:
    rng = np.random.default_rng(5)
    F, m = 12, 3
    G = rng.standard_normal((F, F))
    A = G @ G.T + 0.5 * np.eye(F)
    R = np.ascontiguousarray(np.linalg.cholesky(A).T)
    Bt = rng.standard_normal((m, F))  # rows b_q
    Z = np.ascontiguousarray(np.linalg.solve(R.T, Bt.T).T)  # rows R^-T b_q
    phi, y = rng.standard_normal(F), rng.standard_normal(m)
    V = np.concatenate([phi, y])[None, :].copy()
    kernels.chol_update(R, Z, V, 0, s)
    A2 = s * s * A + np.outer(phi, phi)
    np.testing.assert_allclose(R, np.linalg.cholesky(A2).T, rtol=1e-12, atol=1e-12)
    assert np.all(np.tril(R, -1) == 0.0) and np.all(np.diag(R) > 0.0)
    B2 = s * s * Bt + np.outer(y, phi)
    np.testing.assert_allclose(R.T @ Z.T, B2.T, rtol=1e-12, atol=1e-12)
    W = np.empty_like(Z)
    kernels.solve_weights(R, Z, W)
    np.testing.assert_allclose(W.T, np.linalg.solve(A2, B2.T), rtol=1e-10, atol=1e-12)


def test_forward_solve_is_the_transposed_triangular_solve() -> None:
    rng = np.random.default_rng(6)
    R = np.triu(rng.standard_normal((9, 9))) + 4 * np.eye(9)
    Z = rng.standard_normal((2, 9))
    expected = np.linalg.solve(R.T, Z.T).T
    kernels.forward_solve(R, Z)
    np.testing.assert_allclose(Z, expected, rtol=1e-12, atol=1e-12)
