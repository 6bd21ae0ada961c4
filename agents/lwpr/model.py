"""The LWPR learner: per-output sets of locally linear PLS models (receptive fields).

Longer than 400 lines because it is the library's one public class: construction, the per-call
and batch forms of update and predict with their input checks, the prior, save and load.
"""

from __future__ import annotations

import copy as _copy
import json
import os
from typing import Any, Literal, overload

import numpy as np

from agents.lwpr import entry, io, kernels, layout, prior_kernel, state
from agents.lwpr import predict_kernels as pk
from agents.lwpr.params import LWPRParams, metric_arrays, norm_vector
from agents.lwpr.prior import PriorFn, PriorJacobianFn, linearise
from agents.lwpr.validate import check_state

_INITIAL_CAPACITY = 16


class LWPR:
    """Locally Weighted Projection Regression (Vijayakumar, D'Souza & Schaal 2005).

    Each output has its own set of receptive fields (RFs). An RF ``k`` is a local linear model
    (9) fitted by incremental partial least squares with forgetting, weighted by the Gaussian
    (or bisquare) kernel (10) ``w_k = exp(-0.5 (x - c_k)^T D_k (x - c_k))``; the prediction is
    the weighted mean (11) of the local predictions. ``D_k = M_k^T M_k`` is learned by
    stochastic gradient descent (12) on the penalised leave-one-out cost (13). The algorithm,
    the order of its steps and the defaults follow the reference C library (Klanke,
    Vijayakumar & Schaal 2008), with one deliberate difference by default: of two RFs that
    are both activated more than ``w_prune`` the one with the *smaller* receptive field
    (larger trace(D)) is pruned, as the paper says (Section 3); the reference C code prunes
    the larger one (its source marks that line as unchecked). ``prune="larger"`` selects the
    C behaviour.

    An update of an output: every RF with weight above 0.001 updates its means, PLS statistics
    and (``update_D``) its metric, may add a projection, and then ages (forgetting factor
    ``lambda <- tau_lambda*lambda + final_lambda*(1 - tau_lambda)``). If no RF is activated
    more than ``w_gen`` a new one is centred at x: with D, learning rates, offset and number
    of projections of the closest RF if that one is activated more than ``0.1 w_gen`` and
    trustworthy (has seen more than ``2 n_in`` points), else with ``init_D``,
    ``init_alpha``, offset y and two projections. Only trustworthy RFs take part in
    predictions, and a projection is used once it has seen more than ``2 n_in`` points.

    **Prior knowledge** (paper Algorithm 1, eqs. 14-15). With ``prior=f`` (``f(x) -> (n_out,)``)
    a query or update at x that finds, for an output, no RF activated more than ``w_gen``
    first creates an RF centred at x that reproduces the linearisation ``f(x) + J (x' - x)``;
    ``J`` is taken from ``prior_jacobian(x) -> (f(x), J)`` if given, else from the backward
    difference (15) with step ``prior_tol``. That RF has ``n_in`` PLS projections along the
    (normalised) input axes with coefficients equal to the slopes and the sufficient
    statistics of ``prior_weight`` pseudo-points (default ``2 n_in + 1``: just enough to be
    trustworthy, so it predicts at once and data soon dominate). Because of this,
    :meth:`predict` may create RFs; pass ``create=False`` for a query without side effects.

    The numerical work runs in numba kernels (:mod:`agents.lwpr.kernels`) over packed arrays,
    so one ``update`` or ``predict`` is one compiled call. They are compiled once per
    installation (about a minute) and then loaded from numba's cache (well under a second
    per process). A model owns one scratch workspace: do not share it between threads.

    :param n_in: input dimension
    :param n_out: output dimension
    :param prior: known (possibly partial) model of the map, for Algorithm 1
    :param prior_jacobian: returns ``(f(x), df/dx)`` with shape ``(n_out,)``, ``(n_out, n_in)``;
        replaces the numerical linearisation
    :param params: any field of :class:`LWPRParams` (all documented there, with defaults);
        an unknown name raises ``TypeError``, an invalid value ``ValueError``
    """

    def __init__(
        self,
        n_in: int,
        n_out: int,
        *,
        prior: PriorFn | None = None,
        prior_jacobian: PriorJacobianFn | None = None,
        **params: Any,
    ) -> None:
        for name, v in (("n_in", n_in), ("n_out", n_out)):
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise ValueError(f"{name}={v!r} must be a positive integer")
        if prior_jacobian is not None and not callable(prior_jacobian):
            raise ValueError(f"prior_jacobian={prior_jacobian!r} is not callable")
        if prior is not None and not callable(prior):
            raise ValueError(f"prior={prior!r} is not callable")
        p = LWPRParams.from_kwargs(**params)
        p.check()
        self.n_in = int(n_in)
        self.n_out = int(n_out)
        self.params = p
        self.prior = prior
        self.prior_jacobian = prior_jacobian
        self._has_prior = prior is not None or prior_jacobian is not None
        metric = metric_arrays(p.init_D, p.init_alpha, self.n_in, bool(p.diag_only))
        norm_in = norm_vector("norm_in", p.norm_in, self.n_in)
        norm_out = norm_vector("norm_out", p.norm_out, self.n_out)
        self._prior_weight = (
            2.0 * self.n_in + 1.0 if p.prior_weight is None else float(p.prior_weight)
        )
        off = layout.offsets(self.n_in, bool(p.diag_only))
        reals = np.concatenate([p.vector(), norm_in, norm_out, np.zeros(1 + 2 * self.n_in)])
        # the one buffer the kernels take (layout in agents.lwpr.state), with named views
        self._S = state.new_state(self.n_in, self.n_out, off, _INITIAL_CAPACITY, reals, metric)
        self._bind_views()
        entry.compile_entry_points()

    # ------------------------------------------------------------------ properties
    @property
    def num_rfs(self) -> tuple[int, ...]:
        """Number of receptive fields per output."""
        return tuple(int(k) for k in self._counts[0])

    @property
    def n_pruned(self) -> tuple[int, ...]:
        """Number of receptive fields pruned so far, per output."""
        return tuple(int(k) for k in self._counts[1])

    @property
    def n_data(self) -> int:
        """Number of training points seen."""
        return int(self._stats[0])

    def rf_field(self, output: int, name: str) -> np.ndarray:
        """A copy of one field of all RFs of ``output``, e.g. ``"c"``, ``"D"``, ``"beta"``
        (names in :data:`agents.lwpr.layout.FIELDS`), in the normalised spaces."""
        rows = self._F[output, : self._counts[0, output]]
        return layout.unpack(rows, self.n_in, bool(self.params.diag_only))[name]

    def reset_forgetting(self, value: float | None = None) -> None:
        """Set every RF's forgetting factors to ``value`` (default ``init_lambda``), to anneal
        again towards ``final_lambda``, e.g. after motor babbling; raises ``ValueError``
        outside (0, 1]."""
        v = self.params.init_lambda if value is None else value
        if not (isinstance(v, int | float) and 0.0 < v <= 1.0):
            raise ValueError(f"value={value!r} must be a forgetting factor in (0, 1]")
        lo, hi = self._off[layout.FIELD_INDEX["lambda"] : layout.FIELD_INDEX["lambda"] + 2]
        for out in range(self.n_out):
            self._F[out, : self._counts[0, out], lo:hi] = v

    # ------------------------------------------------------------------ learning
    def update(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Learn one point; returns the prediction at ``x`` of the RFs updated by it (as the
        reference library does: each RF's post-update local prediction, weighted (11)).

        Raises ``ValueError`` (leaving the model unchanged) if x or y has the wrong shape or an
        entry that is not finite or beyond :data:`agents.lwpr.kernels.INPUT_LIMIT` (``1e20``),
        raw or normalised: larger values would overflow the model's statistics.
        """
        yp = np.empty(self.n_out)
        if not self._has_prior:
            # one compiled call that checks the shapes and values itself; anything but
            # float64 C-contiguous vectors is refused at dispatch and converted below
            try:
                r = kernels.update(self._S, x, y, yp)
            except TypeError:
                r = kernels.ERR_SHAPE
            if r >= 0:
                if r >= self._F.shape[1]:
                    self._grow()
                return yp
        x = self._vector(x, self.n_in, "x")
        y = self._vector(y, self.n_out, "y")
        if self._has_prior:
            self._check_range(y, self._norm_out, "y")
            self._apply_prior(x)
        r = kernels.update(self._S, x, y, yp)
        if r < 0:
            if r == kernels.ERR_X:
                self._check_range(x, self._norm_in, "x")
            self._check_range(y, self._norm_out, "y")
        if r >= self._F.shape[1]:
            self._grow()
        return yp

    def update_many(self, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """:meth:`update` of every row of ``X`` ``(N, n_in)``, ``Y`` ``(N, n_out)`` in order,
        in one compiled call: the fast path for offline training. Returns the ``(N, n_out)``
        predictions :meth:`update` would have returned; the model ends in the state that
        ``N`` calls of :meth:`update` give.

        All rows are checked first: a wrong shape or a refused value (see :meth:`update`)
        raises ``ValueError`` naming the row, and the model is left unchanged. With a prior
        the rows are learned by :meth:`update` one by one (the prior is Python code).
        """
        X = self._matrix(X, self.n_in, "X")
        Y = self._matrix(Y, self.n_out, "Y")
        if X.shape[0] != Y.shape[0]:
            raise ValueError(f"X has {X.shape[0]} rows but Y has {Y.shape[0]}")
        for name, A, norm, outs in (("X", X, self._norm_in, False), ("Y", Y, self._norm_out, True)):
            t = kernels.first_refused(self._S, A, outs)
            if t < A.shape[0]:
                self._check_range(A[t], norm, f"{name}[{t}]")
        YP = np.empty((X.shape[0], self.n_out))
        if self._has_prior:
            for t in range(X.shape[0]):
                YP[t] = self.update(X[t], Y[t])
            return YP
        t = 0
        while t < X.shape[0]:
            t = kernels.update_many(self._S, X, Y, YP, t)
            if int(self._counts[0].max()) >= self._F.shape[1]:
                self._grow()
        return YP

    # ------------------------------------------------------------------ prediction
    @overload
    def predict(
        self, x: np.ndarray, return_conf: Literal[False] = ..., create: bool = ...
    ) -> np.ndarray: ...

    @overload
    def predict(
        self, x: np.ndarray, return_conf: Literal[True], create: bool = ...
    ) -> tuple[np.ndarray, np.ndarray]: ...

    def predict(
        self, x: np.ndarray, return_conf: bool = False, create: bool = True
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Prediction (11) at ``x``, shape ``(n_out,)``; outputs without an active
        trustworthy RF predict 0 with confidence ``inf`` (the reference library returns 1e20).

        :param return_conf: also return the confidence, the predictive standard deviation of
            the reference library: ``sqrt(sum_k w_k (s2_k + y_k^2) - W y^2) / W`` with
            ``W = sum_k w_k`` and ``s2_k`` the RF's leave-one-out error variance inflated by
            its parameter uncertainty
        :param create: with a prior, apply Algorithm 1 (may create RFs); ``False`` never
            changes the model
        """
        out = np.empty((2 if return_conf else 1, self.n_out))
        r = kernels.ERR_SHAPE
        if not (create and self._has_prior):
            try:  # as in update: one compiled call, other argument types converted below
                r = pk.predict(self._S, x, out)
            except TypeError:
                r = kernels.ERR_SHAPE
        if r < 0:
            x = self._vector(x, self.n_in, "x")
            if create and self._has_prior:
                self._apply_prior(x)
            if pk.predict(self._S, x, out) < 0:
                raise ValueError(f"x has a non-finite entry: {x!r}")
        return (out[0], out[1]) if return_conf else out[0]

    @overload
    def predict_many(
        self, X: np.ndarray, return_conf: Literal[False] = ..., create: bool = ...
    ) -> np.ndarray: ...

    @overload
    def predict_many(
        self, X: np.ndarray, return_conf: Literal[True], create: bool = ...
    ) -> tuple[np.ndarray, np.ndarray]: ...

    def predict_many(
        self, X: np.ndarray, return_conf: bool = False, create: bool = True
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """:meth:`predict` of every row of ``X`` ``(N, n_in)``; returns ``(N, n_out)`` arrays.
        With a prior and ``create``, rows are processed in order, as single queries."""
        X = self._matrix(X, self.n_in, "X")
        if not np.all(np.isfinite(X)):
            raise ValueError("X has a non-finite entry")
        out = np.empty((X.shape[0], 2, self.n_out))
        if create and self._has_prior:
            for t in range(X.shape[0]):
                out[t] = self.predict(X[t], return_conf=True)
        else:
            pk.predict_many(self._S, X, bool(return_conf), out)
        Y = np.ascontiguousarray(out[:, 0])
        return (Y, np.ascontiguousarray(out[:, 1])) if return_conf else Y

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model to ``path`` atomically (temporary name in the same folder, then
        renamed; format in :mod:`agents.lwpr.io`). Prior functions are not saved: pass them
        again to :meth:`load`."""
        arrays = {f"rf_{d}": self._F[d, : self._counts[0, d]] for d in range(self.n_out)}
        arrays.update(
            shape=np.array([self.n_in, self.n_out]), counts=self._counts, stats=self._stats
        )
        io.write(path, arrays, self.params.to_json())

    @classmethod
    def load(
        cls,
        path: str | os.PathLike[str],
        *,
        prior: PriorFn | None = None,
        prior_jacobian: PriorJacobianFn | None = None,
    ) -> LWPR:
        """Read a model written by :meth:`save`.

        Nothing in the file is trusted (:func:`agents.lwpr.io.read`,
        :func:`agents.lwpr.validate.check_state`): a file that is not a valid model of this
        format version raises one ``ValueError`` naming the file and what is wrong.
        """
        arrays, params_json = io.read(path)
        name = os.fspath(path)
        n_in, n_out = (int(v) for v in arrays["shape"])
        try:
            kwargs = json.loads(params_json)
            if not isinstance(kwargs, dict):
                raise TypeError("is not a JSON object")
            model = cls(
                n_in,
                n_out,
                prior=prior,
                prior_jacobian=prior_jacobian,
                **LWPRParams.from_kwargs(**kwargs).__dict__,
            )
        except (
            ValueError,
            TypeError,
            AttributeError,
            KeyError,
            OverflowError,
            RecursionError,
        ) as e:
            raise ValueError(f"{name!r}: 'params' is not valid ({e})") from None
        counts = arrays["counts"]
        rows = [arrays[f"rf_{d}"] for d in range(n_out)]
        check_state(name, n_in, bool(model.params.diag_only), arrays["stats"], rows)
        model._ensure_capacity(int(counts[0].max()) + 1)
        for d, r in enumerate(rows):
            model._F[d, : r.shape[0]] = r
        model._counts[:] = counts
        model._stats[:] = arrays["stats"]
        return model

    def copy(self) -> LWPR:
        """An independent deep copy (prior functions are shared)."""
        new = _copy.copy(self)
        new.params = _copy.deepcopy(self.params)
        new._S = self._S.copy()
        new._bind_views()
        return new

    def __repr__(self) -> str:
        return f"LWPR(n_in={self.n_in}, n_out={self.n_out}, num_rfs={self.num_rfs})"

    # ------------------------------------------------------------------ internals
    @staticmethod
    def _vector(v: Any, size: int, name: str) -> np.ndarray:
        """``v`` as a new float64 vector of length ``size`` (``ValueError`` naming it if its
        shape is wrong)."""
        a = np.array(v, dtype=np.float64)
        if a.shape != (size,):
            raise ValueError(f"{name} has shape {a.shape}, expected ({size},)")
        return a

    @staticmethod
    def _check_range(v: np.ndarray, norm: np.ndarray, name: str) -> None:
        """``ValueError`` naming the first entry of ``v`` that an update refuses."""
        limit = kernels.INPUT_LIMIT
        bad = ~((np.abs(v) <= limit) & (np.abs(v / norm) <= limit))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"{name}[{i}]={float(v[i])!r} is not finite or beyond +-{limit:g} (raw or "
                "normalised); larger values would overflow the model's statistics"
            )

    @staticmethod
    def _matrix(v: Any, width: int, name: str) -> np.ndarray:
        """``v`` as a writeable C-contiguous float64 matrix of ``width`` columns (the type the
        compiled kernels take; ``ValueError`` naming it if its shape is wrong)."""
        a = np.ascontiguousarray(v, dtype=np.float64)
        if not a.flags.writeable:
            a = a.copy()
        if a.ndim != 2 or a.shape[1] != width:
            raise ValueError(f"{name} has shape {a.shape}, expected (N, {width})")
        return a

    def _bind_views(self) -> None:
        """Named views of the state buffer (again after it is replaced)."""
        v = state.views(self._S)
        self._F, self._counts, self._off, self._stats = v.F, v.counts, v.off, v.stats
        self._norm_in, self._norm_out = v.norm_in, v.norm_out

    def _grow(self) -> None:
        self._ensure_capacity(2 * self._F.shape[1])

    def _ensure_capacity(self, cap: int) -> None:
        if cap > self._F.shape[1]:
            self._S = state.grown(self._S, cap)
            self._bind_views()

    def _apply_prior(self, x: np.ndarray) -> None:
        """Algorithm 1: a prior RF at x for every output without an RF activated > w_gen."""
        self._check_range(x, self._norm_in, "x")
        w_max = np.empty(self.n_out)
        pk.max_weights(self._S, x, w_max)
        need = w_max <= self.params.w_gen
        if self.params.max_rfs is not None:
            need &= self._counts[0] < self.params.max_rfs
        if not need.any():
            return
        y0, jac = linearise(x, self.n_out, self.prior, self.prior_jacobian, self.params.prior_tol)
        self._check_range(y0, self._norm_out, "prior value")
        self._check_range(jac.ravel(), np.ones(jac.size), "prior slope")
        xn = x / self._norm_in
        self._ensure_capacity(int(self._counts[0].max()) + 2)
        for d in np.flatnonzero(need):
            slopes = jac[d] * self._norm_in / self._norm_out[d]
            b0 = y0[d] / self._norm_out[d]
            prior_kernel.init_prior_rf(self._S, int(d), xn, b0, slopes, self._prior_weight)
