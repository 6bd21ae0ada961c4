"""Writing files so that nothing is lost: temporary name first, then an atomic rename.

Every file the project writes (run records, tables, figures, models, policies) goes through
:func:`atomic_path` or one of its wrappers: the content is written to a temporary file in the
destination's folder and renamed into place with :func:`os.replace`, which is atomic on POSIX
and Windows. An interrupted write leaves the old file (or none), never half a file. Folders
(a trained policy) are staged the same way by :func:`staged_dir`. :func:`check_output_path`
is called before any work, so a bad path fails at once instead of after a long run.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "check_output_path",
    "staged_dir",
]


def check_output_path(path: str | os.PathLike[str], *, directory: bool = False) -> Path:
    """Check, before any work, that ``path`` can be written; return it as a :class:`Path`.

    Missing parent folders are created, a file is made and removed in the parent to prove it is
    writable, and ``path`` itself must not be a folder when a file is meant, nor a file when a
    folder is meant.

    :param path: the output file (or folder, with ``directory=True``).
    :param directory: whether ``path`` names a folder.
    :raises ValueError: naming the path and what is wrong with it.
    """
    p = Path(path)
    if p.exists():
        if directory and not p.is_dir():
            raise ValueError(f"output folder {str(p)!r} exists and is not a folder")
        if not directory and p.is_dir():
            raise ValueError(f"output file {str(p)!r} is a folder; expected a file path")
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        # the only sure test of writability: make (and remove) a file where the output goes
        with tempfile.NamedTemporaryFile(dir=parent, prefix=f".{p.name}.", suffix=".probe"):
            pass
    except OSError as err:
        raise ValueError(f"cannot write {str(p)!r}: {err.strerror or err}") from err
    return p


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    The temporary file keeps ``path``'s suffix, so writers that look at it (``np.savez``,
    ``savefig``) pick the right format. On an exception the temporary file is removed and
    ``path`` is left as it was.
    """
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(
        dir=dest.parent, prefix=f".{dest.name}.", suffix=f".tmp{dest.suffix}"
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.replace(tmp, dest)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike[str], obj: Any, *, indent: int | None = 2) -> None:
    """Write ``obj`` as JSON to ``path`` atomically (objects JSON does not know via ``str``)."""
    atomic_write_text(path, json.dumps(obj, indent=indent, default=str) + "\n")


@contextlib.contextmanager
def staged_dir(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield an empty temporary folder beside ``path``; on success it replaces ``path``.

    The old folder is moved aside, the new one renamed into place, then the old one deleted,
    so at every instant ``path`` is either the complete old folder or the complete new one.
    On an exception the temporary folder is removed and ``path`` is untouched.
    """
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".tmp"))
    try:
        yield tmp
        if dest.exists():
            old = Path(tempfile.mkdtemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".old"))
            os.replace(dest, old / dest.name)
            os.replace(tmp, dest)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, dest)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
