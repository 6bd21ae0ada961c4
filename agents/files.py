"""Writing files so that nothing is lost: temporary name first, then an atomic rename.

Every file the project writes (run records, tables, figures, models, policies) goes through
:func:`atomic_path` or one of its wrappers: the content is written to a temporary file in the
destination's folder and renamed into place with :func:`os.replace`, which is atomic on POSIX
and Windows. An interrupted write leaves the old file (or none), never half a file. Folders
(a trained policy) are staged the same way by :func:`staged_dir`, which also removes what an
earlier, killed staging into the same destination left. :func:`check_output_path` is called
before any work, so a bad path fails at once instead of after a long run.

A name that becomes part of a path (a run's label, a store part, an output name) obeys one
rule, :func:`check_name`, and :func:`path_in` builds the path and proves it stays in its folder.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "NAME_CHARS",
    "CorruptFileError",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "check_name",
    "check_output_path",
    "path_in",
    "staged_dir",
]


class CorruptFileError(ValueError):
    """A file the project wrote earlier cannot be read back (damaged, truncated, replaced).

    A ``ValueError`` for callers; the command line answers it with exit code 1, not 2, since
    the user's input was not wrong.
    """


#: The characters of a name that becomes a path (:func:`check_name`): ASCII letters, digits and
#: these.
NAME_CHARS = "_-.=+,~"
_NAME = re.compile(r"[A-Za-z0-9_\-.=+,~]{1,160}")


def check_name(name: object, what: str) -> str:
    """Check that ``name`` may become a file or folder name; return it.

    The rule: 1 to 160 ASCII letters, digits and characters of :data:`NAME_CHARS` (so no
    separator, no space, no quote), not starting with ``.`` (no hidden file) and without
    ``..`` anywhere.

    :param name: the name, e.g. a run's label.
    :param what: what it names, for the message (e.g. ``"run label"``).
    :raises ValueError: naming the value and the rule.
    """
    if not (
        isinstance(name, str)
        and _NAME.fullmatch(name)
        and not name.startswith(".")
        and ".." not in name
    ):
        raise ValueError(
            f"{what} {name!r} cannot name a file: use 1-160 ASCII letters, digits and "
            f"{' '.join(NAME_CHARS)}, not starting with '.' and without '..'"
        )
    return name


def path_in(folder: str | os.PathLike[str], name: str, what: str) -> Path:
    """``folder / name`` for a name that obeys :func:`check_name`, proven to lie in ``folder``:
    its absolute, normalised form is an entry of ``folder``'s.

    :raises ValueError: for a name against the rule, or a path that lies outside.
    """
    base = Path(folder)
    path = base / check_name(name, what)
    if Path(os.path.abspath(path)).parent != Path(os.path.abspath(base)):
        raise ValueError(f"{what} {name!r}: {str(path)!r} lies outside {str(base)!r}")
    return path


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
        # mkstemp makes the file private (0600); give it the mode a plain open() would
        tmp.chmod(0o666 & ~_umask())
        os.replace(tmp, dest)
    finally:
        tmp.unlink(missing_ok=True)


def _umask() -> int:
    """The process's umask (read by setting it, so set it straight back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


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


def _remove_stale_stages(dest: Path) -> None:
    """Remove the folders ``.<name>.XXXXXXXX.tmp`` / ``.old`` that :func:`staged_dir` makes
    beside ``dest`` (``XXXXXXXX``: :func:`tempfile.mkdtemp`'s random part)."""
    prefix = f".{dest.name}."
    for entry in dest.parent.iterdir():
        middle, dot, suffix = entry.name.removeprefix(prefix).rpartition(".")
        stale = entry.name.startswith(prefix) and dot and suffix in ("tmp", "old")
        if stale and len(middle) == 8 and entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)


@contextlib.contextmanager
def staged_dir(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield an empty temporary folder beside ``path``; on success it replaces ``path``.

    The old folder is moved aside, the new one renamed into place, then the old one deleted,
    so at every instant ``path`` is either the complete old folder or the complete new one.
    On an exception the temporary folder is removed and ``path`` is untouched. Staging folders
    of ``path`` that a killed process left (SIGKILL unwinds nothing) are removed first, so two
    processes must not stage the same destination at once.
    """
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale_stages(dest)
    tmp = Path(tempfile.mkdtemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".tmp"))
    try:
        yield tmp
        tmp.chmod(0o777 & ~_umask())  # mkdtemp makes the folder private (0700)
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
