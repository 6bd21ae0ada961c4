"""The bounded ``.npz`` reader (agents.npz) and the formats read through it: crafted headers,
special files and structure-aware mutations give one ValueError naming the file, never a
MemoryError, a tokenizer error, a hang or a wrong array."""

from __future__ import annotations

import os
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from agents.babbling import LIMITS, BabblingData
from agents.experiments import cli
from agents.experiments.traces import TRACE_MEMBERS, read_trace
from agents.npz import ArraySpec, NpzArchive, read_npz
from tests.npz_mutations import _header, _npy, _split, _zip, fuzz

KEY = "k" * 64


def _trace(path: Path, n: int = 20) -> Path:
    rng = np.random.default_rng(1)
    arrays = {k: rng.normal(size=(n, *spec.shape[1:])) for k, spec in TRACE_MEMBERS.items()
              if k != "__key__"}  # fmt: skip
    arrays["cycle"] = np.arange(n) // 5
    np.savez_compressed(path, __key__=np.array(KEY), **arrays)
    return path


def _babbling(path: Path) -> Path:
    rng = np.random.default_rng(2)
    BabblingData(rng.uniform(-1, 1, (30, 9)), rng.uniform(-5, 5, (30, 3)), {"seed": 1}).save(path)
    return path


def _with_header(src: Path, dst: Path, member: str, header: str) -> Path:
    with zipfile.ZipFile(src) as zf:
        members = [(i.filename, zf.read(i)) for i in zf.infolist()]
    members = [(n, _npy(header, _split(d)[1]) if n == member + ".npy" else d)
               for n, d in members]  # fmt: skip
    dst.write_bytes(_zip(members))
    return dst


def test_members_are_read_exactly_as_numpy_writes_them(tmp_path: Path) -> None:
    arrays = {"c": np.arange(12.0).reshape(3, 4), "f": np.asfortranarray(np.ones((2, 3)) * 2),
              "b": np.arange(4, dtype=">f8"), "t": np.array("text"), "i": np.arange(3, dtype="u1"),
              "e": np.zeros((0, 5))}  # fmt: skip
    path = tmp_path / "a.npz"
    np.savez(path, **arrays)
    spec = {"c": ArraySpec("float64", (3, None)), "f": ArraySpec("float64", (2, 3)),
            "b": ArraySpec("float64", (4,)), "t": ArraySpec("text", ()),
            "i": ArraySpec("int", (3,)), "e": ArraySpec("float64", (None, 5))}  # fmt: skip
    got = read_npz(path, spec, 10**6)
    for name, value in arrays.items():
        np.testing.assert_array_equal(got[name], value)
        assert got[name].dtype.isnative
    assert got["i"].dtype == np.int64 and got["c"].flags.writeable


def test_a_header_claiming_a_huge_shape_is_refused_before_allocating(tmp_path: Path) -> None:
    """np.load raised MemoryError here (or allocated terabytes); the reader refuses it."""
    good = _trace(tmp_path / "t.npz")
    for shape in ("(2**40,)", "(1099511627776,)", "(10**18, 3)", "(4611686018427387904, 3)"):
        header = _header({"descr": "'<f8'", "fortran_order": "False", "shape": shape})
        bad = _with_header(good, tmp_path / "bad.npz", "q", header)
        with pytest.raises(ValueError, match=r"bad\.npz.*'q' "):
            read_trace(bad, KEY)


def test_a_malformed_header_is_a_value_error_not_a_tokenizer_crash(tmp_path: Path) -> None:
    """numpy parsed headers with ast/tokenize: tokenize.TokenError, SyntaxError, RecursionError
    reached the caller; the strict grammar refuses them all with a ValueError."""
    good = _babbling(tmp_path / "b.npz")
    head = "{'descr': '<f8', 'fortran_order': "
    for text in (head + "False, 'shape': (30, 9", "{" * 3000, '"""', head + "None, 'shape': (9,)}",
                 head + "False, 'shape': (30, 9), 'x': __import__}"):  # fmt: skip
        bad = _with_header(good, tmp_path / "bad.npz", "X", text)
        with pytest.raises(ValueError, match=r"bad\.npz.*'X'"):
            BabblingData.load(bad)


def test_only_regular_files_are_opened(tmp_path: Path) -> None:
    """A symlink to /dev/zero was read without end; a FIFO blocked the open."""
    zero = tmp_path / "zero.npz"
    zero.symlink_to(os.devnull.replace("null", "zero"))
    fifo = tmp_path / "fifo.npz"
    os.mkfifo(fifo)
    start = time.monotonic()
    for path in (zero, fifo, tmp_path):
        with pytest.raises(ValueError, match="is not a regular file"):
            NpzArchive(path, 10**6)
        with pytest.raises(ValueError, match="is not a regular file"):
            BabblingData.load(path)
    assert time.monotonic() - start < 5
    link = tmp_path / "link.npz"
    link.symlink_to(_babbling(tmp_path / "b.npz"))  # a symlink to a regular file is read
    assert len(BabblingData.load(link)) == 30


def test_member_sizes_are_checked_against_the_directory_and_budget(tmp_path: Path) -> None:
    path = _babbling(tmp_path / "b.npz")
    with zipfile.ZipFile(path) as zf:
        members = [(i.filename, zf.read(i)) for i in zf.infolist()]
    x_size = len(dict(members)["X.npy"])
    for size in (x_size - 8, x_size + 8, 2**40):
        (tmp_path / "bad.npz").write_bytes(_zip(members, {"X.npy": size}))
        with pytest.raises(ValueError, match=r"bad\.npz.*'X'"):
            BabblingData.load(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match=r"'X' holds \d+ bytes, more than the 100 allowed"):
        read_npz(path, {"X": ArraySpec("float64", (None, 9)), "Y": ArraySpec("float64", (None, 3)),
                        "config": ArraySpec("text", ())}, 100)  # fmt: skip


def test_babbling_values_beyond_the_physical_limits_are_refused(tmp_path: Path) -> None:
    """The loader accepted values up to 1e300."""
    rng = np.random.default_rng(0)
    X, Y = rng.uniform(-1, 1, (10, 9)), rng.uniform(-1, 1, (10, 3))
    for block, what in ((0, "angle"), (3, "velocity"), (6, "acceleration"), (None, "volts")):
        bad_x, bad_y = X.copy(), Y.copy()
        target = bad_y if block is None else bad_x
        target[4, 0 if block is None else block] = 1.01 * LIMITS[what]
        np.savez(tmp_path / "bad.npz", X=bad_x, Y=bad_y, config=np.array("{}"))
        with pytest.raises(ValueError, match=rf"bad\.npz.*{what} .* beyond the physical bound"):
            BabblingData.load(tmp_path / "bad.npz")
    np.savez(tmp_path / "bad.npz", X=X, Y=Y, config=np.array("[" * 60_000))
    with pytest.raises(ValueError, match=r"bad\.npz.*not a babbling data file"):
        BabblingData.load(tmp_path / "bad.npz")


def test_a_trace_of_another_run_or_of_unequal_lengths_is_refused(tmp_path: Path) -> None:
    path = _trace(tmp_path / "t.npz")
    assert set(read_trace(path, KEY)) == set(TRACE_MEMBERS) - {"__key__"}
    with pytest.raises(ValueError, match="belongs to another run"):
        read_trace(path, "other")
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    np.savez(tmp_path / "bad.npz", **{**arrays, "time": arrays["time"][:-1]})
    with pytest.raises(ValueError, match="unequal lengths"):
        read_trace(tmp_path / "bad.npz", KEY)


def test_babble_with_a_negative_seed_is_one_line(tmp_path: Path, capsys) -> None:
    """It was a 39-line traceback from Gymnasium's seeding."""
    out = tmp_path / "b.npz"
    assert cli.main(["babble", "--seed", "-1", "--points", "10", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "crs-gym babble: error: seed=-1 must be None or an int >= 0", err
    assert not out.exists()


def test_fuzzed_babbling_files_are_refused_or_valid(tmp_path: Path) -> None:
    def load(path: Path) -> dict[str, np.ndarray]:
        data = BabblingData.load(path)
        return {"X": data.X, "Y": data.Y}

    counts = fuzz(_babbling(tmp_path / "good.npz"), tmp_path, load)
    assert counts["refused"] >= 250, counts


def test_fuzzed_trace_files_are_refused_or_valid(tmp_path: Path) -> None:
    counts = fuzz(_trace(tmp_path / "good.npz"), tmp_path, lambda p: read_trace(p, KEY))
    assert counts["refused"] >= 250, counts
