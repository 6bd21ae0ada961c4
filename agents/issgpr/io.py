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

:func:`read` trusts nothing in a file. Members are read by the project's bounded reader
(:class:`agents.npz.NpzArchive`: regular files only, each ``.npy`` header parsed strictly and
its dtype, shape and size checked against what the header ``shape`` implies before anything
is allocated); exactly the members above must be present; every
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
from agents.npz import ArraySpec, NpzArchive, read_ints, read_text, savez_atomic

FORMAT_NAME = "crs-gym-issgpr"
FORMAT_VERSION = 1
#: Largest input and output dimension a model (and so a file) may have.
MAX_DIM = 4096
_MEMBERS = {"format", "version", "params", "shape", "n_data", "omega", "R", "Z"}
#: Largest file (bytes of member data) read: the factor R of MAX_FEATURES features dominates.
MAX_BYTES = 8 * (2 * MAX_FEATURES) ** 2 + 2**24


def write(path: str | os.PathLike[str], arrays: dict[str, np.ndarray], params_json: str) -> None:
    """Write a model file at exactly ``path``, atomically (temporary name, then rename)."""
    payload: dict[str, Any] = {**arrays, "format": np.array(FORMAT_NAME)}
    payload["version"] = np.array(FORMAT_VERSION)
    payload["params"] = np.array(params_json)
    savez_atomic(path, payload)


def read(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], str]:
    """Read and check a model file; returns its arrays (``shape``, ``n_data``, ``omega``,
    ``R``, ``Z``) and the parameter JSON (checked by the model)."""
    with NpzArchive(path, MAX_BYTES) as a:
        names = set(a.names)
        if "format" not in names or read_text(a, "format", 64) != FORMAT_NAME:
            raise ValueError(f"{a.name!r} is not a {FORMAT_NAME} model file")
        version = int(read_ints(a, "version", ()))
        if version != FORMAT_VERSION:
            raise a.error("version", f"is {version}; this library reads version {FORMAT_VERSION}")
        if names != _MEMBERS:
            raise a.error("members", f"are {sorted(names)}; expected exactly {sorted(_MEMBERS)}")
        shape = read_ints(a, "shape", (3,))
        n_in, n_out, d = (int(v) for v in shape)
        if not (1 <= n_in <= MAX_DIM and 1 <= n_out <= MAX_DIM and 1 <= d <= MAX_FEATURES):
            raise a.error(
                "shape", f"{shape.tolist()} is not in [1, {MAX_DIM}]^2 x [1, {MAX_FEATURES}]"
            )
        n_data = read_ints(a, "n_data", ())
        if n_data < 0:
            raise a.error("n_data", f"is negative: {int(n_data)}")
        F = 2 * d
        arrays = {"shape": shape, "n_data": n_data}
        for name, dims in (("omega", (d, n_in)), ("R", (F, F)), ("Z", (n_out, F))):
            v = a.read(name, ArraySpec("float64", dims))
            if not np.all(np.isfinite(v)):
                raise a.error(name, "has a non-finite entry")
            arrays[name] = v
        R = arrays["R"]
        if np.any(np.tril(R, -1) != 0.0):
            raise a.error("R", "is not upper triangular")
        if not np.all(np.diag(R) > 0.0):
            raise a.error("R", "has a diagonal entry that is not positive")
        return arrays, read_text(a, "params", 256 + 32 * n_in)
