"""Shared fixtures of the LWPR tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from agents.lwpr import LWPR

StateFn = Callable[[LWPR], dict[str, np.ndarray]]

#: The reference data and the files of earlier versions, kept in the repository.
DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "lwpr"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The repository's LWPR test data; the test fails (not skips) if it is missing."""
    if not (DATA_DIR / "cross2d_s0.npz").is_file():
        pytest.fail(f"LWPR test data missing from {DATA_DIR}")
    return DATA_DIR


@pytest.fixture
def state_of(tmp_path: Path) -> StateFn:
    """Returns a function giving everything :meth:`LWPR.save` writes, as arrays."""
    counter = iter(range(10**6))

    def state(model: LWPR) -> dict[str, np.ndarray]:
        path = tmp_path / f"state{next(counter)}.npz"
        model.save(path)
        with np.load(path, allow_pickle=False) as f:
            return {k: f[k] for k in f.files}

    return state


def assert_same_state(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    """Two saved states are identical, array by array."""
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.fixture
def same_state() -> Callable[[dict[str, np.ndarray], dict[str, np.ndarray]], None]:
    return assert_same_state
