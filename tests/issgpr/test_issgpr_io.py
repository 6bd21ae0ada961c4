"""Saved files: exact round trip, atomic writes, and refusal of crafted files (one
``ValueError`` naming the file and the member, never a crash)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agents.issgpr import ISSGPR

KW = {"n_features": 15, "lengthscales": [0.5, 2.0], "signal_std": 1.0, "noise_std": 0.1}


@pytest.fixture(scope="module")
def model() -> ISSGPR:
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, (200, 2))
    m = ISSGPR(2, 3, **KW, forgetting=0.999)  # type: ignore[arg-type]
    m.update_many(X, np.stack([np.sin(3 * X[:, 0]), X[:, 1] ** 2, X.sum(1)], axis=1))
    return m


def members(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def saved(model: ISSGPR, tmp_path: Path) -> dict[str, np.ndarray]:
    path = tmp_path / "good.npz"
    model.save(path)
    return members(path)


def rewrite(path: Path, data: Mapping[str, Any]) -> Path:
    np.savez(path, **data)
    return path


def test_round_trip_is_exact(model: ISSGPR, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    model.save(path)
    back = ISSGPR.load(path)
    assert back.params == model.params and back.n_data == model.n_data
    for name in ("weights", "cholesky_factor", "frequencies"):
        np.testing.assert_array_equal(getattr(back, name), getattr(model, name))
    rng = np.random.default_rng(7)
    X, Y = rng.uniform(-1, 1, (30, 2)), rng.standard_normal((30, 3))
    a, b = model.copy(), back
    np.testing.assert_array_equal(a.predict_many(X, return_var=True), b.predict_many(X, True))
    a.update_many(X, Y)
    b.update_many(X, Y)
    np.testing.assert_array_equal(a.weights, b.weights)
    path2 = tmp_path / "m2.npz"
    back.load(path).save(path2)
    for k, v in members(path).items():
        np.testing.assert_array_equal(v, members(path2)[k], err_msg=k)


def test_save_is_atomic(model: ISSGPR, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "m.npz"
    model.save(path)
    good = path.read_bytes()

    def fail(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", fail)
    with pytest.raises(OSError, match="disk full"):
        model.save(path)
    assert path.read_bytes() == good
    assert [p.name for p in tmp_path.iterdir()] == ["m.npz"]


def test_truncated_and_foreign_files_are_refused(model: ISSGPR, tmp_path: Path) -> None:
    model.save(tmp_path / "good.npz")
    raw = (tmp_path / "good.npz").read_bytes()
    for cut in (0, 10, len(raw) // 2, len(raw) - 30):
        (tmp_path / "cut.npz").write_bytes(raw[:cut])
        with pytest.raises(ValueError, match=r"cut\.npz"):
            ISSGPR.load(tmp_path / "cut.npz")
    lwpr_like = saved(model, tmp_path) | {"format": np.array("crs-gym-lwpr")}
    with pytest.raises(ValueError, match="not a crs-gym-issgpr model file"):
        ISSGPR.load(rewrite(tmp_path / "other.npz", lwpr_like))


def _bad_cases(d: dict[str, np.ndarray]) -> dict[str, tuple[dict[str, Any], str]]:
    R = d["R"]
    lower = R.copy()
    lower[3, 1] = 0.5
    neg = R.copy()
    neg[2, 2] = -1.0
    nan_z = d["Z"].copy()
    nan_z[1, 4] = np.nan
    params = json.loads(str(d["params"]))
    return {
        "version": ({**d, "version": np.array(2)}, "'version' is 2"),
        "extra member": ({**d, "extra": np.zeros(2)}, "'members' are"),
        "missing member": ({k: v for k, v in d.items() if k != "Z"}, "'members' are"),
        "pickled member": ({**d, "Z": np.array([{"a": 1}], dtype=object)}, "'Z'"),
        "R dtype": ({**d, "R": R.astype(np.float32)}, "'R' must be float64"),
        "Z shape": ({**d, "Z": d["Z"][:, :-1]}, "'Z' must be float64 of shape"),
        "omega shape": ({**d, "omega": d["omega"].T}, "'omega' must be float64"),
        "NaN": ({**d, "Z": nan_z}, "'Z' has a non-finite entry"),
        "inf omega": ({**d, "omega": d["omega"] * np.inf}, "'omega' has a non-finite"),
        "lower R": ({**d, "R": lower}, "'R' is not upper triangular"),
        "negative diagonal": ({**d, "R": neg}, "diagonal entry that is not positive"),
        "huge shape": ({**d, "shape": np.array([2, 3, 10**9])}, "'shape'"),
        "huge n_in": ({**d, "shape": np.array([2**40, 3, 15])}, "'shape'"),
        "float shape": ({**d, "shape": np.array([2.0, 3.0, 15.0])}, "'shape' must be int"),
        "negative n_data": ({**d, "n_data": np.array(-1)}, "'n_data' is negative"),
        "params text": ({**d, "params": np.array("{")}, "'params' is not valid"),
        "params field": (
            {**d, "params": np.array(json.dumps({**params, "noise_std": -1.0}))},
            "noise_std=-1.0",
        ),
        "params extra": (
            {**d, "params": np.array(json.dumps({**params, "x": 1}))},
            "'params' is not valid",
        ),
        "n_features": (
            {**d, "params": np.array(json.dumps({**params, "n_features": 14}))},
            "n_features=14",
        ),
    }


CASES = [
    "version", "extra member", "missing member", "pickled member", "R dtype", "Z shape",
    "omega shape", "NaN", "inf omega", "lower R", "negative diagonal", "huge shape",
    "huge n_in", "float shape", "negative n_data", "params text", "params field",
    "params extra", "n_features",
]  # fmt: skip


@pytest.mark.parametrize("case", CASES)
def test_crafted_files_are_refused(model: ISSGPR, tmp_path: Path, case: str) -> None:
    cases = _bad_cases(saved(model, tmp_path))
    assert sorted(cases) == sorted(CASES)
    data, message = cases[case]
    path = rewrite(tmp_path / "bad.npz", data)
    with pytest.raises(ValueError, match=r"bad\.npz") as err:
        ISSGPR.load(path)
    assert message in str(err.value)


def test_a_member_larger_than_its_header_implies_is_refused_unread(
    model: ISSGPR, tmp_path: Path
) -> None:
    """A zip bomb: a member whose ``.npy`` header declares far more data than the model's
    ``shape`` allows (32 MB of zeros, a few kB compressed) is refused from its header, before
    its data are decompressed (:mod:`agents.npz`)."""
    huge: dict[str, Any] = {**saved(model, tmp_path), "R": np.zeros((2000, 2000))}
    path = tmp_path / "huge.npz"
    np.savez_compressed(path, **huge)
    assert path.stat().st_size < 100_000
    expected = r"huge\.npz.*'R' must be float64 of shape \(30, 30\), found float64 of shape \(2000"
    with pytest.raises(ValueError, match=expected):
        ISSGPR.load(path)
