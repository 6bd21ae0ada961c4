"""Caller-provided storage for the simulation's state arrays.

The env keeps every number of a step in one block (:mod:`crs_gym.envs.a460`) so that its
compiled step takes few arguments; the plant, the drives and the encoders then keep their state
in rows of that block instead of arrays of their own.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def state_array(
    out: NDArray[np.float64] | None, shape: tuple[int, ...], name: str
) -> NDArray[np.float64]:
    """``out`` (zeroed) if it is a writable C-contiguous float64 array of ``shape``, else a new one.

    :raises ValueError: for an ``out`` of another shape, dtype or layout, or read-only.
    """
    if out is None:
        return np.zeros(shape)
    ok = (
        isinstance(out, np.ndarray)
        and out.shape == shape
        and out.dtype == np.float64
        and out.flags.c_contiguous
        and out.flags.writeable
    )
    if not ok:
        raise ValueError(
            f"{name} storage must be a writable C-contiguous float64 array of shape {shape}, "
            f"got {type(out).__name__} {getattr(out, 'shape', '')} {getattr(out, 'dtype', '')}"
        )
    out[...] = 0.0
    return out
