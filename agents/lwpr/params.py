"""Parameters of an LWPR model, with the reference library's defaults.

Defaults follow the LWPR C library (Klanke, Vijayakumar & Schaal, JMLR 2008, ``lwpr_init_model``);
the meaning of each parameter follows Vijayakumar, D'Souza & Schaal (2005) and the paper's
Section 3 (eqs. 10-13) and Section 4 (Algorithm 1, eqs. 14-15).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.lwpr import rf

ArrayLike = float | Sequence[float] | Sequence[Sequence[float]] | np.ndarray

KERNELS = {"gaussian": rf.KERNEL_GAUSSIAN, "bisquare": rf.KERNEL_BISQUARE}


@dataclasses.dataclass
class LWPRParams:
    """Settings of :class:`agents.lwpr.LWPR` (all keyword arguments of its constructor).

    :param init_D: initial distance metric D of a new receptive field (10): a scalar
        (``init_D * I``), a vector (diagonal) or a symmetric positive definite matrix, in the
        normalised input space (default ``25.0``)
    :param init_alpha: initial learning rate of the distance-metric gradient step (12), scalar
        or ``n_in x n_in`` matrix (default ``50.0``)
    :param diag_only: learn only the diagonal of D (default ``True``)
    :param update_D: learn D at all (default ``True``)
    :param meta: adapt the learning rates by meta learning (incremental delta-bar-delta)
        (default ``False``)
    :param meta_rate: learning rate of the meta learning (default ``250.0``)
    :param penalty: penalty gamma of the cost (13) on large D (default ``1e-06``)
    :param w_gen: a new RF is created when no RF is activated more than this (default ``0.1``)
    :param w_prune: of two RFs both activated more than this, one is pruned (see ``prune``)
        (default ``1.0``)
    :param prune: which of the two is pruned: ``"smaller"``, the smaller receptive field
        (larger trace(D)), as the paper (Section 3) and the reference Matlab code say, or
        ``"larger"``, the larger field, as the reference C code does (its source marks the
        line as unchecked) (default ``'smaller'``)
    :param init_lambda: initial forgetting factor of the PLS statistics (default ``0.999``)
    :param final_lambda: final forgetting factor (default ``0.99999``)
    :param tau_lambda: annealing rate, ``lambda <- tau*lambda + final*(1-tau)`` per point
        (default ``0.9999``)
    :param init_S2: initial sum of squared projections of a new PLS projection
        (default ``1e-10``)
    :param add_threshold: a PLS projection is added when the leave-one-out error of the last
        one falls below this fraction of the one before (default ``0.5``)
    :param kernel: ``"gaussian"`` (10) or ``"bisquare"`` (default ``'gaussian'``)
    :param norm_in: input normalisation, x is divided by it; scalar or ``n_in`` vector
        (default ``1.0``)
    :param norm_out: output normalisation; scalar or ``n_out`` vector (default ``1.0``)
    :param cutoff: RFs activated at most this much are left out of predictions (11)
        (default ``0.001``)
    :param max_rfs: most RFs per output; once reached no RF is created, the existing ones
        (the closest included) keep learning. ``None``: unlimited (default ``None``)
    :param prior_tol: perturbation of the numerical linearisation (15) of the prior
        (default ``1e-05``)
    :param prior_weight: number of pseudo-points the linearised prior of a new RF counts
        for; ``None``: ``2 n_in + 1``, just enough for the RF to predict at once
        (default ``None``)
    """

    init_D: ArrayLike = 25.0
    init_alpha: ArrayLike = 50.0
    diag_only: bool = True
    update_D: bool = True
    meta: bool = False
    meta_rate: float = 250.0
    penalty: float = 1e-6
    w_gen: float = 0.1
    w_prune: float = 1.0
    prune: str = "smaller"
    init_lambda: float = 0.999
    final_lambda: float = 0.99999
    tau_lambda: float = 0.9999
    init_S2: float = 1e-10
    add_threshold: float = 0.5
    kernel: str = "gaussian"
    norm_in: ArrayLike = 1.0
    norm_out: ArrayLike = 1.0
    cutoff: float = 0.001
    max_rfs: int | None = None
    prior_tol: float = 1e-5
    prior_weight: float | None = None

    @classmethod
    def names(cls) -> list[str]:
        """Names of all parameters."""
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> LWPRParams:
        """Build from keyword arguments; an unknown name raises ``TypeError`` listing the valid
        ones."""
        unknown = sorted(set(kwargs) - set(cls.names()))
        if unknown:
            raise TypeError(f"unknown LWPR parameter(s) {unknown}; valid: {cls.names()}")
        return cls(**kwargs)

    def check(self) -> None:
        """Raise ``ValueError`` naming the first invalid value."""
        for name in ("meta_rate", "init_S2", "prior_tol", "cutoff"):
            _require(name, getattr(self, name), lambda v: v > 0, "> 0")
        _require("penalty", self.penalty, lambda v: v >= 0, ">= 0")
        _require("w_gen", self.w_gen, lambda v: 0 < v < 1, "in (0, 1)")
        _require("w_prune", self.w_prune, lambda v: v > 0, "> 0")
        for name in ("init_lambda", "final_lambda", "tau_lambda"):
            _require(name, getattr(self, name), lambda v: 0 < v <= 1, "in (0, 1]")
        _require("add_threshold", self.add_threshold, lambda v: v > 0, "> 0")
        if self.prune not in ("smaller", "larger"):
            raise ValueError(f"prune={self.prune!r} must be 'smaller' or 'larger'")
        if not isinstance(self.kernel, str) or self.kernel.lower() not in KERNELS:
            raise ValueError(f"kernel={self.kernel!r} is not one of {sorted(KERNELS)}")
        if self.max_rfs is not None and (int(self.max_rfs) != self.max_rfs or self.max_rfs < 1):
            raise ValueError(f"max_rfs={self.max_rfs!r} must be None or a positive integer")
        if self.prior_weight is not None:
            _require("prior_weight", self.prior_weight, lambda v: v > 0, "> 0")
        for name in ("diag_only", "update_D", "meta"):
            if not isinstance(getattr(self, name), bool | np.bool_ | int):
                raise ValueError(f"{name}={getattr(self, name)!r} must be a bool")

    def vector(self) -> np.ndarray:
        """The numeric parameter vector the kernels read (slots ``PRM_*`` of ``rf``)."""
        v = np.zeros(rf.N_PRM)
        v[rf.PRM_W_GEN] = self.w_gen
        v[rf.PRM_W_PRUNE] = self.w_prune
        v[rf.PRM_PENALTY] = self.penalty
        v[rf.PRM_META_RATE] = self.meta_rate
        v[rf.PRM_INIT_LAMBDA] = self.init_lambda
        v[rf.PRM_FINAL_LAMBDA] = self.final_lambda
        v[rf.PRM_TAU_LAMBDA] = self.tau_lambda
        v[rf.PRM_INIT_S2] = self.init_S2
        v[rf.PRM_ADD_THRESHOLD] = self.add_threshold
        v[rf.PRM_DIAG_ONLY] = float(bool(self.diag_only))
        v[rf.PRM_META] = float(bool(self.meta))
        v[rf.PRM_UPDATE_D] = float(bool(self.update_D))
        v[rf.PRM_KERNEL] = KERNELS[self.kernel.lower()]
        v[rf.PRM_MAX_RFS] = -1.0 if self.max_rfs is None else float(self.max_rfs)
        v[rf.PRM_PRUNE_LARGER] = float(self.prune == "larger")
        v[rf.PRM_CUTOFF] = self.cutoff
        v[rf.PRM_Q_UPDATE] = rf.q_limit(min(rf.UPDATE_CUTOFF, 0.1 * self.w_gen))
        v[rf.PRM_Q_PREDICT] = rf.q_limit(self.cutoff)
        v[rf.PRM_Q_GEN] = rf.q_limit(self.w_gen)
        return v

    def to_json(self) -> str:
        """JSON text of all parameters (arrays as nested lists)."""
        d = {
            k: (np.asarray(v).tolist() if isinstance(v, np.ndarray | list | tuple) else v)
            for k, v in dataclasses.asdict(self).items()
        }
        return json.dumps(d)

    @classmethod
    def from_json(cls, text: str) -> LWPRParams:
        """Inverse of :meth:`to_json`."""
        return cls.from_kwargs(**json.loads(text))


def _require(name: str, value: Any, ok: Any, what: str) -> None:
    try:
        good = math.isfinite(float(value)) and bool(ok(float(value)))
    except (TypeError, ValueError):
        good = False
    if not good:
        raise ValueError(f"{name}={value!r} must be finite and {what}")


def metric_arrays(init_D: ArrayLike, init_alpha: ArrayLike, n: int, diag_only: bool) -> np.ndarray:
    """(D, M, alpha) of a new RF, flattened, shape ``(3, n*n)``, or their diagonals, shape
    ``(3, n)``, if ``diag_only``; ``D = M^T M`` with M upper triangular (Cholesky factor)."""
    d = np.asarray(init_D, dtype=np.float64)
    if d.ndim == 0:
        d = np.eye(n) * float(d)
    elif d.ndim == 1 and d.shape == (n,):
        d = np.diag(d)
    if d.shape != (n, n) or not np.all(np.isfinite(d)) or not np.allclose(d, d.T):
        raise ValueError(
            f"init_D={init_D!r} must be a scalar, an {n}-vector or a symmetric {n}x{n} matrix"
        )
    if diag_only and np.any(d != np.diag(np.diag(d))):
        raise ValueError(f"init_D={init_D!r} must be diagonal when diag_only is set")
    try:
        m = np.linalg.cholesky(d).T
    except np.linalg.LinAlgError:
        raise ValueError(f"init_D={init_D!r} is not positive definite") from None
    a = np.asarray(init_alpha, dtype=np.float64)
    if a.ndim == 0:
        a = np.full((n, n), float(a))
    if a.shape != (n, n) or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f"init_alpha={init_alpha!r} must be a positive scalar or {n}x{n} matrix")
    if diag_only:
        return np.stack([np.diag(d), np.diag(m), np.diag(a)])
    return np.stack([d.ravel(), m.ravel(), a.ravel()])


def norm_vector(name: str, value: ArrayLike, size: int) -> np.ndarray:
    """A normalisation vector of length ``size`` (a scalar is broadcast)."""
    v = np.asarray(value, dtype=np.float64)
    if v.ndim == 0:
        v = np.full(size, float(v))
    if v.shape != (size,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise ValueError(f"{name}={value!r} must be a positive scalar or {size}-vector")
    return v.copy()
