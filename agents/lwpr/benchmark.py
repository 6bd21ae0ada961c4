"""Benchmark helpers: test maps, accuracy (nMSE) and online speed of an LWPR model.

Used by ``scripts/bench_lwpr.py``, ``scripts/lwpr_cross.py`` and the tests.
"""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.lwpr.model import LWPR

REFERENCE_DIR = Path("/work/shared/lwpr_reference")


def smooth_map_9_3(X: np.ndarray) -> np.ndarray:
    """A smooth map of 9 inputs to 3 outputs with the structure of rigid-body inverse dynamics
    ``y = A(a) c + B(a, b) + g(a)`` (inputs ``a, b, c`` = columns 0-2, 3-5, 6-8): a symmetric
    positive definite, trigonometric ``A``, terms quadratic in ``b`` and a trigonometric ``g``.
    A pure test function in numpy, for benchmarks and tests."""
    X = np.atleast_2d(X)
    a1, a2, a3 = X[:, 0], X[:, 1], X[:, 2]
    b1, b2, b3 = X[:, 3], X[:, 4], X[:, 5]
    c1, c2, c3 = X[:, 6], X[:, 7], X[:, 8]
    k2, k3, k23 = np.cos(a2), np.cos(a3), np.cos(a2 + a3)
    s2, s3, s23 = np.sin(a2), np.sin(a3), np.sin(a2 + a3)
    m11 = 3.0 + k2 + 0.4 * k23 + 0.6 * k3
    m12 = 1.2 + 0.5 * k2 + 0.2 * k23 + 0.6 * k3
    m13 = 0.3 + 0.2 * k23 + 0.3 * k3
    m22 = 1.2 + 0.6 * k3
    m23 = 0.3 + 0.3 * k3
    m33 = 0.3
    h12 = 0.5 * s2 + 0.2 * s23
    h3 = 0.2 * s23 + 0.3 * s3
    g123 = np.cos(a1 + a2 + a3)
    g12 = np.cos(a1 + a2)
    y1 = (
        m11 * c1
        + m12 * c2
        + m13 * c3
        - h12 * (2 * b1 * b2 + b2**2)
        - h3 * (2 * b1 * b3 + 2 * b2 * b3 + b3**2)
        + 9.81 * (1.5 * np.cos(a1) + 0.6 * g12 + 0.2 * g123)
        + 0.1 * b1
    )
    y2 = (
        m12 * c1
        + m22 * c2
        + m23 * c3
        + h12 * b1**2
        - 0.3 * s3 * (2 * (b1 + b2) * b3 + b3**2)
        + 9.81 * (0.6 * g12 + 0.2 * g123)
        + 0.1 * b2
    )
    y3 = (
        m13 * c1
        + m23 * c2
        + m33 * c3
        + h3 * b1**2
        + 0.3 * s3 * (b1 + b2) ** 2
        + 9.81 * 0.2 * g123
        + 0.1 * b3
    )
    return np.stack([y1, y2, y3], axis=1)


def nmse(Y: np.ndarray, Yp: np.ndarray) -> np.ndarray:
    """Normalised mean squared error per output: ``mean((Y - Yp)^2) / var(Y)`` (ddof 0)."""
    return np.mean((Y - Yp) ** 2, axis=0) / np.var(Y, axis=0)


@dataclass
class SpeedResult:
    """Rates of one speed run: per second of process CPU time, the median over chunks of calls
    (robust to other processes on a shared machine), and per second of wall-clock time over
    all calls."""

    name: str
    n_in: int
    n_out: int
    n_train: int
    num_rfs: tuple[int, ...]
    updates_per_s: float
    predictions_per_s: float
    predictions_conf_per_s: float
    wall_updates_per_s: float
    wall_predictions_per_s: float
    first_update_s: float


def _rates(chunks: list[Any]) -> tuple[float, float]:
    """Median CPU rate over ``chunks`` (pairs of a call count and a function making those
    calls) and the wall-clock rate over all of them."""
    cpu_rates = []
    calls = 0
    w0 = time.perf_counter()
    for n, run in chunks:
        c0 = time.process_time()
        run()
        cpu_rates.append(n / max(time.process_time() - c0, 1e-9))
        calls += n
    return float(np.median(cpu_rates)), calls / (time.perf_counter() - w0)


def time_online(
    name: str,
    model: LWPR,
    X: np.ndarray,
    Y: np.ndarray,
    Xq: np.ndarray,
    chunk: int = 500,
    passes: int = 5,
) -> SpeedResult:
    """Train ``model`` online on (X, Y), one ``update`` per row (timed in chunks of ``chunk``
    updates), then query every row of ``Xq`` with ``predict``, ``passes`` times, and once more
    with confidence; rates per call."""
    t0 = time.perf_counter()
    model.update(X[0], Y[0])
    first = time.perf_counter() - t0

    def train(lo: int, hi: int) -> Any:
        def run() -> None:
            for t in range(lo, hi):
                model.update(X[t], Y[t])

        return run

    def query(conf: bool) -> None:
        for x in Xq:
            model.predict(x, return_conf=conf)

    bounds = [*range(1, X.shape[0], chunk), X.shape[0]]
    upd, upd_wall = _rates([(hi - lo, train(lo, hi)) for lo, hi in itertools.pairwise(bounds)])
    model.predict(Xq[0])
    pred, pred_wall = _rates([(Xq.shape[0], lambda: query(False))] * passes)
    pred_c, _ = _rates([(Xq.shape[0], lambda: query(True))] * passes)
    return SpeedResult(
        name,
        model.n_in,
        model.n_out,
        X.shape[0],
        model.num_rfs,
        upd,
        pred,
        pred_c,
        upd_wall,
        pred_wall,
        first,
    )


def load_reference(name: str, seed: int) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """A reference data set ``<name>_s<seed>.npz`` and its ``info`` JSON."""
    with np.load(REFERENCE_DIR / f"{name}_s{seed}.npz") as f:
        data = {k: f[k] for k in f.files}
    return data, json.loads(str(data["info"]))


def reference_settings(settings: dict[str, Any]) -> dict[str, Any]:
    """LWPR keyword arguments from the reference library's settings JSON."""
    out: dict[str, Any] = {}
    for k, v in settings.items():
        if k in ("diag_only", "meta", "update_D"):
            out[k] = bool(v)
        elif k == "kernel":
            out[k] = str(v).lower()
        else:
            out[k] = v
    return out


def run_reference(name: str, seed: int, **overrides: Any) -> tuple[LWPR, float, np.ndarray]:
    """Train on a reference data set in its presentation order with its settings (updated by
    ``overrides``). Returns the model, the test nMSE and the per-update predictions."""
    data, info = load_reference(name, seed)
    X, Y = data["X"], data["Y"]
    settings = reference_settings(info["settings"]) | overrides
    model = LWPR(X.shape[1], Y.shape[1], **settings)
    order = data["order"].ravel()
    yp = np.empty((order.size, Y.shape[1]))
    for t, i in enumerate(order):
        yp[t] = model.update(X[i], Y[i])
    err = float(nmse(data["Yt"], model.predict_many(data["Xt"]))[0])
    return model, err, yp


def trajectory_9(n: int, seed: int = 0, dt: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Inputs along a smooth trajectory, as an arm's ``(q, qd, qdd)`` in online learning: each
    of the first three coordinates is a sum of three random sinusoids, the next three and last
    three its first and second time derivatives; targets from :func:`smooth_map_9_3`."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    amp = rng.uniform(0.2, 0.5, (3, 3))
    om = rng.uniform(0.3, 1.5, (3, 3))
    phase = rng.uniform(0.0, 2.0 * np.pi, (3, 3))
    arg = om[None] * t[:, None, None] + phase[None]
    q = (amp * np.sin(arg)).sum(axis=2)
    qd = (amp * om * np.cos(arg)).sum(axis=2)
    qdd = (-amp * om**2 * np.sin(arg)).sum(axis=2)
    X = np.hstack([q, qd, qdd])
    return X, smooth_map_9_3(X)
