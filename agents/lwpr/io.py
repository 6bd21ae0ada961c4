"""Saved-model file format (``.npz``, no pickled objects) and its safe reader.

A file is a zip archive of ``.npy`` members:

============== ================================================================
``format``      the string ``"crs-gym-lwpr"``
``version``     integer format version (:data:`FORMAT_VERSION`)
``params``      JSON text of :class:`agents.lwpr.LWPRParams` (prior functions are not saved)
``shape``       ``[n_in, n_out]``
``layout``      JSON list of ``[field name, size code]`` of a packed RF row
                (:data:`agents.lwpr.layout.FIELDS`; 0 scalar, 1 n_in, 2 n_in*n_in,
                3 n_in (``diag_only``) or n_in*n_in)
``counts``      ``(2, n_out)`` number of RFs and of pruned RFs per output
``stats``       number of updates, mean and variance of the raw inputs
``rf_<d>``      ``(K_d, stride)`` packed RF rows of output ``d``
============== ================================================================

:func:`read` trusts nothing in a file: members are read by the bounded reader
:class:`agents.npz.NpzArchive` (regular files only, no pickle, each ``.npy`` header parsed
strictly and its dtype and shape checked against what the header members ``shape`` and
``counts`` imply before anything is allocated or decompressed, reading stopped at that size
whatever the zip directory claims); every count and index is checked against the model's
dimensions and every number for finiteness (:mod:`agents.lwpr.validate`). Whatever is wrong
is reported as one ``ValueError`` naming the file and the member. :func:`write` writes to a
temporary name in the destination folder (mode 0644 less the umask, as ``open`` gives) and
renames it into place.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from agents.lwpr.layout import FIELDS, offsets
from agents.npz import ArraySpec, NpzArchive, read_ints, read_text, savez_atomic

FORMAT_NAME = "crs-gym-lwpr"
FORMAT_VERSION = 1

#: Largest input and output dimension a file may declare.
MAX_DIM = 4096
#: Members checked before the dimensions are known.
_SMALL = ("format", "version", "shape", "layout")
#: Most bytes a model file may hold: MAX_DIM outputs of 10**5 RFs of a 64-input row are far
#: beyond any model this library learns in memory.
MAX_BYTES = 2**33


def write(path: str | os.PathLike[str], arrays: dict[str, np.ndarray], params_json: str) -> None:
    """Write a model file at exactly ``path``, atomically (temporary name, then rename)."""
    payload: dict[str, Any] = dict(arrays)
    payload["format"] = np.array(FORMAT_NAME)
    payload["version"] = np.array(FORMAT_VERSION)
    payload["params"] = np.array(params_json)
    payload["layout"] = np.array(json.dumps([list(f) for f in FIELDS]))
    savez_atomic(path, payload)


def read(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], str]:
    """Read and check a model file; returns its arrays and the parameter JSON.

    Checks the container, the format, version and layout, and the dtypes and shapes of all
    members against ``shape`` and ``counts``; the contents of the RF rows are checked by
    :func:`agents.lwpr.validate.check_state`. Raises one ``ValueError`` naming the file and
    the member for anything unexpected.
    """
    with NpzArchive(path, MAX_BYTES) as a:
        names = a.names
        if "format" not in names or read_text(a, "format", 64) != FORMAT_NAME:
            raise ValueError(f"{a.name!r} is not a {FORMAT_NAME} model file")
        version = read_ints(a, "version", ())
        if int(version) != FORMAT_VERSION:
            raise a.error(
                "version", f"is {int(version)}; this library reads version {FORMAT_VERSION} only"
            )
        if read_text(a, "layout", 4096) != json.dumps([list(f) for f in FIELDS]):
            raise a.error("layout", "is an unknown receptive-field layout")
        n_in, n_out = (int(v) for v in read_ints(a, "shape", (2,)))
        if not (1 <= n_in <= MAX_DIM and 1 <= n_out <= MAX_DIM):
            raise a.error("shape", f"[{n_in}, {n_out}] is not in [1, {MAX_DIM}]^2")
        expected = {*_SMALL, "params", "counts", "stats", *(f"rf_{d}" for d in range(n_out))}
        a.require(frozenset(expected))
        params = read_text(a, "params", 64 * (64 + 2 * n_in * n_in))
        counts = read_ints(a, "counts", (2, n_out))
        if np.any(counts < 0):
            raise a.error("counts", f"has a negative entry: {counts.tolist()}")
        stride = int(offsets(n_in, False)[-1])
        arrays: dict[str, np.ndarray] = {"shape": np.array([n_in, n_out]), "counts": counts}
        arrays["stats"] = a.read("stats", ArraySpec("float64", (1 + 2 * n_in,)))
        for d in range(n_out):
            k = int(counts[0, d])
            spec = ArraySpec("float64", (k, None), max_bytes=8 * k * stride)
            arrays[f"rf_{d}"] = a.read(f"rf_{d}", spec)
        return arrays, params
