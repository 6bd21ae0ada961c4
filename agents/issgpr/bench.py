"""Update and prediction time of I-SSGPR on a 9 -> 3 stream (``python -m agents.issgpr.bench``).

The stream is a smooth 9-input, 3-output map (sums of sines and products of inputs, like the
terms of an arm's inverse dynamics) plus noise. The model first learns
``--warm`` points (so the timings are of a model in use); then the stream is timed in
interleaved chunks: ``--chunk`` updates, one at a time, then ``--chunk`` predictions, then
``--chunk`` predictions with variance, and again, so that a change of machine load touches
all three alike. Each call is timed in CPU time of the process (``time.process_time_ns``);
the median and 99th percentile are printed as JSON, in microseconds.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable, Sequence

import numpy as np

from agents.issgpr.model import ISSGPR


def stream(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` rows of a smooth 9 -> 3 map of inputs in [-1, 1], with noise 0.01."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n, 9))
    Y = np.stack(
        [
            np.sin(X[:, 0] + X[:, 1]) + X[:, 3] * X[:, 6] + 0.5 * X[:, 2],
            np.cos(2 * X[:, 1]) * X[:, 4] + X[:, 7] * np.sin(X[:, 0]),
            X[:, 2] ** 2 + X[:, 5] * X[:, 8] + np.sin(X[:, 1] + X[:, 2]),
        ],
        axis=1,
    )
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


def _timed(call: Callable[[int], object], rows: range) -> list[int]:
    out = []
    for t in rows:
        t0 = time.process_time_ns()
        call(t)
        out.append(time.process_time_ns() - t0)
    return out


def measure(n_features: int, n: int, warm: int, chunk: int) -> dict[str, float]:
    """Median and p99 CPU time (microseconds) of update, predict, predict with variance."""
    X, Y = stream(warm + n)
    model = ISSGPR(9, 3, n_features=n_features, lengthscales=0.8, signal_std=1.0, noise_std=0.05)
    model.update_many(X[:warm], Y[:warm])
    times: dict[str, list[int]] = {"update": [], "predict": [], "predict_var": []}
    for start in range(warm, warm + n, chunk):
        rows = range(start, min(start + chunk, warm + n))
        times["update"] += _timed(lambda t: model.update(X[t], Y[t]), rows)
        times["predict"] += _timed(lambda t: model.predict(X[t]), rows)
        times["predict_var"] += _timed(lambda t: model.predict(X[t], return_var=True), rows)
    result: dict[str, float] = {"n_features": n_features, "n_timed": n}
    for name, ns in times.items():
        result[f"{name}_median_us"] = float(np.median(ns)) / 1e3
        result[f"{name}_p99_us"] = float(np.percentile(ns, 99)) / 1e3
    return result


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n-features", type=int, nargs="+", default=[200])
    ap.add_argument("--n", type=int, default=5000, help="timed points (default 5000)")
    ap.add_argument("--warm", type=int, default=1000, help="points learned first")
    ap.add_argument("--chunk", type=int, default=100, help="calls per interleaved chunk")
    args = ap.parse_args(argv)
    for d in args.n_features:
        print(json.dumps(measure(d, args.n, args.warm, args.chunk)))


if __name__ == "__main__":
    main()
