"""Speed of the LWPR library, optionally side by side with the reference C library.

A case is a model (input and output dimension, settings) and a data stream. Four rates are
measured: updates and predictions, per call (:meth:`LWPR.update` / :meth:`LWPR.predict` from a
Python loop) and in batch (:meth:`LWPR.update_many` / :meth:`LWPR.predict_many`). Given the
module of the reference library's ctypes binding (``reflwpr.py`` of its benchmark folder,
loaded by :func:`load_reference_library`), the same rates of the C library are measured in the
same process on the same data and settings, alternating chunks of calls between the two so
that the load of a shared machine hits both alike: per call through ctypes (``update``,
``predict``) and in batch in its C loops (``train``, ``predict_many``). The C library always
prunes by its own rule (the larger field). Rates are calls per second of process CPU time over
all chunks.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from agents.lwpr.bench.data import load_reference, reference_settings
from agents.lwpr.bench.maps import trajectory_9
from agents.lwpr.model import LWPR

#: Settings the reference C binding understands (the project's others are left out).
_C_SETTINGS = (
    "init_D", "init_alpha", "norm_in", "norm_out", "w_gen", "w_prune", "diag_only", "meta",
    "meta_rate", "update_D", "penalty", "init_lambda", "tau_lambda", "final_lambda",
    "add_threshold",
)  # fmt: skip


@dataclass(frozen=True)
class Case:
    """One benchmark case: a model and its data.

    :param name: label
    :param source: ``"cross2d"`` / ``"cross20d"`` (reference data set, seed 0, in its
        presentation order, queries on its test set) or ``"9-3"`` (:func:`trajectory_9`)
    :param settings: keyword arguments of :class:`LWPR` on top of the source's settings
    """

    name: str
    source: str
    settings: dict[str, Any] = field(default_factory=dict)


#: The benchmark cases: the 2-D cross (41 RFs), the 20-D cross with both pruning rules
#: (~95 RFs), and 9-input, 3-output inverse-dynamics-like models of ~250 and ~1,700 RFs.
CASES: dict[str, Case] = {
    c.name: c
    for c in (
        Case("cross2d", "cross2d"),
        Case("cross20d C rule", "cross20d", {"prune": "larger"}),
        Case("cross20d paper rule", "cross20d", {"prune": "smaller"}),
        Case("9-3 init_D 4", "9-3", {"init_D": 4.0}),
        Case("9-3 init_D 12", "9-3", {"init_D": 12.0}),
    )
}
_SETTINGS_9_3 = {"init_alpha": 250.0, "w_gen": 0.2, "diag_only": True, "meta": False}


def case_data(
    case: Case, data_dir: Path, n_train: int, n_query: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """Training inputs and targets (in presentation order), queries and model settings."""
    if case.source == "9-3":
        X, Y = trajectory_9(n_train + n_query, seed=0)
        settings = _SETTINGS_9_3 | {"norm_out": np.std(Y[:n_train], axis=0).tolist()}
        return X[:n_train], Y[:n_train], X[n_train:], settings | case.settings
    data, info = load_reference(case.source, 0, data_dir)
    order = data["order"].ravel()
    settings = reference_settings(info["settings"]) | case.settings
    return data["X"][order], data["Y"][order], data["Xt"], settings


def load_reference_library(folder: Path) -> ModuleType:
    """The reference library's ctypes binding ``reflwpr.py`` in ``folder`` (an instrument for
    this benchmark only; nothing else imports it)."""
    path = Path(folder) / "reflwpr.py"
    if not path.is_file():
        raise FileNotFoundError(f"no reflwpr.py in {str(folder)!r}")
    spec = importlib.util.spec_from_file_location("reflwpr", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _c_settings(settings: dict[str, Any]) -> dict[str, Any]:
    if str(settings.get("kernel", "gaussian")).lower() != "gaussian":
        raise ValueError("the reference benchmark runs the Gaussian kernel only")
    return {k: v for k, v in settings.items() if k in _C_SETTINGS}


def _alternate(
    runs: list[Callable[[int, int], None]], n: int, chunk: int
) -> tuple[list[float], list[list[float]]]:
    """Run each of ``runs`` on rows ``[lo, hi)`` of consecutive chunks, alternating; returns
    the total CPU seconds of each run and its per-chunk times."""
    times: list[list[float]] = [[] for _ in runs]
    for lo in range(0, n, chunk):
        hi = min(n, lo + chunk)
        for i, run in enumerate(runs):
            c0 = time.process_time()
            run(lo, hi)
            times[i].append(time.process_time() - c0)
    return [float(sum(t)) for t in times], times


RATE_KEYS = (
    ("updates_per_s", "upd/s"),
    ("updates_per_s_batch", "upd/s batch"),
    ("predictions_per_s", "pred/s"),
    ("predictions_per_s_batch", "pred/s batch"),
)


def measure(
    case: Case,
    data_dir: Path,
    ref: ModuleType | None = None,
    n_train: int = 20_000,
    n_query: int = 2_000,
    chunk: int = 1_000,
    passes: int = 3,
) -> dict[str, Any]:
    """Rates of one case: ``project`` (and ``reference`` with ``ref``) per call and in batch,
    updates and predictions, the RF counts after training and, with ``ref``, the ratios
    project / C (``ratio``)."""
    X, Y, Xq, settings = case_data(case, data_dir, n_train, n_query)
    n = X.shape[0]
    per_call = LWPR(X.shape[1], Y.shape[1], **settings)
    batch = LWPR(X.shape[1], Y.shape[1], **settings)
    out: dict[str, Any] = {"case": case.name, "n_train": n, "n_query": Xq.shape[0]}

    def upd(m: LWPR) -> Callable[[int, int], None]:
        def run(lo: int, hi: int) -> None:
            for t in range(lo, hi):
                m.update(X[t], Y[t])

        return run

    def upd_many(m: Any, method: str) -> Callable[[int, int], None]:
        return lambda lo, hi: getattr(m, method)(X[lo:hi], Y[lo:hi])

    def pred(m: Any) -> Callable[[int, int], None]:
        def run(lo: int, hi: int) -> None:
            for t in range(lo, hi):
                m.predict(Xq[t])

        return run

    def pred_many(m: Any) -> Callable[[int, int], None]:
        return lambda lo, hi: m.predict_many(Xq[lo:hi])

    models: list[Any] = [per_call, batch]
    if ref is not None:
        cs = _c_settings(settings)
        models += [ref.RefLWPR(X.shape[1], Y.shape[1], **cs) for _ in range(2)]
    train_runs = [upd(models[0]), upd_many(models[1], "update_many")]
    if ref is not None:
        train_runs += [upd(models[2]), upd_many(models[3], "train")]
    t_train, _ = _alternate(train_runs, n, chunk)
    m = Xq.shape[0]
    query_runs = [pred(models[0]), pred_many(models[0])]
    if ref is not None:
        query_runs += [pred(models[2]), pred_many(models[2])]
    t_query = np.zeros(len(query_runs))
    for _ in range(passes):
        t_query += _alternate(query_runs, m, chunk)[0]
    labels = ["project"] + (["reference"] if ref is not None else [])
    for j, who in enumerate(labels):
        out[who] = {
            "num_rfs": list(models[2 * j].num_rfs),
            "num_rfs_batch": list(models[2 * j + 1].num_rfs),
            "updates_per_s": n / t_train[2 * j],
            "updates_per_s_batch": n / t_train[2 * j + 1],
            "predictions_per_s": passes * m / t_query[2 * j],
            "predictions_per_s_batch": passes * m / t_query[2 * j + 1],
        }
    if ref is not None:
        p, c = out["project"], out["reference"]
        out["ratio"] = {k: p[k] / c[k] for k, _ in RATE_KEYS}
    return out


def speed_table(results: list[dict[str, Any]]) -> str:
    """Markdown table of :func:`measure` results: rates, and ratios project / C if measured."""
    with_ref = all("reference" in r for r in results)
    head = ["case", "RFs"] + [f"project {h}" for _, h in RATE_KEYS]
    if with_ref:
        head += ["C RFs"] + [f"C {h}" for _, h in RATE_KEYS] + [f"ratio {h}" for _, h in RATE_KEYS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in results:
        p = r["project"]
        row = [r["case"], str(sum(p["num_rfs"]))] + [f"{p[k]:,.0f}" for k, _ in RATE_KEYS]
        if with_ref:
            c = r["reference"]
            row += [str(sum(c["num_rfs"]))] + [f"{c[k]:,.0f}" for k, _ in RATE_KEYS]
            row += [f"{r['ratio'][k]:.2f}" for k, _ in RATE_KEYS]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"
