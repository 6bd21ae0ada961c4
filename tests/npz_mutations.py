"""Structure-aware mutations of an ``.npz`` file, for the fuzz tests of every ``.npz`` format.

Each mutation rebuilds the archive with one member changed where a careless writer or an
attacker would change it: the ``.npy`` header's shape, dtype, Fortran flag or text, its
length field, the data (truncated or extended), the member's size in the zip directory, and
extra, missing or repeated members. :func:`fuzz` loads them and checks the outcomes.
"""

from __future__ import annotations

import io
import struct
import warnings
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

_MAGIC = b"\x93NUMPY"
_SHAPES = ["(2**40,)", "(10**18, 10**18)", "()", "(0,)", "(1, 1, 1)", "(9" + "9" * 20 + ",)",
           "(3,)", "(-1,)", "(1.5,)", "('a',)", "(" * 500 + ")" * 500, "[1, 2]",
           "(1 2)"]  # fmt: skip
_DESCRS = ["'<f4'", "'>f8'", "'|O'", "'<U10'", "'<i8'", "'|V8'", "'<c16'", "'|b1'", "'<U0'",
           "'<f8xyz'", "[('a', '<f8')]", "'" + "x" * 100 + "'", "1",
           "'<U99999999999999'"]  # fmt: skip
_ORDERS = ["True", "False", "'maybe'", "0"]
_TEXTS = ["", "{", "}", "{'descr': '<f8'}", "__import__('os').system('true')", "{" * 2000,
          "{'descr': '<f8', 'fortran_order': False, 'shape': (1,), 'shape': (2,), }",
          "{'descr': '<f8', 'fortran_order': False, 'shape': (1,), 'extra': 1}", "\x00" * 50,
          "{'descr': '<f8' 'fortran_order': False 'shape': (1,)}"]  # fmt: skip


def _split(npy: bytes) -> tuple[dict[str, str], bytes, int]:
    """(header fields as text, data, format major) of a ``.npy`` written by numpy."""
    major = npy[6]
    width = 2 if major == 1 else 4
    (n,) = struct.unpack("<H" if width == 2 else "<I", npy[8 : 8 + width])
    header = npy[8 + width : 8 + width + n].decode("latin1")
    fields = {}
    for key in ("descr", "fortran_order", "shape"):
        start = header.index(f"'{key}':") + len(key) + 3
        end = header.index("'", start + 2) + 1 if key == "descr" else None
        if key == "fortran_order":
            end = header.index(",", start)
        elif key == "shape":
            end = header.index(")", start) + 1
        fields[key] = header[start:end].strip()
    return fields, npy[8 + width + n :], major


def _npy(header: str, data: bytes, major: int = 1, length: int | None = None) -> bytes:
    raw = header.encode("latin1", "replace")
    width = 2 if major == 1 else 4
    n = len(raw) if length is None else length
    return _MAGIC + bytes([major, 0]) + struct.pack("<H" if width == 2 else "<I", n) + raw + data


def _header(fields: dict[str, str]) -> str:
    return "{" + ", ".join(f"'{k}': {v}" for k, v in fields.items()) + ", }\n"


def _zip(members: list[tuple[str, bytes]], sizes: dict[str, int] | None = None) -> bytes:
    """A stored zip of ``members``; ``sizes`` overrides sizes in the central directory."""
    buf = io.BytesIO()
    with warnings.catch_warnings(), zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        warnings.simplefilter("ignore")  # "Duplicate name": a repeated member is a mutation
        for name, data in members:
            zf.writestr(name, data)
        if sizes:
            for info in zf.infolist():
                if info.filename in sizes:
                    info.file_size = sizes[info.filename]
    return buf.getvalue()


def mutations(path: Path, rng: np.random.Generator, n: int) -> list[tuple[str, bytes]]:
    """``n`` (label, file bytes) mutations of the valid ``.npz`` at ``path``."""
    with zipfile.ZipFile(path) as zf:
        members = [(i.filename, zf.read(i)) for i in zf.infolist()]
    out: list[tuple[str, bytes]] = []
    while len(out) < n:
        k = int(rng.integers(len(members)))
        name, npy = members[k]
        fields, data, major = _split(npy)
        kind = int(rng.integers(10))
        new: bytes | None = None
        sizes = None
        listed = list(members)
        if kind == 0:
            label, value = "shape", _SHAPES[int(rng.integers(len(_SHAPES)))]
            new = _npy(_header({**fields, "shape": value}), data, major)
        elif kind == 1:
            label, value = "descr", _DESCRS[int(rng.integers(len(_DESCRS)))]
            new = _npy(_header({**fields, "descr": value}), data, major)
        elif kind == 2:
            label, value = "fortran_order", _ORDERS[int(rng.integers(len(_ORDERS)))]
            new = _npy(_header({**fields, "fortran_order": value}), data, major)
        elif kind == 3:
            label, value = "header text", _TEXTS[int(rng.integers(len(_TEXTS)))]
            new = _npy(value, data, major)
        elif kind == 4:
            length = int(rng.choice([0, 1, 65535, len(npy), int(rng.integers(0, 200))]))
            label, value = "header length", str(length)
            new = _npy(_header(fields), data, major, length)
        elif kind == 5:
            cut = int(rng.integers(0, max(1, len(data))))
            label, value = "data truncated", str(cut)
            new = _npy(_header(fields), data[:cut], major)
        elif kind == 6:
            extra = int(rng.integers(1, 64))
            label, value = "data extended", str(extra)
            new = _npy(_header(fields), data + bytes(extra), major)
        elif kind == 7:
            size = int(rng.choice([0, len(npy) - 1, len(npy) + 1, 2**31, 2**40]))
            label, value = "directory size", str(size)
            sizes = {name: size}
        elif kind == 8:
            label, value = "member missing", ""
            listed = [m for m in members if m[0] != name]
        else:
            extra_name = str(rng.choice([name, "extra.npy", "notes.txt", "../x.npy"]))
            label, value = "member added", extra_name
            listed = [*members, (extra_name, npy)]
        if new is not None:
            listed[k] = (name, new)
        try:
            blob = _zip(listed, sizes)
        except (ValueError, struct.error, OverflowError):  # a size zipfile cannot write
            continue
        out.append((f"{name} {label} {value[:40]!r}", blob))
    return out


def fuzz(
    good: Path, tmp_path: Path, load: Callable[[Path], dict[str, np.ndarray]], n: int = 320
) -> dict[str, int]:
    """Load ``n`` structure-aware mutations of ``good``. Each must be refused with a ValueError
    naming the file, or, if it loads, be a valid file: numpy reads the same arrays from it."""
    counts = {"refused": 0, "loaded": 0}
    others = []
    for i, (label, blob) in enumerate(mutations(good, np.random.default_rng(7), n)):
        path = tmp_path / f"m{i}.npz"
        path.write_bytes(blob)
        try:
            arrays = load(path)
        except ValueError as err:
            assert path.name in str(err), (label, err)
            counts["refused"] += 1
            continue
        except Exception as err:  # the outcome under test
            others.append((label, type(err).__name__, str(err)[:120]))
            continue
        with np.load(path, allow_pickle=False) as f:  # within the budget: it was read above
            for name, value in arrays.items():
                np.testing.assert_array_equal(value, f[name], err_msg=label)
        counts["loaded"] += 1
    assert others == []
    return counts
