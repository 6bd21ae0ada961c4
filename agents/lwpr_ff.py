"""LWPR feedforward control: a learned inverse-dynamics map plus PD feedback (paper Sec. 4-5).

The feedforward of eq. (3) comes from an LWPR model of the map (16)
``(q, qd, qdd) -> v_m`` evaluated on the desired trajectory, instead of the nominal model of
eq. (5). The model learns online from what the arm did: every ``update_every``-th control
period (10: the paper's 100 Hz) it is updated with the measured angles, the filtered measured
velocity and the desired acceleration as input and the applied (clipped) volts as output.

The applied volts include the PD feedback, so the map absorbs the feedback's contribution:
the feedforward for a state becomes the total command that was needed there, and the
feedback's share shrinks cycle by cycle (the paper's design, kept here).

Initialisations (option ``init``, paper Sec. 5.3):

========= ================================================================================
``rbd``    Algorithm 1 with the full nominal model in volts as the prior; slopes (14) from
           Pinocchio's analytic derivatives, or the perturbation (15) with
           ``prior_derivatives="numeric"``
``gravity`` Algorithm 1 with the nominal gravity volts ``R/(N Kt) G(q)`` only
``mb``     trained on a motor-babbling data set (``babble_data``: a
           :class:`agents.babbling.BabblingData` or its file) before the run, no prior
``none``   an empty model, no prior
``load``   a model saved by :meth:`LWPRFFAgent.save` (``model_path``), with its prior
========= ================================================================================
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agents.babbling import BabblingData
from agents.base import Agent, ControlSpec, Obs, Volts, check_vector, register_agent, split_obs
from agents.files import atomic_write_json
from agents.filters import CUTOFF_HZ_DEFAULT, VelocityFilter
from agents.lwpr import LWPR, LWPRParams
from agents.model import RigidBodyModel
from agents.nominal import nominal_model
from agents.pd import KD_DEFAULT, KP_DEFAULT, Feedback
from crs_gym.datafile import field_str, read_json

Array = NDArray[np.float64]

INITS = ("rbd", "gravity", "mb", "none", "load")
PRIOR_DERIVATIVES = ("analytic", "numeric")

#: Input normalisation of ``x = (q, qd, qdd_d)`` (rad, rad/s, rad/s^2). On the figure-8 at
#: Tc = 8 s the peak-to-peak ranges are: joint angles 0.4, 0.6, 1.0 rad; speeds 0.6, 0.6,
#: 1.0 rad/s; accelerations 1.0, 0.6, 1.0 rad/s^2. One value, 0.5, is within a factor of two of
#: each, so one normalised unit is a comparable fraction of the task in every input.
NORM_IN_DEFAULT = (0.5,) * 9
#: LWPR hyper-parameters (:class:`agents.lwpr.LWPRParams`) this agent sets; every other one
#: keeps the reference C library's default, and the option ``lwpr={...}`` overrides any. Both
#: are scales of the task, taken from the paper's configuration and no learning result: the
#: inputs as above, and ``norm_out`` 5 V, the size of the volts the nominal model needs on the
#: paper's figure-8 (gravity and back-EMF, up to about 10 V). The receptive fields' initial
#: size, creation threshold and learning rate (``init_D``, ``w_gen``, ``init_alpha``) are the
#: library's: the paper does not give them. (Until version 0.1 this agent set ``init_D`` 4,
#: ``w_gen`` 0.2 and ``init_alpha`` 10 without such a source; ``crs-gym sensitivity`` runs
#: those as a variant.)
LWPR_DEFAULTS: dict[str, Any] = {
    "norm_in": list(NORM_IN_DEFAULT),
    "norm_out": 5.0,
}
#: Where each LWPR-FF setting comes from: the paper, the reference library's default, or a
#: reason from the paper's configuration that uses no learning result. The README's settings
#: table is this (``tests/test_lwpr_ff.py`` checks the two and the code agree). LWPR parameters
#: not named here are the library's defaults.
SETTING_SOURCES: dict[str, str] = {
    "inputs": "paper, eq. (16): (q, q̇, q̈_d) -> v_m, with q the encoder reading and q̇ its "
    "filtered derivative (what the arm measures), q̈_d the desired acceleration",
    "update_every": "paper, Sec. 5.1: updates at 100 Hz, every 10th 1 ms sample",
    "babble_points": "paper, Sec. 5.3: 50,000 motor-babbling points (the full reproduction)",
    "norm_in": "configuration: within a factor of two of each input's peak-to-peak range on "
    "the paper's figure-8 at Tc = 8 s",
    "norm_out": "configuration: the size of the volts the nominal model needs on the figure-8",
    "kp": "the FF controller's gains, fitted with the plant to Table 1",
    "kd": "the FF controller's damping (a fixed controller's setting; agents/pd.py says why)",
    "cutoff_hz": "configuration: passes the figure-8's motion (< 1 Hz), damps the "
    "one-count-per-ms differentiation noise (as CT's filter, Sec. 5.3)",
    "learn_from_s": "reference library: learns from every point it is given",
    "prior_derivatives": "paper, eq. (14) exactly (eq. 15's perturbation with tol 1e-5 "
    "approximates it; `numeric` runs eq. 15)",
    "prior_weight": "Algorithm 1: the fewest pseudo-points (2 n_in + 1) that determine a new "
    "RF's linear model",
    "reset_lambda": "reference library: forgetting factors are never reset",
    "init_D": "reference library default (the paper gives none)",
    "init_alpha": "reference library default (the paper gives none)",
    "w_gen": "reference library default (the paper gives none)",
}


def _prior(kind: str, derivatives: str, model: RigidBodyModel) -> tuple[Any, Any]:
    """``(prior, prior_jacobian)`` for :class:`LWPR` (Algorithm 1): the nominal model in volts
    (``rbd``) or its gravity term (``gravity``); ``(None, None)`` for no prior."""
    if kind not in ("rbd", "gravity"):
        return None, None
    n = model.n_joints

    if kind == "rbd":

        def prior(x: Array) -> Array:
            return model.volts(x[:n], x[n : 2 * n], x[2 * n :])

        def prior_jacobian(x: Array) -> tuple[Array, Array]:
            return model.volts_derivatives(x[:n], x[n : 2 * n], x[2 * n :])

    else:

        def prior(x: Array) -> Array:
            return model.gravity_volts(x[:n])

        def prior_jacobian(x: Array) -> tuple[Array, Array]:
            return model.gravity_volts_derivatives(x[:n])

    return prior, (prior_jacobian if derivatives == "analytic" else None)


def _choice(name: str, value: str, valid: tuple[str, ...]) -> str:
    if value not in valid:
        raise ValueError(f"{name}={value!r} must be one of {list(valid)}")
    return value


@register_agent
class LWPRFFAgent(Agent):
    """``u = u_FF + u_FB`` (3) with ``u_FF = f_LWPR(q_d, qd_d, qdd_d)`` (16) and PD (4).

    Trains online (every ``update_every``-th period) on ``(q, qd_f, qdd_d) -> u`` with ``q``
    the measured angles, ``qd_f`` the Butterworth-filtered measured velocity
    (:class:`agents.filters.VelocityFilter`) and ``u`` the applied, clipped command. Call
    :meth:`observe` after :meth:`act` with the same observation (it uses the ``qd_f`` that
    :meth:`act` computed).

    :param init: ``"rbd"``, ``"gravity"``, ``"mb"``, ``"none"`` or ``"load"`` (module docs).
    :param kp: proportional gain(s) (V/rad), as FF.
    :param kd: derivative gain(s) on the velocity error (V s/rad), as FF.
    :param update_every: control periods per model update (10: 100 Hz, the paper's; 1: every
        sample).
    :param cutoff_hz: cutoff of the velocity filter for the training inputs (Hz).
    :param learn_from_s: time after :meth:`reset` before the first update (s): 0 learns from
        the start, through the env's lead-in (the paper does not say); the lead-in's length
        learns on the cycles only.
    :param prior_derivatives: ``"analytic"`` (Pinocchio) or ``"numeric"`` (eq. 15) slopes of
        the prior for ``rbd`` and ``gravity``.
    :param lwpr: overrides of :data:`LWPR_DEFAULTS` (any :class:`agents.lwpr.LWPRParams`
        field); not with ``init="load"``, whose model keeps its own.
    :param model_path: the model file for ``init="load"``.
    :param reset_lambda: with ``init="mb"``, set every RF's forgetting factor back to
        ``init_lambda`` after babbling (:meth:`agents.lwpr.LWPR.reset_forgetting`); off by
        default, as the reference library's learner does nothing of the kind.
    :param babble_data: the motor-babbling data set for ``init="mb"``, a
        :class:`agents.babbling.BabblingData` or the path of its ``.npz`` (collect one with
        ``crs-gym babble`` or :func:`agents.experiments.babbling.collect_babbling`).
    """

    name = "lwpr-ff"

    def __init__(
        self,
        spec: ControlSpec,
        init: str = "rbd",
        kp: ArrayLike = KP_DEFAULT,
        kd: ArrayLike = KD_DEFAULT,
        update_every: int = 10,
        cutoff_hz: float = CUTOFF_HZ_DEFAULT,
        learn_from_s: float = 0.0,
        prior_derivatives: str = "analytic",
        lwpr: dict[str, Any] | None = None,
        model_path: str | None = None,
        babble_data: str | os.PathLike[str] | BabblingData | None = None,
        reset_lambda: bool = False,
    ) -> None:
        super().__init__(spec)
        if not (isinstance(update_every, int | np.integer) and update_every >= 1):
            raise ValueError(f"update_every={update_every!r} must be an int >= 1")
        if not (isinstance(learn_from_s, int | float) and 0.0 <= learn_from_s < np.inf):
            raise ValueError(f"learn_from_s={learn_from_s!r} must be a finite time >= 0 (s)")
        self.init = _choice("init", init, INITS)
        self.prior_derivatives = _choice("prior_derivatives", prior_derivatives, PRIOR_DERIVATIVES)
        if init == "load" and model_path is None:
            raise ValueError("init='load' needs model_path")
        if init == "load" and lwpr:
            raise ValueError("lwpr options do not apply to init='load': the file has its own")
        if init == "mb" and babble_data is None:
            raise ValueError(
                "init='mb' needs babble_data (a BabblingData or its .npz): collect it first "
                "with `crs-gym babble` or agents.experiments.babbling.collect_babbling"
            )
        if init != "mb" and babble_data is not None:
            raise ValueError(f"babble_data is only used with init='mb', not init={init!r}")
        if not isinstance(reset_lambda, bool | np.bool_):
            raise ValueError(f"reset_lambda={reset_lambda!r} must be True or False")
        if reset_lambda and init != "mb":
            raise ValueError(f"reset_lambda applies to init='mb' only, not init={init!r}")
        self.reset_lambda = bool(reset_lambda)
        self.feedback = Feedback(kp, kd, spec.n_joints, damp_on_velocity=False)
        self.velocity = VelocityFilter(cutoff_hz, spec.dt, spec.n_joints)
        self.update_every = int(update_every)
        self.cutoff_hz = float(cutoff_hz)
        self.learn_from_s = float(learn_from_s)
        self._first_update = int(np.ceil(self.learn_from_s / spec.dt - 1e-9))
        self.lwpr_options = dict(lwpr or {})
        self.model_path = model_path
        babbling = None
        if babble_data is not None:
            babbling = (
                babble_data
                if isinstance(babble_data, BabblingData)
                else BabblingData.load(babble_data)
            )
        #: SHA-256 of the babbling points the model was trained on (None: no babbling).
        self.babble_digest = None if babbling is None else babbling.digest
        # The config names a data set by its file, or by its hash when it was given in memory.
        self._babble_config = {}
        if babbling is not None:
            self._babble_config["babble_data"] = (
                f"sha256:{self.babble_digest}"
                if babble_data is babbling
                else os.fspath(babble_data)  # type: ignore[arg-type]
            )
        self.nominal = nominal_model()
        self.prior_kind = self._read_prior_kind() if init == "load" else init
        prior, prior_jacobian = _prior(self.prior_kind, self.prior_derivatives, self.nominal)
        n = spec.n_joints
        if init == "load":
            self.lwpr = LWPR.load(model_path, prior=prior, prior_jacobian=prior_jacobian)
        else:
            unknown = sorted(set(self.lwpr_options) - set(LWPRParams.names()))
            if unknown:
                raise ValueError(
                    f"unknown lwpr option(s) {unknown}; valid: {sorted(LWPRParams.names())}"
                )
            params = {**LWPR_DEFAULTS, **self.lwpr_options}
            self.lwpr = LWPR(3 * n, n, prior=prior, prior_jacobian=prior_jacobian, **params)
        if babbling is not None:
            self.train(babbling)
            if self.reset_lambda:
                self.lwpr.reset_forgetting()
        self._k = 0
        self._qd_f = np.zeros(n)

    # ------------------------------------------------------------------ config and state
    @property
    def config(self) -> dict[str, Any]:
        """All options (JSON-serialisable)."""
        return {
            "init": self.init,
            **self.feedback.config(),
            "update_every": self.update_every,
            "cutoff_hz": self.cutoff_hz,
            "learn_from_s": self.learn_from_s,
            "prior_derivatives": self.prior_derivatives,
            "lwpr": self.lwpr_options,
            "model_path": self.model_path,
            "reset_lambda": self.reset_lambda,
            **self._babble_config,
        }

    @property
    def num_rfs(self) -> tuple[int, ...]:
        """Receptive fields per output (joint)."""
        return self.lwpr.num_rfs

    def train(self, data: BabblingData) -> None:
        """Update the model with every point of ``data``, in order (the ``mb`` initialisation),
        in one compiled call (:meth:`agents.lwpr.LWPR.update_many`).

        :param data: training points of the map (16).
        """
        self.lwpr.update_many(data.X, data.Y)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the learned model to ``path`` and its prior kind to ``path + ".json"``.

        ``LWPRFFAgent.load(path, spec)`` continues with the same predictions.

        :param path: the model file (``.npz``).
        """
        self.lwpr.save(path)
        atomic_write_json(
            f"{os.fspath(path)}.json", {"prior": self.prior_kind, "saved_from": self.config}
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str], spec: ControlSpec, **options: Any) -> LWPRFFAgent:
        """An agent continuing a model saved by :meth:`save` (``init="load"``).

        :param path: the model file.
        :param spec: the control period and supply.
        :param options: further options (gains, ``update_every``, ``cutoff_hz``, ...).
        """
        return cls(spec, init="load", model_path=os.fspath(path), **options)

    def _read_prior_kind(self) -> str:
        meta = Path(f"{self.model_path}.json")
        if not meta.exists():
            raise ValueError(f"{meta} is missing: save models with LWPRFFAgent.save")
        return _choice(
            "prior", field_str(str(meta), read_json(meta, "model metadata"), "prior"), INITS[:4]
        )

    # ------------------------------------------------------------------ control loop
    def reset(self, obs: Obs) -> None:
        """Restart the velocity filter and the update phase; the model carries over."""
        self._k = 0
        self.velocity.reset(split_obs(obs))

    def act(self, obs: Obs) -> Volts:
        """Eq. (3) with the learned feedforward (16) at the desired state."""
        parts = split_obs(obs)
        self._qd_f = self.velocity(parts)
        u_ff = self.lwpr.predict(np.concatenate([parts["q_d"], parts["qd_d"], parts["qdd_d"]]))
        return self.clip(u_ff + self.feedback(parts))

    def observe(self, obs: Obs, action: Volts, reward: float, next_obs: Obs) -> None:
        """Every ``update_every``-th period from ``learn_from_s`` on: learn ``(q, qd_f, qdd_d) ->
        applied volts``."""
        parts = split_obs(obs)
        volts = check_vector(action, self.spec.n_joints, "action")
        self._k += 1
        if self._k % self.update_every == 0 and self._k > self._first_update:
            self.lwpr.update(np.concatenate([parts["q"], self._qd_f, parts["qdd_d"]]), volts)
