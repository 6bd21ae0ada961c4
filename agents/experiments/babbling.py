"""Collecting motor-babbling data: small random movements of the simulated arm under PD control.

The paper initialises one of its LWPR models with about 50,000 points of motor babbling
(Sec. 5.3, after de la Cruz et al. 2011a; Peters & Schaal 2008): the arm is moved by
independent-joint PD control through small random motions in the region the task needs, and
every sampled ``(q, qd_f, qdd_target) -> volts`` pair, the map (16), is kept. Here the motions
are smooth sums of sinusoids around the task's joint-space range (taken from the env's
reference, as an operator would pick the babbling region). The result is a
:class:`agents.babbling.BabblingData`, saved with ``crs-gym babble`` or by the reproduction.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from tqdm.auto import tqdm

from agents.babbling import BabblingData
from agents.base import ControlSpec
from agents.experiments.env_ids import DEFAULT_ENV_ID
from agents.experiments.runner import PROGRESS_CHUNK, make_env
from agents.filters import CUTOFF_HZ_DEFAULT, VelocityFilter
from agents.pd import KD_DEFAULT, KP_DEFAULT, Feedback
from crs_gym.view import env_view

Array = NDArray[np.float64]

#: Babbling stays within the task's joint range widened by this factor about its centre.
RANGE_MARGIN = 1.2
#: Seconds of smooth ramp from the start pose into the babbling motion (not recorded).
RAMP_S = 2.0
#: Control periods between recorded points (10: 100 Hz, the paper's update rate).
SAMPLE_EVERY = 10


class _SineTargets:
    """Smooth random joint targets ``q0 -> c + r sum_k a_k sin(w_k t + phi_k)`` and derivatives.

    A quintic ramp ``s(t)`` over :data:`RAMP_S` blends from the start pose ``q0`` into the
    motion, so the targets start at rest: ``q = q0 + s g``, with ``g`` the motion less ``q0``.
    """

    def __init__(
        self, q0: Array, lo: Array, hi: Array, w_task: float, n_sines: int, rng: np.random.Generator
    ) -> None:
        n = len(q0)
        self.q0 = q0
        self.c = 0.5 * (lo + hi)
        self.r = 0.5 * (hi - lo) * RANGE_MARGIN
        a = rng.uniform(0.2, 1.0, (n_sines, n))
        self.a = a / a.sum(axis=0)  # sum_k a_k = 1: the motion stays within c +- r
        self.w = w_task * rng.uniform(0.5, 2.5, (n_sines, n))
        self.phi = rng.uniform(0.0, 2 * np.pi, (n_sines, n))

    def __call__(self, t: Array) -> tuple[Array, Array, Array]:
        """``(q, qd, qdd)`` targets at the times ``t`` (s), each of shape ``(len(t), n)``."""
        t = t[:, None, None]
        arg = self.w * t + self.phi
        g = self.c - self.q0 + self.r * (self.a * np.sin(arg)).sum(axis=1)
        gd = self.r * (self.a * self.w * np.cos(arg)).sum(axis=1)
        gdd = -self.r * (self.a * self.w**2 * np.sin(arg)).sum(axis=1)
        s, sd, sdd = _quintic_ramp(t[:, 0, :] / RAMP_S)
        sd, sdd = sd / RAMP_S, sdd / RAMP_S**2
        return self.q0 + s * g, sd * g + s * gd, sdd * g + 2 * sd * gd + s * gdd


def _quintic_ramp(u: Array) -> tuple[Array, Array, Array]:
    """``s = 10 u^3 - 15 u^4 + 6 u^5`` on [0, 1] (1 beyond) and its first two derivatives."""
    u = np.clip(u, 0.0, 1.0)
    return (
        u**3 * (10 - 15 * u + 6 * u**2),
        30 * u**2 * (1 - u) ** 2,
        60 * u * (1 - u) * (1 - 2 * u),
    )


def babbling_steps(n_points: int, dt: float, sample_every: int = SAMPLE_EVERY) -> int:
    """Env steps of a collection of ``n_points`` points: the ramp, then ``sample_every`` each.

    :param n_points: training points.
    :param dt: the env's control period (s).
    :param sample_every: control periods between recorded points.
    """
    return round(RAMP_S / dt) + int(n_points) * int(sample_every)


def collect_babbling(
    env_id: str = DEFAULT_ENV_ID,
    env_kwargs: dict[str, Any] | None = None,
    n_points: int = 50_000,
    sample_every: int = SAMPLE_EVERY,
    seed: int = 0,
    kp: ArrayLike = KP_DEFAULT,
    kd: ArrayLike = KD_DEFAULT,
    cutoff_hz: float = CUTOFF_HZ_DEFAULT,
    n_sines: int = 3,
    progress: bool = True,
    on_steps: Callable[[int], None] | None = None,
) -> BabblingData:
    """Collect motor-babbling data under PD control (eq. 4 on the babbling targets).

    :param env_id: env whose plant babbles and whose reference sets the region.
    :param env_kwargs: further ``gym.make`` arguments (plant, payload, noise, ``Tc``).
    :param n_points: training points to collect.
    :param sample_every: control periods between recorded points (10: 100 Hz).
    :param seed: seeds the motion and the env's encoder noise.
    :param kp: PD proportional gain(s) (V/rad).
    :param kd: PD derivative gain(s) on the velocity error (V s/rad).
    :param cutoff_hz: cutoff of the velocity filter giving ``qd_f`` (Hz), as the learner uses.
    :param n_sines: sinusoids per joint in the motion.
    :param progress: show a tqdm progress bar.
    :param on_steps: called with the env steps taken since its last call, every
        :data:`~agents.experiments.runner.PROGRESS_CHUNK` steps and at the end (as
        :func:`~agents.experiments.runner.run_agent`'s); :func:`babbling_steps` of them in all.
    :raises ValueError: for non-positive sizes.
    :raises RuntimeError: if the env ends the episode on a safety violation.
    """
    for name, v in (("n_points", n_points), ("sample_every", sample_every), ("n_sines", n_sines)):
        if not (isinstance(v, int | np.integer) and v >= 1):
            raise ValueError(f"{name}={v!r} must be an int >= 1")
    config = {
        "env_id": env_id,
        "env_kwargs": dict(env_kwargs or {}),
        "n_points": int(n_points),
        "sample_every": int(sample_every),
        "seed": seed,
        "kp": np.asarray(kp, dtype=float).tolist(),
        "kd": np.asarray(kd, dtype=float).tolist(),
        "cutoff_hz": float(cutoff_hz),
        "n_sines": int(n_sines),
    }
    env = make_env(env_id, None, env_kwargs)
    try:
        spec = ControlSpec.from_env(env)
        ref = env_view(env).reference
        joints = ref.cycle[:, :3]
        obs, _ = env.reset(seed=seed)
        q0 = ref.sample(0)[:3]
        targets = _SineTargets(
            q0,
            joints.min(axis=0),
            joints.max(axis=0),
            2 * np.pi / ref.Tc,
            int(n_sines),
            np.random.default_rng(seed),
        )
        n_ramp = round(RAMP_S / spec.dt)
        n_steps = babbling_steps(n_points, spec.dt, sample_every)
        q_t, qd_t, qdd_t = targets(np.arange(n_steps, dtype=np.float64) * spec.dt)
        feedback = Feedback(kp, kd, spec.n_joints)
        velocity = VelocityFilter(cutoff_hz, spec.dt, spec.n_joints)
        X = np.zeros((n_points, 3 * spec.n_joints))
        Y = np.zeros((n_points, spec.n_joints))
        o = np.asarray(obs, dtype=np.float64)
        velocity.reset({"qd": o[3:6]})
        v_max = spec.v_max
        for i in tqdm(range(n_steps), disable=not progress, desc="motor babbling", mininterval=1):
            parts = {"q": o[0:3], "qd": o[3:6], "q_d": q_t[i], "qd_d": qd_t[i]}
            qd_f = velocity(parts)
            u = np.minimum(np.maximum(feedback(parts), -v_max), v_max).astype(np.float32)
            obs, _, terminated, _, info = env.step(u)
            j, rem = divmod(i - n_ramp, int(sample_every))
            if i >= n_ramp and rem == 0:
                X[j] = np.concatenate([o[0:3], qd_f, qdd_t[i]])
                Y[j] = u
            if terminated:
                raise RuntimeError(f"motor babbling stopped by the env: {info['termination']}")
            o = np.asarray(obs, dtype=np.float64)
            if on_steps is not None and (i + 1) % PROGRESS_CHUNK == 0:
                on_steps(PROGRESS_CHUNK)
        if on_steps is not None and n_steps % PROGRESS_CHUNK:
            on_steps(n_steps % PROGRESS_CHUNK)
    finally:
        env.close()
    return BabblingData(X, Y, config)
