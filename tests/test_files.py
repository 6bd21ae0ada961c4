"""Writing files: temporary name then rename, nothing half-written, usual permissions."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from agents.files import (
    atomic_path,
    atomic_write_json,
    atomic_write_text,
    check_output_path,
    staged_dir,
)


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    atomic_write_json(path, {"a": 1})
    with pytest.raises(RuntimeError, match="interrupted"), atomic_path(path) as tmp:
        tmp.write_text("half a fi")
        raise RuntimeError("interrupted")
    assert path.read_text() == '{\n  "a": 1\n}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_a_failed_staged_folder_leaves_the_old_folder(tmp_path: Path) -> None:
    dest = tmp_path / "policy"
    with staged_dir(dest) as d:
        (d / "weights").write_text("old")
    with pytest.raises(KeyboardInterrupt), staged_dir(dest) as d:
        (d / "weights").write_text("new, incomplete")
        raise KeyboardInterrupt
    assert [p.name for p in dest.iterdir()] == ["weights"]
    assert (dest / "weights").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["policy"]
    with staged_dir(dest) as d:
        (d / "other").write_text("new")
    assert [p.name for p in dest.iterdir()] == ["other"]


def test_written_files_get_the_usual_permissions(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
        with staged_dir(tmp_path / "d") as d:
            (d / "f").write_text("y")
    finally:
        os.umask(old)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "d").stat().st_mode & 0o777 == 0o755


def test_output_paths_are_checked(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    assert check_output_path(tmp_path / "new" / "deep" / "r.json") == tmp_path / "new/deep/r.json"
    assert (tmp_path / "new" / "deep").is_dir()
    with pytest.raises(ValueError, match=r"is a folder; expected a file path"):
        check_output_path(tmp_path)
    with pytest.raises(ValueError, match=r"exists and is not a folder"):
        check_output_path(tmp_path / "file", directory=True)
    with pytest.raises(ValueError, match=r"cannot write .*file/r\.json"):
        check_output_path(tmp_path / "file" / "r.json")
    assert list((tmp_path / "new" / "deep").iterdir()) == []  # the probe file is gone
