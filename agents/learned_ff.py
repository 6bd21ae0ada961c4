"""Learned feedforward control: any online learner of the inverse-dynamics map plus PD feedback.

The feedforward of eq. (3) comes from a learned model of the map (16)
``(q, qd, qdd) -> v_m`` evaluated on the desired trajectory, instead of the nominal model of
eq. (5). The model learns online from what the arm did: every ``update_every``-th control
period (10: the paper's 100 Hz) it is updated with the measured angles, the filtered measured
velocity and the desired acceleration as input and the applied (clipped) volts as output.

The applied volts include the PD feedback, so the map absorbs the feedback's contribution:
the feedforward for a state becomes the total command that was needed there, and the
feedback's share shrinks cycle by cycle (the paper's design, kept here).

:class:`LearnedFFAgent` holds every line of that control loop, the initialisations and the
model files; the learner is any :class:`agents.learner.OnlineLearner`. The registered agents
are subclasses that only make their learner: ``lwpr-ff`` (:mod:`agents.lwpr_ff`, LWPR) and
``issgpr-ff`` (:mod:`agents.issgpr_ff`, I-SSGPR).

Initialisations (option ``init``, paper Sec. 5.3):

========= ================================================================================
``rbd``    the full nominal model in volts as the learner's prior (:func:`nominal_prior`)
``gravity`` the nominal gravity volts ``R/(N Kt) G(q)`` only as the prior
``mb``     trained on a motor-babbling data set (``babble_data``: a
           :class:`agents.babbling.BabblingData` or its file) before the run, no prior
``none``   an empty model, no prior
``load``   a model saved by :meth:`LearnedFFAgent.save` (``model_path``), with its prior
========= ================================================================================

**A learner of your own.** Any class with the members of :class:`agents.learner.OnlineLearner`
(``n_in``, ``n_out``, ``update``, ``update_many``, ``predict``, ``predict_many``, ``save``,
``load``) drops in by a subclass that makes it::

    class MyFFAgent(LearnedFFAgent[MyLearner]):
        name = "my-ff"
        learner_option = "my"

        def __init__(self, spec, init="rbd", kp=KP_DEFAULT, kd=KD_DEFAULT, update_every=10,
                     cutoff_hz=CUTOFF_HZ_DEFAULT, learn_from_s=0.0, my=None,
                     model_path=None, babble_data=None):
            super().__init__(spec, init, kp, kd, update_every, cutoff_hz, learn_from_s, my,
                             model_path, babble_data)

        def _new_learner(self, prior, babbling):
            return MyLearner(9, 3, prior=None if prior is None else prior.volts,
                             **self.learner_options)

        def _load_learner(self, path, prior):
            return MyLearner.load(path, prior=None if prior is None else prior.volts)

The constructor's keyword arguments are the agent's options (:func:`agents.make_agent` reads
them from its signature); decorate the class with :func:`agents.registry.register_agent` to make
it by name (``crs-gym evaluate --agent my-ff``). ``tests/test_learned_ff.py`` runs such an
agent with a recursive least-squares learner defined in the test.
"""

from __future__ import annotations

import os
from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Generic, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agents.babbling import BabblingData
from agents.base import Agent, ControlSpec, Obs, Volts, check_vector, split_obs
from agents.files import atomic_write_json
from agents.filters import VelocityFilter
from agents.learner import OnlineLearner
from agents.model import RigidBodyModel
from agents.nominal import nominal_model
from agents.pd import Feedback
from crs_gym.datafile import field_str, read_json

Array = NDArray[np.float64]
L = TypeVar("L", bound=OnlineLearner)
A = TypeVar("A", bound="LearnedFFAgent[Any]")

INITS = ("rbd", "gravity", "mb", "none", "load")

#: Input scales of ``x = (q, qd, qdd_d)`` (rad, rad/s, rad/s^2) for a learner that needs them
#: (LWPR's ``norm_in``, I-SSGPR's length scales). On the figure-8 at Tc = 8 s the peak-to-peak
#: ranges are: joint angles 0.4, 0.6, 1.0 rad; speeds 0.6, 0.6, 1.0 rad/s; accelerations 1.0,
#: 0.6, 1.0 rad/s^2. One value, 0.5, is within a factor of two of each, so one unit is a
#: comparable fraction of the task in every input.
NORM_IN_DEFAULT = (0.5,) * 9
#: The scale of the outputs (V): the size of the volts the nominal model needs on the paper's
#: figure-8 (gravity and back-EMF, up to about 10 V).
OUTPUT_SCALE = 5.0
INPUT_SCALE_SOURCE = (
    "configuration: within a factor of two of each input's peak-to-peak range on the paper's "
    "figure-8 at Tc = 8 s"
)
OUTPUT_SCALE_SOURCE = "configuration: the size of the volts the nominal model needs on the figure-8"
#: Where the settings every learned-feedforward agent shares come from (the agents' own
#: ``SETTING_SOURCES`` tables add their learner's).
CONTROL_SETTING_SOURCES: dict[str, str] = {
    "inputs": "paper, eq. (16): (q, q̇, q̈_d) -> v_m, with q the encoder reading and q̇ its "
    "filtered derivative (what the arm measures), q̈_d the desired acceleration",
    "update_every": "paper, Sec. 5.1: updates at 100 Hz, every 10th 1 ms sample",
    "babble_points": "paper, Sec. 5.3: 50,000 motor-babbling points (the full reproduction)",
    "kp": "the FF controller's gains, fitted with the plant to Table 1",
    "kd": "the FF controller's damping (a fixed controller's setting; agents/pd.py says why)",
    "cutoff_hz": "configuration: passes the figure-8's motion (< 1 Hz), damps the "
    "one-count-per-ms differentiation noise (as CT's filter, Sec. 5.3)",
}


@dataclass(frozen=True)
class NominalPrior:
    """The nominal model's volts as a prior of the map (16), ``x = (q, qd, qdd)``.

    :param kind: ``"rbd"`` (the full model, eq. 5 in volts) or ``"gravity"`` (its gravity
        term ``R/(N Kt) G(q)``).
    :param volts: ``x -> (n,)`` volts.
    :param derivatives: ``x -> (volts, d volts / dx)``, the volts and their ``(n, 3 n)``
        Jacobian (Pinocchio's analytic derivatives: the slopes (14) of Algorithm 1).
    """

    kind: str
    volts: Callable[[Array], Array]
    derivatives: Callable[[Array], tuple[Array, Array]]


def nominal_prior(kind: str, model: RigidBodyModel) -> NominalPrior | None:
    """The prior of initialisation ``kind``: the nominal model in volts (``rbd``), its gravity
    term (``gravity``), or ``None`` (any other kind: no prior)."""
    if kind not in ("rbd", "gravity"):
        return None
    n = model.n_joints

    if kind == "rbd":

        def volts(x: Array) -> Array:
            return model.volts(x[:n], x[n : 2 * n], x[2 * n :])

        def derivatives(x: Array) -> tuple[Array, Array]:
            return model.volts_derivatives(x[:n], x[n : 2 * n], x[2 * n :])

    else:

        def volts(x: Array) -> Array:
            return model.gravity_volts(x[:n])

        def derivatives(x: Array) -> tuple[Array, Array]:
            return model.gravity_volts_derivatives(x[:n])

    return NominalPrior(kind, volts, derivatives)


def choice(name: str, value: str, valid: tuple[str, ...]) -> str:
    """``value`` if it is one of ``valid``, else a ``ValueError`` naming ``name`` and them."""
    if value not in valid:
        raise ValueError(f"{name}={value!r} must be one of {list(valid)}")
    return value


class LearnedFFAgent(Agent, Generic[L]):
    """``u = u_FF + u_FB`` (3) with ``u_FF = f(q_d, qd_d, qdd_d)`` (16) learned online, and PD (4).

    Trains online (every ``update_every``-th period) on ``(q, qd_f, qdd_d) -> u`` with ``q``
    the measured angles, ``qd_f`` the Butterworth-filtered measured velocity
    (:class:`agents.filters.VelocityFilter`) and ``u`` the applied, clipped command. Call
    :meth:`observe` after :meth:`act` with the same observation (it uses the ``qd_f`` that
    :meth:`act` computed). Subclasses make the learner (:meth:`_new_learner`,
    :meth:`_load_learner`); the module docstring shows one.

    :param init: ``"rbd"``, ``"gravity"``, ``"mb"``, ``"none"`` or ``"load"`` (module docs).
    :param kp: proportional gain(s) (V/rad), as FF.
    :param kd: derivative gain(s) on the velocity error (V s/rad), as FF.
    :param update_every: control periods per model update (10: 100 Hz, the paper's; 1: every
        sample).
    :param cutoff_hz: cutoff of the velocity filter for the training inputs (Hz).
    :param learn_from_s: time after :meth:`reset` before the first update (s): 0 learns from
        the start, through the env's lead-in (the paper does not say); the lead-in's length
        learns on the cycles only.
    :param learner_options: the learner's settings (the option :attr:`learner_option`); not
        with ``init="load"``, whose model keeps its own.
    :param model_path: the model file for ``init="load"``.
    :param babble_data: the motor-babbling data set for ``init="mb"``, a
        :class:`agents.babbling.BabblingData` or the path of its ``.npz`` (collect one with
        ``crs-gym babble`` or :func:`agents.experiments.babbling.collect_babbling`).
    """

    #: The name of the option that holds the learner's settings (e.g. ``"lwpr"``).
    learner_option: ClassVar[str]
    learner: L

    def __init__(
        self,
        spec: ControlSpec,
        init: str,
        kp: ArrayLike,
        kd: ArrayLike,
        update_every: int,
        cutoff_hz: float,
        learn_from_s: float,
        learner_options: dict[str, Any] | None,
        model_path: str | None,
        babble_data: str | os.PathLike[str] | BabblingData | None,
    ) -> None:
        super().__init__(spec)
        if not (isinstance(update_every, int | np.integer) and update_every >= 1):
            raise ValueError(f"update_every={update_every!r} must be an int >= 1")
        if not (isinstance(learn_from_s, int | float) and 0.0 <= learn_from_s < np.inf):
            raise ValueError(f"learn_from_s={learn_from_s!r} must be a finite time >= 0 (s)")
        self.init = choice("init", init, INITS)
        self._check_settings()
        if init == "load" and model_path is None:
            raise ValueError("init='load' needs model_path")
        if init == "load" and learner_options:
            raise ValueError(
                f"{self.learner_option} options do not apply to init='load': the file has its own"
            )
        if init == "mb" and babble_data is None:
            raise ValueError(
                "init='mb' needs babble_data (a BabblingData or its .npz): collect it first "
                "with `crs-gym babble` or agents.experiments.babbling.collect_babbling"
            )
        if init != "mb" and babble_data is not None:
            raise ValueError(f"babble_data is only used with init='mb', not init={init!r}")
        self._check_mb_settings()
        self.feedback = Feedback(kp, kd, spec.n_joints)
        self.velocity = VelocityFilter(cutoff_hz, spec.dt, spec.n_joints)
        self.update_every = int(update_every)
        self.cutoff_hz = float(cutoff_hz)
        self.learn_from_s = float(learn_from_s)
        self._first_update = int(np.ceil(self.learn_from_s / spec.dt - 1e-9))
        self.frozen = False
        self.learner_options = dict(learner_options or {})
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
        prior = nominal_prior(self.prior_kind, self.nominal)
        if init == "load":
            self.learner = self._load_learner(str(model_path), prior)
        else:
            self.learner = self._new_learner(prior, babbling)
        if babbling is not None:
            self.train(babbling)
        self._k = 0
        self._qd_f = np.zeros(spec.n_joints)

    # ------------------------------------------------------------------ the learner
    @abstractmethod
    def _new_learner(self, prior: NominalPrior | None, babbling: BabblingData | None) -> L:
        """A new learner of the map (16), ``3 n -> n``, with ``self.learner_options`` and the
        prior (``None``: none); ``babbling`` is the ``mb`` data set it will be trained on next
        (by :meth:`train`), for a learner that sets itself up from it."""

    @abstractmethod
    def _load_learner(self, path: str, prior: NominalPrior | None) -> L:
        """The learner saved in ``path`` by :meth:`save`, given the prior it was saved with."""

    def _check_settings(self) -> None:
        """Check the subclass's own options (set before ``super().__init__``); called after
        ``init`` is checked, before anything is built."""

    def _check_mb_settings(self) -> None:
        """Check the subclass's options that depend on ``init`` and ``babble_data``."""

    def _learner_config(self) -> dict[str, Any]:
        """The config entries of the learner's options, in their order (after
        ``learn_from_s``)."""
        return {self.learner_option: self.learner_options, "model_path": self.model_path}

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
            **self._learner_config(),
            **self._babble_config,
        }

    def train(self, data: BabblingData) -> None:
        """Update the model with every point of ``data``, in order (the ``mb`` initialisation),
        in one call of the learner's ``update_many``.

        :param data: training points of the map (16).
        """
        self.learner.update_many(data.X, data.Y)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the learned model to ``path`` and its prior kind to ``path + ".json"``.

        ``cls.load(path, spec)`` continues with the same predictions.

        :param path: the model file (``.npz``).
        """
        self.learner.save(path)
        atomic_write_json(
            f"{os.fspath(path)}.json", {"prior": self.prior_kind, "saved_from": self.config}
        )

    @classmethod
    def load(cls: type[A], path: str | os.PathLike[str], spec: ControlSpec, **options: Any) -> A:
        """An agent continuing a model saved by :meth:`save` (``init="load"``).

        :param path: the model file.
        :param spec: the control period and supply.
        :param options: further options (gains, ``update_every``, ``cutoff_hz``, ...).
        """
        return cls(spec, init="load", model_path=os.fspath(path), **options)

    def _read_prior_kind(self) -> str:
        meta = Path(f"{self.model_path}.json")
        if not meta.exists():
            raise ValueError(f"{meta} is missing: save models with {type(self).__name__}.save")
        return choice(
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
        x_d = np.concatenate([parts["q_d"], parts["qd_d"], parts["qdd_d"]])
        return self.clip(self.learner.predict(x_d) + self.feedback(parts))

    def freeze(self) -> None:
        """Stop learning: from now on the model stays as it is (a transfer test's frozen
        model); :meth:`observe` still checks its inputs."""
        self.frozen = True

    def observe(self, obs: Obs, action: Volts, reward: float, next_obs: Obs) -> None:
        """Every ``update_every``-th period from ``learn_from_s`` on, unless :meth:`freeze`
        was called: learn ``(q, qd_f, qdd_d) -> applied volts``."""
        parts = split_obs(obs)
        volts = check_vector(action, self.spec.n_joints, "action")
        self._k += 1
        if self.frozen:
            return
        if self._k % self.update_every == 0 and self._k > self._first_update:
            self.learner.update(np.concatenate([parts["q"], self._qd_f, parts["qdd_d"]]), volts)
