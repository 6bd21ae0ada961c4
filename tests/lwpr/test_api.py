"""Public API: shapes, persistence, copies, robustness, limits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.lwpr import FORMAT_VERSION, LWPR


def sine_data(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 2))
    Y = np.stack([np.sin(3 * X[:, 0]) * X[:, 1], np.cos(2 * X[:, 1])], axis=1)
    return X, Y + 0.05 * rng.standard_normal(Y.shape)


@pytest.fixture(scope="module")
def trained() -> LWPR:
    X, Y = sine_data(3000)
    model = LWPR(2, 2, init_D=10.0, w_gen=0.2)
    for x, y in zip(X, Y, strict=True):
        model.update(x, y)
    return model


def test_learns_and_shapes(trained: LWPR) -> None:
    Xt, _ = sine_data(500, seed=1)
    Yt = np.stack([np.sin(3 * Xt[:, 0]) * Xt[:, 1], np.cos(2 * Xt[:, 1])], axis=1)
    Yp = trained.predict_many(Xt)
    assert Yp.shape == (500, 2)
    assert np.all(np.mean((Yp - Yt) ** 2, axis=0) / np.var(Yt, axis=0) < 0.05)
    y, conf = trained.predict(Xt[0], return_conf=True)
    assert y.shape == conf.shape == (2,) and np.all(conf > 0)
    assert len(trained.num_rfs) == 2 and all(k > 0 for k in trained.num_rfs)
    assert trained.n_data == 3000


def test_predict_many_equals_predict(trained: LWPR) -> None:
    Xt, _ = sine_data(50, seed=2)
    Y, C = trained.predict_many(Xt, return_conf=True)
    for t in range(50):
        y, c = trained.predict(Xt[t], return_conf=True)
        np.testing.assert_array_equal(Y[t], y)
        np.testing.assert_array_equal(C[t], c)


def test_untrained_model_predicts_zero_with_infinite_confidence() -> None:
    y, conf = LWPR(3, 2).predict(np.zeros(3), return_conf=True)
    assert np.all(y == 0) and np.all(np.isinf(conf))


def test_save_load_round_trip(trained: LWPR, tmp_path: Path, state_of, same_state) -> None:
    path = tmp_path / "m.npz"
    trained.save(path)
    loaded = LWPR.load(path)
    same_state(state_of(trained), state_of(loaded))
    a, b = trained.copy(), loaded
    X, Y = sine_data(200, seed=3)
    for x, y in zip(X, Y, strict=True):
        np.testing.assert_array_equal(a.update(x, y), b.update(x, y))
    np.testing.assert_array_equal(a.predict_many(X), b.predict_many(X))


def test_load_rejects_unknown_version_and_foreign_files(trained: LWPR, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    trained.save(path)
    with np.load(path) as f:
        data = {k: f[k] for k in f.files}
    data["version"] = np.array(FORMAT_VERSION + 1)
    bad = tmp_path / "future.npz"
    np.savez(bad, **data)
    with pytest.raises(ValueError, match="version"):
        LWPR.load(bad)
    other = tmp_path / "other.npz"
    np.savez(other, a=np.zeros(3))
    with pytest.raises(ValueError, match="not a"):
        LWPR.load(other)


def test_copy_is_independent(trained: LWPR, state_of, same_state) -> None:
    before = state_of(trained)
    c = trained.copy()
    X, Y = sine_data(100, seed=4)
    for x, y in zip(X, Y, strict=True):
        c.update(x, y)
    same_state(before, state_of(trained))
    assert c.n_data == trained.n_data + 100


def test_reset_forgetting_sets_only_the_forgetting_factors(trained: LWPR) -> None:
    model = trained.copy()
    fields = ["lambda", "beta", "D", "n_data", "sum_w"]
    before = {k: [trained.rf_field(o, f) for f in fields] for k, o in enumerate(range(2))}
    assert np.median(before[0][0][:, 0]) > trained.params.init_lambda  # annealed by 3,000 points
    with pytest.raises(ValueError, match=r"value=1.5 must be a forgetting factor in \(0, 1\]"):
        model.reset_forgetting(1.5)
    np.testing.assert_array_equal(model.rf_field(0, "lambda"), before[0][0])  # unchanged
    model.reset_forgetting()
    X, _ = sine_data(20, seed=9)
    np.testing.assert_array_equal(model.predict_many(X), trained.copy().predict_many(X))
    for out in range(2):
        np.testing.assert_array_equal(model.rf_field(out, "lambda"), trained.params.init_lambda)
        for f, old in zip(fields[1:], before[out][1:], strict=True):
            np.testing.assert_array_equal(model.rf_field(out, f), old)
    model.reset_forgetting(0.9)
    np.testing.assert_array_equal(model.rf_field(1, "lambda"), 0.9)


@pytest.mark.parametrize(
    ("x", "y", "match"),
    [
        ([np.nan, 0.0], [0.0, 0.0], "x"),
        ([0.0, np.inf], [0.0, 0.0], "x"),
        ([0.0, 0.0], [np.nan, 0.0], "y"),
        ([0.0, 0.0, 0.0], [0.0, 0.0], "x"),
        ([0.0, 0.0], [0.0], "y"),
        ([[0.0, 0.0]], [0.0, 0.0], "x"),
    ],
)
def test_bad_input_leaves_model_unchanged(
    trained: LWPR, state_of, same_state, x, y, match: str
) -> None:
    model = trained.copy()
    before = state_of(model)
    with pytest.raises(ValueError, match=match):
        model.update(np.array(x), np.array(y))
    same_state(before, state_of(model))


@pytest.mark.parametrize("x", [[np.nan, 0.0], [1.0], [0.0, -np.inf]])
def test_bad_query_raises(trained: LWPR, x) -> None:
    with pytest.raises(ValueError, match="x"):
        trained.predict(np.array(x))
    with pytest.raises(ValueError, match="X"):
        trained.predict_many(np.array([x]))


def test_max_rfs_caps_creation_and_closest_rf_keeps_learning() -> None:
    X, Y = sine_data(2000)
    model = LWPR(2, 2, init_D=50.0, max_rfs=5)
    for x, y in zip(X, Y, strict=True):
        model.update(x, y)
    assert model.num_rfs == (5, 5)
    assert np.all(np.isfinite(model.predict_many(X[:20])))


def test_normalisation_is_a_change_of_units() -> None:
    X, Y = sine_data(1000)
    s_in, s_out = np.array([2.0, 0.5]), np.array([10.0, 3.0])
    plain = LWPR(2, 2, init_D=10.0)
    scaled = LWPR(2, 2, init_D=10.0, norm_in=s_in, norm_out=s_out)
    for x, y in zip(X, Y, strict=True):
        plain.update(x, y)
        scaled.update(x * s_in, y * s_out)
    np.testing.assert_allclose(
        scaled.predict_many(X[:50] * s_in), plain.predict_many(X[:50]) * s_out, rtol=1e-6, atol=1e-9
    )
    assert plain.num_rfs == scaled.num_rfs


def test_scalar_normalisation_broadcasts() -> None:
    a = LWPR(2, 2, norm_in=2.0, norm_out=3.0)
    b = LWPR(2, 2, norm_in=[2.0, 2.0], norm_out=[3.0, 3.0])
    X, Y = sine_data(50)
    for x, y in zip(X, Y, strict=True):
        np.testing.assert_array_equal(a.update(x, y), b.update(x, y))


@pytest.mark.parametrize(
    "kw",
    [
        dict(kernel="bisquare"),
        dict(diag_only=False, meta=True),
        dict(update_D=False, init_D=40.0),
        dict(meta=True),
    ],
)
def test_variants_learn(kw: dict) -> None:
    X, Y = sine_data(3000)
    model = LWPR(2, 2, **({"init_D": 10.0, "w_gen": 0.2} | kw))
    for x, y in zip(X, Y, strict=True):
        model.update(x, y)
    Yp = model.predict_many(X[:500])
    assert np.all(np.mean((Yp - Y[:500]) ** 2, axis=0) / np.var(Y[:500], axis=0) < 0.1)


def test_pruning_removes_the_smaller_receptive_field(tmp_path: Path) -> None:
    """Two RFs at the same place, one narrower (larger trace(D)): the paper's rule prunes the
    narrower one, the C code's rule the wider one."""
    from agents.lwpr.layout import pack, unpack

    for prune, kept_d in (("smaller", 1.0), ("larger", 2.0)):
        model = LWPR(1, 1, init_D=1.0, w_prune=0.9, prune=prune, update_D=False)
        model.update(np.array([0.0]), np.array([1.0]))
        path = tmp_path / "two.npz"
        model.save(path)
        with np.load(path) as f:
            data = {k: f[k] for k in f.files}
        rfs = unpack(data["rf_0"], 1, True)
        two = {k: np.concatenate([v, v]) for k, v in rfs.items()}
        two["D"][1] = [[2.0]]
        two["M"][1] = [[np.sqrt(2.0)]]
        data["rf_0"] = pack(two, 1, True)
        data["counts"] = np.array([[2], [0]])
        np.savez(path, **data)
        loaded = LWPR.load(path)
        loaded.update(np.array([0.01]), np.array([1.0]))
        assert loaded.num_rfs == (1,) and loaded.n_pruned == (1,)
        assert loaded.rf_field(0, "D")[0, 0, 0] == kept_d


def long_run(n_blocks: int, seed: int) -> None:
    """Blocks of 100,000 noisy updates: the RF count stays bounded, nothing turns non-finite."""
    rng = np.random.default_rng(seed)
    model = LWPR(2, 1, init_D=10.0, w_gen=0.2, meta=True, diag_only=False)
    for _ in range(n_blocks):
        X = rng.uniform(-1, 1, (100_000, 2))
        Y = np.sin(2 * X[:, :1]) + 0.1 * rng.standard_normal((100_000, 1))
        for x, y in zip(X, Y, strict=True):
            model.update(x, y)
    assert model.num_rfs[0] < 200
    for name in ("D", "beta", "SSs2", "sum_e_cv2"):
        assert np.all(np.isfinite(model.rf_field(0, name)))
    assert np.all(np.isfinite(model.predict_many(X[:100], return_conf=True)[1]))


def test_long_run_stays_finite_and_bounded() -> None:
    long_run(1, seed=5)


@pytest.mark.slow
def test_million_updates_stay_finite_and_bounded() -> None:
    long_run(10, seed=6)


def test_confidence_is_larger_away_from_the_data() -> None:
    rng = np.random.default_rng(7)
    X = rng.uniform(-1, 0, (3000, 2))  # data in one half of the square only
    Y = np.sin(3 * X[:, :1]) + 0.05 * rng.standard_normal((3000, 1))
    model = LWPR(2, 1, init_D=10.0, w_gen=0.2)
    for x, y in zip(X, Y, strict=True):
        model.update(x, y)
    confs = [model.predict(np.array([v, v]), return_conf=True)[1][0] for v in (-0.5, 0.1, 0.3)]
    assert confs[0] < confs[1] < confs[2] < np.inf
