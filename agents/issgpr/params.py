"""Hyperparameters of an I-SSGPR model, their checks, and the random frequencies they imply.

The model (Gijsberts & Metta, Neural Networks 41, 2013) approximates a Gaussian
process with the squared-exponential kernel
``k(x, x') = signal_std^2 exp(-0.5 sum_j ((x_j - x'_j) / lengthscales_j)^2)`` by ``D``
random Fourier frequencies (Rahimi & Recht 2007; Lázaro-Gredilla et al. 2010, sparse spectrum
GP): ``Omega = E / lengthscales`` with ``E`` a ``(D, n_in)`` matrix of standard normal draws.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: Largest number of frequencies ``D`` (the model holds a ``2D x 2D`` factor: 512 MB at 4096).
MAX_FEATURES = 4096


def _positive(name: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
        raise TypeError(f"{name}={v!r} must be a real number")
    f = float(v)
    if not (math.isfinite(f) and f > 0.0):
        raise ValueError(f"{name}={v!r} must be positive and finite")
    return f


def _int_in(name: str, v: Any, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer):
        raise TypeError(f"{name}={v!r} must be an integer")
    if not lo <= int(v) <= hi:
        raise ValueError(f"{name}={v!r} must be in [{lo}, {hi}]")
    return int(v)


@dataclasses.dataclass(frozen=True)
class ISSGPRParams:
    """Settings of :class:`agents.issgpr.ISSGPR` (checked by :meth:`make`).

    :param n_features: number ``D`` of random frequencies (the model has ``2D`` features)
    :param lengthscales: one length scale per input, in the input's units
    :param signal_std: standard deviation of the approximated GP's prior on the function
    :param noise_std: standard deviation of the observation noise; also the prior
        regulariser of the weights (``noise_std^2 I`` in the normal equations)
    :param seed: seed of the standard normal draws ``E`` of the frequencies
    :param forgetting: factor ``lambda`` in (0, 1] by which the statistics are discounted
        at every update (1: no forgetting; the exact form is in :class:`agents.issgpr.ISSGPR`)
    """

    n_features: int
    lengthscales: tuple[float, ...]
    signal_std: float
    noise_std: float
    seed: int = 0
    forgetting: float = 1.0

    @classmethod
    def make(
        cls,
        n_in: int,
        *,
        n_features: Any,
        lengthscales: Any,
        signal_std: Any,
        noise_std: Any,
        seed: Any = 0,
        forgetting: Any = 1.0,
    ) -> ISSGPRParams:
        """Checked parameters for ``n_in`` inputs; a scalar length scale applies to every
        input. Raises ``TypeError`` for a value of the wrong type, ``ValueError`` for one out
        of range, naming it."""
        ls = lengthscales_vector(lengthscales, n_in)
        lam = _positive("forgetting", forgetting)
        if lam > 1.0:
            raise ValueError(f"forgetting={forgetting!r} must be in (0, 1]")
        return cls(
            n_features=_int_in("n_features", n_features, 1, MAX_FEATURES),
            lengthscales=ls,
            signal_std=_positive("signal_std", signal_std),
            noise_std=_positive("noise_std", noise_std),
            seed=_int_in("seed", seed, 0, 2**63 - 1),
            forgetting=lam,
        )

    def kwargs(self) -> dict[str, Any]:
        """The keyword arguments of :class:`agents.issgpr.ISSGPR` these parameters give."""
        d = dataclasses.asdict(self)
        d["lengthscales"] = list(self.lengthscales)
        return d

    def to_json(self) -> str:
        return json.dumps(self.kwargs())

    @classmethod
    def from_json(cls, text: str, n_in: int) -> ISSGPRParams:
        """Parameters from :meth:`to_json`'s text; ``ValueError`` for anything else."""
        try:
            d = json.loads(text)
            if not isinstance(d, dict) or set(d) != {f.name for f in dataclasses.fields(cls)}:
                raise ValueError(f"is not an object with exactly the fields of {cls.__name__}")
            return cls.make(n_in, **d)
        except (TypeError, ValueError, RecursionError) as err:
            raise ValueError(f"'params' is not valid ({err})") from None


def lengthscales_vector(v: Any, n_in: int) -> tuple[float, ...]:
    """``v`` (a scalar or ``n_in`` values) as ``n_in`` checked positive length scales."""
    if isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool):
        return (_positive("lengthscales", v),) * n_in
    if not isinstance(v, Sequence | np.ndarray) or isinstance(v, str):
        raise TypeError(f"lengthscales={v!r} must be a number or a sequence of {n_in} numbers")
    if len(v) != n_in:
        raise ValueError(f"lengthscales={v!r} has {len(v)} entries, expected {n_in}")
    return tuple(_positive(f"lengthscales[{j}]", e) for j, e in enumerate(v))


def base_draws(n_in: int, n_features: int, seed: int) -> np.ndarray:
    """The ``(n_features, n_in)`` standard normal draws ``E`` of the frequencies."""
    return np.random.default_rng(seed).standard_normal((n_features, n_in))


def frequencies(p: ISSGPRParams, n_in: int) -> np.ndarray:
    """``Omega = E / lengthscales``, ``(n_features, n_in)``, C-contiguous."""
    E = base_draws(n_in, p.n_features, p.seed)
    return np.ascontiguousarray(E / np.asarray(p.lengthscales))
