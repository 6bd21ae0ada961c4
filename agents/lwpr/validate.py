"""Checks of a model's state read from a file, before the compiled kernels see it.

The kernels index the packed RF rows (:mod:`agents.lwpr.layout`) by the number of PLS
projections ``n_reg`` and assume finite numbers: a row with ``n_reg`` outside ``[1, n_in]``
would make them read and write outside the row. :func:`check_state` refuses such state with
a ``ValueError`` naming the file and the field.
"""

from __future__ import annotations

import numpy as np

from agents.lwpr.layout import FIELD_INDEX, offsets

#: Largest magnitude of any number of a loaded state (far beyond what learning produces from
#: inputs within :data:`agents.lwpr.kernels.INPUT_LIMIT`, far below float overflow).
STATE_LIMIT = 1e150


def check_state(
    name: str, n_in: int, diag: bool, stats: np.ndarray, rows: list[np.ndarray]
) -> None:
    """Raise ``ValueError`` if the statistics or the RF rows of a model cannot be valid.

    :param name: the file name, for the message
    :param n_in: input dimension
    :param diag: whether the model keeps only the diagonals of the metric matrices
    :param stats: number of updates, mean and variance of the raw inputs
    :param rows: the ``(K_d, stride)`` packed RF rows of every output
    """
    if not np.all(np.abs(stats) <= STATE_LIMIT):
        raise ValueError(f"{name!r}: 'stats' has an entry that is not finite or beyond 1e150")
    if stats[0] < 0 or stats[0] != np.floor(stats[0]) or np.any(stats[1 + n_in :] < 0):
        raise ValueError(f"{name!r}: 'stats' has a negative count or variance")
    off = offsets(n_in, diag)
    stride = int(off[-1])
    for d, r in enumerate(rows):
        member = f"rf_{d}"
        if r.shape[1] != stride:
            raise ValueError(
                f"{name!r}: {member!r} has rows of {r.shape[1]} numbers, expected {stride}"
            )
        bad = ~(np.abs(r) <= STATE_LIMIT)
        if bad.any():
            k, j = (int(v) for v in np.argwhere(bad)[0])
            field = _field_at(off, j)
            raise ValueError(
                f"{name!r}: {member!r} RF {k} field {field!r} is {float(r[k, j])!r} "
                "(not finite or beyond 1e150)"
            )
        n_reg = r[:, off[FIELD_INDEX["n_reg"]]]
        ok = (n_reg >= 1) & (n_reg <= n_in) & (n_reg == np.floor(n_reg))
        if not ok.all():
            k = int(np.flatnonzero(~ok)[0])
            raise ValueError(
                f"{name!r}: {member!r} RF {k} field 'n_reg' is {float(n_reg[k])!r}, expected an "
                f"integer in [1, {n_in}]"
            )
        trust = r[:, off[FIELD_INDEX["trustworthy"]]]
        if not np.all((trust == 0.0) | (trust == 1.0)):
            raise ValueError(f"{name!r}: {member!r} field 'trustworthy' is not 0 or 1")
        for field in ("SSs2", "sum_w", "n_data", "lambda", "w"):
            i = FIELD_INDEX[field]
            if np.any(r[:, off[i] : off[i + 1]] < 0):
                raise ValueError(f"{name!r}: {member!r} field {field!r} has a negative entry")
        i = FIELD_INDEX["lambda"]
        if np.any(r[:, off[i] : off[i + 1]] > 1):
            raise ValueError(f"{name!r}: {member!r} field 'lambda' has an entry above 1")


def _field_at(off: np.ndarray, j: int) -> str:
    """Name of the field holding position ``j`` of a packed row."""
    i = int(np.searchsorted(off, j, side="right")) - 1
    return next(n for n, k in FIELD_INDEX.items() if k == i)
