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

:func:`read` trusts nothing in a file: members are read with ``allow_pickle=False``; a member
whose size in the zip directory exceeds what the header members (``shape``, ``counts``)
imply is refused before it is decompressed, and reading stops at that size whatever the
directory claims; every dtype, shape, count and index is checked against the model's
dimensions and every number for finiteness (:mod:`agents.lwpr.validate`). Whatever is wrong
is reported as one ``ValueError`` naming the file and the member. :func:`write` writes to a
temporary name in the destination folder and renames it into place.
"""

from __future__ import annotations

import io as _io
import json
import os
import tempfile
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from agents.lwpr.layout import FIELDS

FORMAT_NAME = "crs-gym-lwpr"
FORMAT_VERSION = 1

#: Largest input and output dimension a file may declare.
MAX_DIM = 4096
#: Bytes allowed for the ``.npy`` header of a member on top of its data.
_NPY_HEADER = 4096
#: Members checked before the dimensions are known.
_SMALL = ("format", "version", "shape", "layout")


def write(path: str | os.PathLike[str], arrays: dict[str, np.ndarray], params_json: str) -> None:
    """Write a model file at exactly ``path``, atomically (temporary name, then rename)."""
    payload: dict[str, Any] = dict(arrays)
    payload["format"] = np.array(FORMAT_NAME)
    payload["version"] = np.array(FORMAT_VERSION)
    payload["params"] = np.array(params_json)
    payload["layout"] = np.array(json.dumps([list(f) for f in FIELDS]))
    savez_atomic(path, payload)


def savez_atomic(path: str | os.PathLike[str], payload: dict[str, Any]) -> None:
    """``np.savez_compressed`` of ``payload`` at exactly ``path``, atomically: written to a
    temporary name in the same folder, flushed to disk, then renamed into place."""
    dest = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(fh, **payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, dest)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class _Archive:
    """Bounded access to the members of one zip archive."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.name = os.fspath(path)
        try:
            self._zip = zipfile.ZipFile(path)
            self._info = {i.filename: i for i in self._zip.infolist()}
        except (
            zipfile.BadZipFile,
            zipfile.LargeZipFile,
            OSError,
            ValueError,
            EOFError,
            NotImplementedError,
        ) as err:
            raise ValueError(f"{self.name!r} is not a readable model file ({err})") from None

    def close(self) -> None:
        self._zip.close()

    def error(self, member: str, what: str) -> ValueError:
        return ValueError(f"{self.name!r}: {member!r} {what}")

    def members(self) -> set[str]:
        return {n.removesuffix(".npy") for n in self._info}

    def array(self, member: str, max_data: int) -> np.ndarray:
        """Member ``member`` as an array, refused if it holds more than ``max_data`` bytes of
        data (checked on the zip directory before decompressing, and while reading)."""
        info = self._info.get(member + ".npy")
        if info is None:
            raise self.error(member, "is missing")
        limit = max_data + _NPY_HEADER
        if info.file_size > limit:
            raise self.error(
                member, f"holds {info.file_size} bytes, more than the {limit} its header implies"
            )
        try:
            with self._zip.open(info) as fh:
                raw = fh.read(limit + 1)
            if len(raw) > limit:
                raise self.error(member, f"holds more than the {limit} bytes its header implies")
            return np.load(_io.BytesIO(raw), allow_pickle=False)
        except ValueError as err:
            if str(err).startswith(repr(self.name)):
                raise
            raise self.error(member, f"is not a valid array ({err})") from None
        except (
            zipfile.BadZipFile,
            zlib.error,
            OSError,
            EOFError,
            NotImplementedError,
            RuntimeError,
        ) as err:
            raise self.error(member, f"cannot be read ({type(err).__name__}: {err})") from None


def _text(a: _Archive, member: str, max_chars: int) -> str:
    v = a.array(member, 4 * max_chars)
    if v.shape != () or v.dtype.kind != "U":
        raise a.error(member, f"must be a text scalar, found {v.dtype} of shape {v.shape}")
    return str(v)


def _ints(a: _Archive, member: str, shape: tuple[int, ...]) -> np.ndarray:
    v = a.array(member, 8 * max(1, int(np.prod(shape))))
    if v.dtype.kind not in "iu" or v.shape != shape:
        raise a.error(member, f"must be integers of shape {shape}, found {v.dtype} {v.shape}")
    return v.astype(np.int64)


def read(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], str]:
    """Read and check a model file; returns its arrays and the parameter JSON.

    Checks the container, the format, version and layout, and the dtypes and shapes of all
    members against ``shape`` and ``counts``; the contents of the RF rows are checked by
    :func:`agents.lwpr.validate.check_state`. Raises one ``ValueError`` naming the file and
    the member for anything unexpected.
    """
    from agents.lwpr.layout import offsets

    a = _Archive(path)
    try:
        names = a.members()
        if "format" not in names or _text(a, "format", 64) != FORMAT_NAME:
            raise ValueError(f"{a.name!r} is not a {FORMAT_NAME} model file")
        version = _ints(a, "version", ())
        if int(version) != FORMAT_VERSION:
            raise a.error(
                "version", f"is {int(version)}; this library reads version {FORMAT_VERSION} only"
            )
        if _text(a, "layout", 4096) != json.dumps([list(f) for f in FIELDS]):
            raise a.error("layout", "is an unknown receptive-field layout")
        n_in, n_out = (int(v) for v in _ints(a, "shape", (2,)))
        if not (1 <= n_in <= MAX_DIM and 1 <= n_out <= MAX_DIM):
            raise a.error("shape", f"[{n_in}, {n_out}] is not in [1, {MAX_DIM}]^2")
        expected = {*_SMALL, "params", "counts", "stats", *(f"rf_{d}" for d in range(n_out))}
        if names != expected:
            raise a.error("members", f"are {sorted(names)}; expected exactly {sorted(expected)}")
        params = _text(a, "params", 64 * (64 + 2 * n_in * n_in))
        counts = _ints(a, "counts", (2, n_out))
        if np.any(counts < 0):
            raise a.error("counts", f"has a negative entry: {counts.tolist()}")
        stride = int(offsets(n_in, False)[-1])
        arrays: dict[str, np.ndarray] = {"shape": np.array([n_in, n_out]), "counts": counts}
        stats = a.array("stats", 8 * (1 + 2 * n_in))
        if stats.dtype != np.float64 or stats.shape != (1 + 2 * n_in,):
            raise a.error("stats", f"must be float64 of shape ({1 + 2 * n_in},)")
        arrays["stats"] = stats
        for d in range(n_out):
            k = int(counts[0, d])
            rows = a.array(f"rf_{d}", 8 * k * stride)
            if rows.dtype != np.float64 or rows.ndim != 2 or rows.shape[0] != k:
                raise a.error(
                    f"rf_{d}", f"must be float64 of shape ({k}, stride), found "
                    f"{rows.dtype} {rows.shape}"
                )  # fmt: skip
            arrays[f"rf_{d}"] = rows
        return arrays, params
    finally:
        a.close()
