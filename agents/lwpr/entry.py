"""Compilation of the kernels' entry points: once per process, for the argument types the
model passes, without LLVM's loop vectoriser.

:class:`agents.lwpr.LWPR` calls :func:`compile_entry_points` when it is made. Each entry point
in :data:`ENTRY_POINTS` is then compiled (or loaded from numba's cache) for its one signature,
and numba compiles nothing else for it: other argument types raise ``TypeError`` at dispatch,
which the model avoids by converting its arguments (and, for the per-call ``update`` and
``predict``, answers by converting them), instead of each new argument type costing a
compilation.

Why without the loop vectoriser. The kernels' loops run over the input dimension (a few to a
few tens) and most are sums in a fixed order, which LLVM may not vectorise without
reassociating them. What it can vectorise gains little at these lengths, while each vectorised
loop adds checks of the trip count and of pointer overlap on every entry and bloats the code
around it. Measured side by side with the reference C library (``crs-gym benchmark lwpr
--reference``) on the kernels before their branch-free meta-learning sums
(:func:`agents.lwpr.metric._pair_sums`), batch updates, project / C: 2-D cross 1.04 -> 1.13,
9 -> 3 models 2.74 -> 2.83 and 6.20 -> 6.49, 20-D cross 1.14 -> 1.10 and 2.58 -> 2.47. The
results are the same bit for bit: the vectoriser keeps the order of the floating-point
operations.

The switch is numba's own setting of the ``NUMBA_LOOP_VECTORIZE`` environment variable,
``numba.config.LOOP_VECTORIZE``, which numba reads whenever it optimises a module: it is turned
off while the entry points compile and restored afterwards, under a lock. Code compiled at the
same moment by another thread would be compiled without the vectoriser too (its results
unchanged, only its speed).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from numba import config, types

from agents.jit import jit_disabled
from agents.lwpr import kernels, prior_kernel
from agents.lwpr import predict_kernels as pk

VEC = types.float64[::1]
MAT = types.float64[:, ::1]
CUBE = types.float64[:, :, ::1]

#: The compiled functions the model calls, with the one signature of each.
ENTRY_POINTS: tuple[tuple[Any, tuple[Any, ...]], ...] = (
    (kernels.update, (VEC, VEC, VEC, VEC)),
    (kernels.update_many, (VEC, MAT, MAT, MAT, types.int64)),
    (kernels.first_refused, (VEC, MAT, types.boolean)),
    (pk.predict, (VEC, VEC, MAT)),
    (pk.predict_many, (VEC, MAT, types.boolean, CUBE)),
    (pk.max_weights, (VEC, VEC, VEC)),
    (prior_kernel.init_prior_rf, (VEC, types.int64, VEC, types.float64, VEC, types.float64)),
)

_LOCK = threading.RLock()  # re-entrant: a model made inside scalar_loops() compiles too
_DONE: list[bool] = []


@contextmanager
def scalar_loops() -> Iterator[None]:
    """Numba's loop vectoriser off inside the block (restored on leaving it)."""
    with _LOCK:
        # numba.config makes its options module attributes at import time, out of mypy's sight
        before = config.LOOP_VECTORIZE  # type: ignore[attr-defined]
        config.LOOP_VECTORIZE = 0  # type: ignore[attr-defined]
        try:
            yield
        finally:
            config.LOOP_VECTORIZE = before  # type: ignore[attr-defined]


def compile_entry_points() -> None:
    """Compile (or load from the cache) every entry point for its signature, without the loop
    vectoriser, and let numba compile nothing else for them. Done once per process; nothing
    to do with numba's JIT off (``NUMBA_DISABLE_JIT=1``: the kernels run as Python)."""
    if _DONE or jit_disabled():
        return
    with scalar_loops():
        if _DONE:  # another thread got here first
            return
        for dispatcher, signature in ENTRY_POINTS:
            dispatcher.compile(signature)
            dispatcher.disable_compile()
        _DONE.append(True)
