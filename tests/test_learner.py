"""LWPR, I-SSGPR and a user's own learner satisfy :class:`agents.learner.OnlineLearner`, and
behave alike through it: the same call shapes, and a save/load round trip."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from agents.issgpr import ISSGPR
from agents.learner import OnlineLearner
from agents.lwpr import LWPR


class RidgeLearner:
    """A user's own learner: ridge regression on ``[x, 1]`` by its normal equations."""

    def __init__(self, n_in: int, n_out: int) -> None:
        self.n_in, self.n_out = n_in, n_out
        self.A = 1e-6 * np.eye(n_in + 1)
        self.B = np.zeros((n_in + 1, n_out))

    def update(self, x: np.ndarray, y: np.ndarray) -> None:
        self.update_many(np.reshape(x, (1, -1)), np.reshape(y, (1, -1)))

    def update_many(self, X: np.ndarray, Y: np.ndarray) -> None:
        Xa = np.hstack([X, np.ones((len(X), 1))])
        self.A += Xa.T @ Xa
        self.B += Xa.T @ Y

    def predict(self, x: np.ndarray) -> np.ndarray:
        return self.predict_many(np.reshape(x, (1, -1)))[0]

    def predict_many(self, X: np.ndarray) -> np.ndarray:
        return np.hstack([X, np.ones((len(X), 1))]) @ np.linalg.solve(self.A, self.B)

    def save(self, path: str | os.PathLike[str]) -> None:
        with open(path, "wb") as fh:
            np.savez(fh, A=self.A, B=self.B)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> RidgeLearner:
        with np.load(path, allow_pickle=False) as f:
            new = cls(f["A"].shape[0] - 1, f["B"].shape[1])
            new.A, new.B = f["A"], f["B"]
        return new


def make(kind: str) -> OnlineLearner:
    if kind == "lwpr":
        return LWPR(3, 2, init_D=2.0, w_gen=0.2)
    if kind == "issgpr":
        return ISSGPR(3, 2, n_features=30, lengthscales=1.0, signal_std=1.0, noise_std=0.1)
    return RidgeLearner(3, 2)


KINDS = ["lwpr", "issgpr", "ridge"]


def test_the_protocol_requires_every_member() -> None:
    class Partial:
        n_in = n_out = 1

        def predict(self, x: np.ndarray) -> np.ndarray:
            return x

    assert not isinstance(Partial(), OnlineLearner)
    assert not isinstance(np.zeros(3), OnlineLearner)


@pytest.mark.parametrize("kind", KINDS)
def test_learners_satisfy_the_protocol_and_share_its_call_shapes(kind: str, tmp_path: Path) -> None:
    learner = make(kind)
    assert isinstance(learner, OnlineLearner)
    assert (learner.n_in, learner.n_out) == (3, 2)
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (200, 3))
    Y = np.stack([X[:, 0] + 0.5 * X[:, 1], X[:, 2] - X[:, 0]], axis=1)
    learner.update_many(X[:150], Y[:150])
    for x, y in zip(X[150:], Y[150:], strict=True):
        learner.update(x, y)
    assert learner.predict(X[0]).shape == (2,)
    P = learner.predict_many(X)
    assert P.shape == (200, 2)
    np.testing.assert_allclose(P[7], learner.predict(X[7]), rtol=1e-12, atol=1e-12)
    assert np.mean((P - Y) ** 2) < 0.1 * np.mean(Y**2)  # each has learned the map
    path = tmp_path / f"{kind}.npz"
    learner.save(path)
    back = type(learner).load(path)
    np.testing.assert_array_equal(back.predict_many(X), P)


# Checked by mypy (the project's typed API): each learner class is an OnlineLearner.
_STATIC: tuple[type[OnlineLearner], ...] = (LWPR, ISSGPR, RidgeLearner)
