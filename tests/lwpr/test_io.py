"""Saved files: atomic writes, files of the previous version, and refusal of malformed files
(one ``ValueError`` naming the file and the field, never a crash)."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from agents.lwpr import LWPR, io
from agents.lwpr.layout import FIELD_INDEX, offsets
from tests.npz_mutations import fuzz

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def model() -> LWPR:
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, (400, 2))
    Y = np.stack([np.sin(3 * X[:, 0]), X[:, 1] ** 2], axis=1)
    m = LWPR(2, 2, init_D=10.0, w_gen=0.2)
    for x, y in zip(X, Y, strict=True):
        m.update(x, y)
    return m


def members(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def rewrite(path: Path, data: dict[str, np.ndarray]) -> Path:
    np.savez(path, **data)  # allow_pickle: object members are pickled, as an attacker could
    return path


def test_old_format_file_loads_and_behaves_as_before(data_dir: Path) -> None:
    """A file written by the previous version (format 1) predicts and learns exactly as the
    previous version did after writing it (its outputs are stored beside it)."""
    m = LWPR.load(data_dir / "old_format_v1.npz")
    with np.load(data_dir / "old_format_v1_expected.npz") as f:
        exp = {k: f[k] for k in f.files}
    y, c = m.predict_many(exp["Xq"], return_conf=True)
    np.testing.assert_array_equal(y, exp["Yq"])
    np.testing.assert_array_equal(c, exp["Cq"])
    yp = np.array([m.update(x, t) for x, t in zip(exp["X2"], exp["Y2"], strict=True)])
    np.testing.assert_array_equal(yp, exp["yp2"])


def test_save_is_atomic(model: LWPR, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "m.npz"
    model.save(path)
    good = path.read_bytes()
    assert [p.name for p in tmp_path.iterdir()] == ["m.npz"]

    def fail(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", fail)
    with pytest.raises(OSError, match="disk full"):
        model.save(path)
    assert path.read_bytes() == good  # the old file is intact, no temporary file is left
    assert [p.name for p in tmp_path.iterdir()] == ["m.npz"]


def test_n_reg_out_of_range_is_refused(model: LWPR, tmp_path: Path) -> None:
    n_reg = offsets(2, True)[FIELD_INDEX["n_reg"]]
    for value in (1e6, np.nan, 0.0, 3.0, 1.5):
        data = members(_saved(model, tmp_path))
        data["rf_0"][0, n_reg] = value
        path = rewrite(tmp_path / "bad.npz", data)
        with pytest.raises(ValueError, match=r"bad\.npz.*'rf_0' RF 0 field 'n_reg'"):
            LWPR.load(path)


def test_non_finite_state_is_refused(model: LWPR, tmp_path: Path) -> None:
    data = members(_saved(model, tmp_path))
    data["rf_1"][2, offsets(2, True)[FIELD_INDEX["beta"]]] = np.inf
    with pytest.raises(ValueError, match=r"'rf_1' RF 2 field 'beta' is inf"):
        LWPR.load(rewrite(tmp_path / "bad.npz", data))
    data = members(_saved(model, tmp_path))
    data["stats"][1] = np.nan
    with pytest.raises(ValueError, match=r"'stats'.*not finite"):
        LWPR.load(rewrite(tmp_path / "bad.npz", data))


def test_zip_bomb_is_refused_from_the_zip_directory(model: LWPR, tmp_path: Path) -> None:
    """A ~1 MB file whose member ``rf_0`` inflates to 1 GiB of zeros: refused from the size
    in the zip directory, before anything is decompressed."""
    src = _saved(model, tmp_path)
    bomb = tmp_path / "bomb.npz"
    header = np.lib.format.header_data_from_array_1_0(np.zeros((1, 1)))
    header["shape"] = (2**27, 1)
    with (
        zipfile.ZipFile(src) as zin,
        zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as zout,
    ):
        for info in zin.infolist():
            if info.filename != "rf_0.npy":
                zout.writestr(info.filename, zin.read(info))
                continue
            with zout.open("rf_0.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array_header_1_0(fh, header)
                block = bytes(2**20)
                for _ in range(2**10):
                    fh.write(block)
    assert bomb.stat().st_size < 1.5 * 2**20
    with pytest.raises(ValueError, match=r"bomb\.npz.*'rf_0' holds 10737\d+ bytes, more than"):
        LWPR.load(bomb)


def _saved(model: LWPR, tmp_path: Path) -> Path:
    path = tmp_path / "good.npz"
    model.save(path)
    return path


def _mutations(path: Path, rng: np.random.Generator) -> list[tuple[str, bytes | dict]]:
    """(label, new file bytes or new member dict) of a few hundred mutations of a valid file."""
    raw = path.read_bytes()
    data = members(path)
    out: list[tuple[str, bytes | dict]] = []
    for i in range(150):
        b = bytearray(raw)
        for pos in rng.integers(0, len(b), rng.integers(1, 5)):
            b[pos] = int(rng.integers(0, 256))
        out.append((f"flip {i}", bytes(b)))
    for cut in rng.integers(0, len(raw), 30):
        out.append((f"truncate {cut}", raw[:cut]))
    wrong: list[tuple[str, object]] = [
        ("vector", np.zeros(3)),
        ("matrix", np.zeros((2, 2))),
        ("empty", np.zeros((0,))),
        ("text", np.array("x")),
        ("scalar", np.array(1.5)),
        ("float32", None),
        ("int", None),
        ("object", np.array([{"a": 1}], dtype=object)),
        ("bytes", np.array(b"xyz")),
        ("huge count", np.array([10**6, 10**6])),
    ]
    for name in data:
        for label, value in wrong:
            d = dict(data)
            if label == "float32":
                value = data[name].astype(np.float32) if data[name].dtype.kind == "f" else None
            elif label == "int":
                value = data[name].astype(np.int32) if data[name].dtype.kind == "f" else None
            if value is None:
                continue
            d[name] = value
            out.append((f"{name} <- {label}", d))
        d = dict(data)
        del d[name]
        out.append((f"{name} missing", d))
    off = offsets(2, True)
    for field in ("n_reg", "trustworthy", "D", "SSs2", "lambda", "beta", "U"):
        for value in (1e6, np.nan, np.inf, -1.0, 0.5, 1e300, -1e300):
            d = {k: v.copy() for k, v in data.items()}
            d["rf_0"][int(rng.integers(0, d["rf_0"].shape[0])), off[FIELD_INDEX[field]]] = value
            out.append((f"rf_0 {field} <- {value}", d))
    for label, counts in (
        ("counts huge", np.array([[10**6, 10**6], [0, 0]])),
        ("counts negative", np.array([[-1, 3], [0, 0]])),
        ("counts one more", data["counts"] + np.array([[1, 0], [0, 0]])),
    ):
        out.append((label, dict(data, counts=counts)))
    for label, shape in (
        ("0", [0, 2]),
        ("big", [10**6, 2]),
        ("n_in+1", [3, 2]),
        ("n_out+1", [2, 3]),
    ):
        out.append((f"shape {label}", dict(data, shape=np.array(shape))))
    params = json.loads(str(data["params"]))
    for label, text in (
        ("not json", "{"),
        ("list", "[1, 2]"),
        ("unknown key", json.dumps(params | {"foo": 1})),
        ("kernel 5", json.dumps(params | {"kernel": 5})),
        ("init_D 3x3", json.dumps(params | {"init_D": np.eye(3).tolist()})),
        ("w_gen 2", json.dumps(params | {"w_gen": 2.0})),
        ("norm_in text", json.dumps(params | {"norm_in": "abc"})),
        ("diag_only false", json.dumps(params | {"diag_only": False})),
        ("nested", "[" * 100_000),
    ):
        out.append((f"params {label}", dict(data, params=np.array(text))))
    out.append(("version 2", dict(data, version=np.array(2))))
    out.append(("format", dict(data, format=np.array("other"))))
    out.append(("layout", dict(data, layout=np.array("[]"))))
    out.append(("extra member", dict(data, extra=np.zeros(3))))
    return out


_CHILD = """
import sys
from pathlib import Path
import numpy as np
from agents.lwpr import LWPR, io

def state(m):
    rows = [m._F[d, : m.num_rfs[d]] for d in range(m.n_out)]
    return [m.params.to_json(), m._counts.tolist(), m._stats.tolist(), *[r.tolist() for r in rows]]

ref = state(LWPR.load(sys.argv[1]))
files = sorted(Path(sys.argv[2]).glob("*.npz"), key=lambda p: int(p.stem))
for p in files[int(sys.argv[3]):]:
    print("begin", p.stem, flush=True)
    try:
        m = LWPR.load(p)
    except ValueError as err:
        assert p.name in str(err), err
        print("refused", p.stem, flush=True)
        continue
    same = state(m) == ref
    out = [m.update(np.full(2, 0.1 * i), np.ones(2)) for i in range(5)]
    out += m.predict(np.full(2, 0.3), return_conf=True)
    print("loaded", p.stem, same, all(np.all(np.isfinite(v)) for v in out[:-1]), flush=True)
"""


def test_fuzzed_files_are_refused_or_load_unchanged(model: LWPR, tmp_path: Path) -> None:
    """A few hundred mutations of a valid file, loaded in a subprocess: none crashes it (a
    segfault or an exception other than ValueError); each is refused with a ValueError
    naming the file, or loads a model equal to the original."""
    good = _saved(model, tmp_path)
    folder = tmp_path / "mutants"
    folder.mkdir()
    labels = {}
    for i, (label, content) in enumerate(_mutations(good, np.random.default_rng(0))):
        path = folder / f"{i}.npz"
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            rewrite(path, content)
        labels[str(i)] = label
    outcome: dict[str, str] = {}
    crashes = []
    start = 0
    while start < len(labels):
        proc = subprocess.run(
            [sys.executable, "-c", _CHILD, str(good), str(folder), str(start)],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=600,
        )
        begun = None
        for line in proc.stdout.splitlines():
            word, stem, *rest = line.split()
            if word == "begin":
                begun = stem
            else:
                outcome[stem] = " ".join([word, *rest])
                begun = None
        if proc.returncode == 0:
            break
        assert begun is not None, proc.stderr
        crashes.append((labels[begun], proc.returncode, proc.stderr[-300:]))
        start = int(begun) + 1
    assert [c[:2] for c in crashes] == [], [c[2].splitlines()[-1] for c in crashes]
    assert len(outcome) == len(labels)
    loaded = {labels[s]: o.split()[1:] for s, o in outcome.items() if o != "refused"}
    # a damaged archive loads only if the damage missed the data (zip metadata)
    assert [
        k for k, (same, _) in loaded.items() if k.startswith(("flip", "trunc")) and same != "True"
    ] == []
    # a changed value loads only if it is a valid state; it then learns and predicts finitely
    assert [k for k, (_, finite) in loaded.items() if finite != "True"] == []
    assert {k.split(" <- ")[0] for k in loaded if " <- " in k} <= {
        "rf_0 D",
        "rf_0 beta",
        "rf_0 U",
        "rf_0 SSs2",
        "rf_0 lambda",
    }


def test_structure_mutations_are_refused_or_valid(model: LWPR, tmp_path: Path) -> None:
    """Headers (shape, dtype, Fortran flag, text, length), data sizes, zip-directory sizes and
    extra or missing members mutated: a ValueError naming the file, or a valid model whose
    arrays are what numpy reads from the file. (A header claiming a huge shape raised
    MemoryError, a malformed one tokenize.TokenError.)"""

    def load(path: Path) -> dict[str, np.ndarray]:
        LWPR.load(path)
        return io.read(path)[0]

    counts = fuzz(_saved(model, tmp_path), tmp_path, load)
    assert counts["refused"] >= 250, counts


def test_saved_models_have_the_mode_of_every_other_output(model: LWPR, tmp_path: Path) -> None:
    """mkstemp made them 0600; other outputs are 0666 less the umask (0644 under 022)."""
    old = os.umask(0o022)
    try:
        model.save(tmp_path / "m.npz")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "m.npz").stat().st_mode) == 0o644
