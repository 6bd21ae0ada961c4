"""Compilation of the I-SSGPR kernels' entry points: once per process, one signature each.

:class:`agents.issgpr.ISSGPR` calls :func:`compile_entry_points` when it is made. Each entry
point in :data:`ENTRY_POINTS` is compiled (or loaded from numba's on-disk cache, the kernels
being ``cache=True``) for the one signature the model calls it with, and numba then compiles
nothing else for it: the model passes only C-contiguous float64 arrays.
"""

from __future__ import annotations

import functools
from typing import Any

from numba import types

from agents.issgpr import kernels
from agents.jit import jit_disabled

VEC = types.float64[::1]
MAT = types.float64[:, ::1]

#: The compiled functions the model calls, with the one signature of each.
ENTRY_POINTS: tuple[tuple[Any, tuple[Any, ...]], ...] = (
    (kernels.update_rows, (MAT, MAT, MAT, MAT, MAT, MAT, MAT, VEC)),
    (kernels.solve_weights, (MAT, MAT, MAT)),
    (kernels.predict_rows, (MAT, MAT, MAT, MAT, VEC, types.boolean, MAT, MAT, MAT, VEC)),
    (kernels.features_rows, (MAT, MAT, types.float64, MAT)),
)


@functools.cache
def compile_entry_points() -> None:
    """Compile (or load from the cache) every entry point for its signature and let numba
    compile nothing else for them. Done once per process (two threads arriving together both
    compile, which numba serialises; the second finds the work done). Nothing to do with
    numba's JIT off (``NUMBA_DISABLE_JIT=1``: the kernels run as Python)."""
    if jit_disabled():
        return
    for dispatcher, signature in ENTRY_POINTS:
        dispatcher.compile(signature)
        dispatcher.disable_compile()
