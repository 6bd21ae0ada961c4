"""Saved-model file format (``.npz``, no pickled objects).

A file holds these arrays:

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

Files are read with ``allow_pickle=False``; an unknown format or version is rejected.
"""

from __future__ import annotations

import json
import os

import numpy as np

from agents.lwpr.layout import FIELDS

FORMAT_NAME = "crs-gym-lwpr"
FORMAT_VERSION = 1


def write(path: str | os.PathLike[str], arrays: dict[str, np.ndarray], params_json: str) -> None:
    """Write a model file at exactly ``path``."""
    payload = dict(arrays)
    payload["format"] = np.array(FORMAT_NAME)
    payload["version"] = np.array(FORMAT_VERSION)
    payload["params"] = np.array(params_json)
    payload["layout"] = np.array(json.dumps([list(f) for f in FIELDS]))
    with open(path, "wb") as fh:
        np.savez(fh, **payload)


def read(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], str]:
    """Read a model file; returns its arrays and the parameter JSON.

    Raises ``ValueError`` if the file is not an LWPR model of a known version and layout.
    """
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    if "format" not in arrays or str(arrays["format"]) != FORMAT_NAME:
        raise ValueError(f"{os.fspath(path)!r} is not a {FORMAT_NAME} model file")
    version = int(arrays["version"])
    if version != FORMAT_VERSION:
        raise ValueError(
            f"{os.fspath(path)!r} has format version {version}; this library "
            f"reads version {FORMAT_VERSION} only"
        )
    if json.loads(str(arrays["layout"])) != [list(f) for f in FIELDS]:
        raise ValueError(f"{os.fspath(path)!r} has an unknown receptive-field layout")
    return arrays, str(arrays["params"])
