"""Whether numba compiles: with ``NUMBA_DISABLE_JIT=1`` in the environment (a debugger's switch,
and the mutation runs') every ``@njit`` function is plain Python, so nothing is to be compiled
ahead of time. LWPR's kernels use numba intrinsics and need the JIT."""

from __future__ import annotations

from numba import config


def jit_disabled() -> bool:
    """True when numba's JIT is off (``NUMBA_DISABLE_JIT``, read by numba at import)."""
    return bool(config.DISABLE_JIT)  # type: ignore[attr-defined]  # set from the environment
