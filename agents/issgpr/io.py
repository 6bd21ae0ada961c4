"""Saved-model file format of I-SSGPR (``.npz``, no pickled objects) and its safe reader.

A file is a zip archive of ``.npy`` members:

=========== ===================================================================
``format``   the string ``"crs-gym-issgpr"``
``version``  integer format version (:data:`FORMAT_VERSION`)
``params``   JSON text of :class:`agents.issgpr.params.ISSGPRParams` (no mean function)
``shape``    ``[n_in, n_out, n_features]``
``n_data``   number of updates
``omega``    ``(n_features, n_in)`` float64 frequencies (stored, not re-drawn: numpy does
             not promise the same normal draws from a seed across versions)
``R``        ``(2 n_features, 2 n_features)`` float64 upper-triangular factor of ``A``
``Z``        ``(n_out, 2 n_features)`` float64 half-solved statistics, rows
             ``z_q = R^-T Phi^T y_q`` (:mod:`agents.issgpr.kernels`)
=========== ===================================================================

:func:`read` trusts nothing in a file. Members are read by the bounded reader of the LWPR
files (:class:`agents.lwpr.io._Archive`: ``allow_pickle=False``; a member larger than the
header ``shape`` implies is refused before it is decompressed, and reading stops at that
size whatever the zip directory claims); exactly the members above must be present; every
dtype and shape is checked against ``shape``, every number for finiteness, ``R`` for being
upper triangular with a positive diagonal. Whatever is wrong is one ``ValueError`` naming the
file and the member. :func:`write` writes to a temporary name in the destination folder and
renames it into place.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from agents.issgpr.params import MAX_FEATURES

# The bounded member reader and the atomic writer are generic; they live with the LWPR files
# for now.
from agents.lwpr.io import _Archive, _ints, _text, savez_atomic

FORMAT_NAME = "crs-gym-issgpr"
FORMAT_VERSION = 1
#: Largest input and output dimension a model (and so a file) may have.
MAX_DIM = 4096
_MEMBERS = {"format", "version", "params", "shape", "n_data", "omega", "R", "Z"}


def write(path: str | os.PathLike[str], arrays: dict[str, np.ndarray], params_json: str) -> None:
    """Write a model file at exactly ``path``, atomically (temporary name, then rename)."""
    payload: dict[str, Any] = {**arrays, "format": np.array(FORMAT_NAME)}
    payload["version"] = np.array(FORMAT_VERSION)
    payload["params"] = np.array(params_json)
    savez_atomic(path, payload)


def read(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], str]:
    """Read and check a model file; returns its arrays (``shape``, ``n_data``, ``omega``,
    ``R``, ``Z``) and the parameter JSON (checked by the model)."""
    a = _Archive(path)
    try:
        names = a.members()
        if "format" not in names or _text(a, "format", 64) != FORMAT_NAME:
            raise ValueError(f"{a.name!r} is not a {FORMAT_NAME} model file")
        version = int(_ints(a, "version", ()))
        if version != FORMAT_VERSION:
            raise a.error("version", f"is {version}; this library reads version {FORMAT_VERSION}")
        if names != _MEMBERS:
            raise a.error("members", f"are {sorted(names)}; expected exactly {sorted(_MEMBERS)}")
        shape = _ints(a, "shape", (3,))
        n_in, n_out, d = (int(v) for v in shape)
        if not (1 <= n_in <= MAX_DIM and 1 <= n_out <= MAX_DIM and 1 <= d <= MAX_FEATURES):
            raise a.error(
                "shape", f"{shape.tolist()} is not in [1, {MAX_DIM}]^2 x [1, {MAX_FEATURES}]"
            )
        n_data = _ints(a, "n_data", ())
        if n_data < 0:
            raise a.error("n_data", f"is negative: {int(n_data)}")
        F = 2 * d
        arrays = {"shape": shape, "n_data": n_data}
        for name, dims in (("omega", (d, n_in)), ("R", (F, F)), ("Z", (n_out, F))):
            v = a.array(name, 8 * dims[0] * dims[1])
            if v.dtype != np.float64 or v.shape != dims:
                raise a.error(name, f"must be float64 of shape {dims}, found {v.dtype} {v.shape}")
            if not np.all(np.isfinite(v)):
                raise a.error(name, "has a non-finite entry")
            arrays[name] = v
        R = arrays["R"]
        if np.any(np.tril(R, -1) != 0.0):
            raise a.error("R", "is not upper triangular")
        if not np.all(np.diag(R) > 0.0):
            raise a.error("R", "has a diagonal entry that is not positive")
        return arrays, _text(a, "params", 256 + 32 * n_in)
    finally:
        a.close()
