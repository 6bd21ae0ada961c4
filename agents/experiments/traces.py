"""The per-step trace a sweep keeps beside a run record (``runs/<name>.npz``), and its reader.

The file holds the arrays of :attr:`agents.experiments.runner.RunResult.trace` for the kept
steps, all of one length ``n``, and the run's key (``__key__``), so that a trace is never
paired with another run's record:

========== ============= =====================================================
member     dtype, shape  meaning
========== ============= =====================================================
``time``   float, (n,)   time since reset (s)
``cycle``  int, (n,)     cycle index (-1 in the lead-in)
``q``      float, (n, 3) true joint angles (rad)
``q_d``    float, (n, 3) desired joint angles (rad)
``x``      float, (n, 3) tool position (m)
``x_d``    float, (n, 3) desired tool position (m)
``volts``  float, (n, 3) applied voltages (V)
``__key__`` text, ()     the run key of the record it belongs to
========== ============= =====================================================

:func:`read_trace` reads it through the bounded reader :func:`agents.npz.read_npz`.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.npz import ArraySpec, read_npz

#: Most bytes a trace file may hold: 2**30, about 7.9 million kept 1 ms steps (over two hours
#: of simulated time at every step), far beyond the sweeps' traces.
MAX_TRACE_BYTES = 2**30
KEY_MEMBER = "__key__"
TRACE_MEMBERS: dict[str, ArraySpec] = {
    "time": ArraySpec("float64", (None,)),
    "cycle": ArraySpec("int", (None,)),
    **{k: ArraySpec("float64", (None, 3)) for k in ("q", "q_d", "x", "x_d", "volts")},
    KEY_MEMBER: ArraySpec("text", (), max_bytes=4 * 256),
}


def read_trace(path: str | os.PathLike[str], key: str) -> dict[str, NDArray[Any]]:
    """The trace of the run whose key is ``key``, from its file.

    :param path: the trace file.
    :param key: the run key the trace must carry.
    :raises ValueError: naming the file, for a file that is not such a trace (members, dtypes,
        shapes, unequal lengths, NaN or inf values) or that belongs to another run.
    :raises FileNotFoundError: when it does not exist.
    """
    name = os.fspath(path)
    arrays = read_npz(path, TRACE_MEMBERS, MAX_TRACE_BYTES)
    if str(arrays.pop(KEY_MEMBER)) != key:
        raise ValueError(f"trace {name!r} belongs to another run")
    lengths = {k: len(v) for k, v in arrays.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"trace {name!r} has members of unequal lengths: {lengths}")
    bad = sorted(k for k, v in arrays.items() if not np.all(np.isfinite(v)))
    if bad:
        raise ValueError(f"trace {name!r} holds NaN or inf values in {bad}")
    return arrays
