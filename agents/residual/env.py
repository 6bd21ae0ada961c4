"""Residual control ``u = u_base + α π(s)`` and the Gymnasium env a residual policy learns in.

The base controller runs every 1 ms; the policy acts every ``frame_skip`` steps, its action
held in between (Silver et al. 2018, "Residual Policy Learning"; Johannink et al. 2019,
"Residual Reinforcement Learning for Robot Control"). :class:`ResidualController` is the one
place where the two are summed: the training env (:class:`ResidualEnv`) and the deployed agent
(:class:`agents.residual.agent.ResidualAgent`) both go through it, so they apply the same
voltages and see the same policy observation.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from agents.base import ControlSpec, Obs, Volts, split_obs
from agents.registry import make_agent
from crs_gym.layout import OBS_DIM

#: Scale of the residual (V): the policy's action in [-1, 1] times α is added to the base
#: voltage. 3 V is what the PD part of FF puts out for an error of 1.2 / 0.4 / 0.9 deg with the
#: default gains (Kp 146 / 459 / 189 V/rad), the size of FF's joint RMS errors on the figure-8
#: (1.78 / 0.76 / 1.29 deg on the default plant), so the residual can cancel much of what FF
#: leaves while its exploration cannot push the arm far. (Chosen with the first version's
#: 200 V/rad on every joint, where 3 V was 0.9 deg.)
ALPHA_DEFAULT = 3.0
#: 1 ms steps per policy action: the policy runs at 100 Hz, twenty times the closed loop's
#: 4-5 Hz bandwidth, and an 8 s figure-8 cycle is 800 policy steps.
FRAME_SKIP_DEFAULT = 10
#: Fixed scales of the policy observation (divisors), per part, in the observation's order.
FEATURE_SCALES = {
    "q": 1.0,  # rad (the figure-8 spans -0.2..1.7 rad)
    "qd": 1.0,  # rad/s (the figure-8 at Tc = 8 s: up to 0.48 rad/s)
    "e": float(np.deg2rad(1.0)),  # rad: the tracking error in degrees, the reward's unit
    "q_d": 1.0,  # rad
    "qd_d": 1.0,  # rad/s
    "qdd_d": 1.0,  # rad/s^2 (the figure-8 at Tc = 8 s asks for up to 0.54 rad/s^2)
}
#: Scaled features are clipped to +-FEATURE_BOUND (a 100 deg error, 100 rad/s: far outside any
#: episode the env's safety checks let run), which gives the observation space finite bounds.
FEATURE_BOUND = 100.0
#: The parts of the measured state; a ``reference_only`` policy does not see them.
STATE_PARTS = ("q", "qd", "e")


def _check_alpha(alpha: ArrayLike, n: int) -> NDArray[np.float64]:
    message = f"alpha={alpha!r} must be finite volts > 0, one or {n} values"
    try:
        arr = np.broadcast_to(np.asarray(alpha, dtype=np.float64), (n,)).copy()
    except (TypeError, ValueError) as err:
        raise ValueError(message) from err
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(message)
    return arr


class ResidualController:
    """The base controller every 1 ms plus a held residual: ``u = clip(u_base + α a)``.

    It also counts the 1 ms steps since :meth:`reset`, which gives the policy the reference's
    clock: the phase ``2 π (k - n_lead) / n_cycle`` of the cycle (negative in the lead-in).

    :param spec: the controller hardware (period, supply).
    :param base: name of the base agent (:func:`agents.registry.make_agent`), e.g. ``"ff"``.
    :param alpha: residual scale (V), one or one per joint.
    :param frame_skip: 1 ms steps per policy action.
    :param n_lead: steps of the reference's lead-in before cycle 0.
    :param n_cycle: steps of one cycle of the reference.
    :param reference_only: the policy sees only the reference and the phase, not the measured
        state, so it can learn a feedforward correction but no feedback.
    """

    def __init__(
        self,
        spec: ControlSpec,
        base: str,
        alpha: ArrayLike,
        frame_skip: int,
        n_lead: int,
        n_cycle: int,
        reference_only: bool,
    ) -> None:
        if not (isinstance(frame_skip, (int, np.integer)) and frame_skip >= 1):
            raise ValueError(f"frame_skip={frame_skip!r} must be an int >= 1")
        if not (isinstance(n_cycle, (int, np.integer)) and n_cycle >= 1):
            raise ValueError(f"n_cycle={n_cycle!r} must be an int >= 1 (steps)")
        self.base = make_agent(base, spec)
        self.alpha = _check_alpha(alpha, spec.n_joints)
        self.frame_skip = int(frame_skip)
        self.n_lead, self.n_cycle = int(n_lead), int(n_cycle)
        self.parts = tuple(p for p in FEATURE_SCALES if not (reference_only and p in STATE_PARTS))
        self.k = 0
        self.v_base: Volts = np.zeros(spec.n_joints, dtype=np.float32)
        self.v_residual = np.zeros(spec.n_joints)

    @property
    def n_features(self) -> int:
        """Length of the policy observation: 3 per part plus sin and cos of the phase."""
        return 3 * len(self.parts) + 2

    @property
    def policy_due(self) -> bool:
        """Whether the policy acts at this step (every ``frame_skip`` steps from reset)."""
        return self.k % self.frame_skip == 0

    def reset(self, obs: Obs) -> None:
        """Start of an episode: reset the base, the clock and the residual."""
        self.base.reset(obs)
        self.k = 0
        self.v_residual = np.zeros_like(self.alpha)

    def features(self, obs: Obs) -> NDArray[np.float32]:
        """The policy's observation now: its scaled parts and sin, cos of the phase."""
        parts = split_obs(obs)
        parts["e"] = parts["q_d"] - parts["q"]
        scaled = [parts[name] / FEATURE_SCALES[name] for name in self.parts]
        phase = 2.0 * np.pi * (self.k - self.n_lead) / self.n_cycle
        out: NDArray[np.float64] = np.concatenate([*scaled, [np.sin(phase), np.cos(phase)]])
        return np.clip(out, -FEATURE_BOUND, FEATURE_BOUND).astype(np.float32)

    def hold(self, action: NDArray[np.floating]) -> None:
        """Hold the residual ``α a`` for the next steps; ``a`` in [-1, 1] per joint."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.alpha.shape or not np.all(np.isfinite(a)):
            raise ValueError(
                f"residual action {a.tolist()} must be {self.alpha.size} finite values"
            )
        self.v_residual = self.alpha * np.clip(a, -1.0, 1.0)

    def volts(self, obs: Obs) -> Volts:
        """The voltage for this 1 ms step: base plus held residual, clipped to the supply."""
        self.v_base = self.base.act(obs)
        self.k += 1
        return self.base.clip(self.v_base + self.v_residual)


class Cycle(Protocol):
    """The reference's lengths a residual controller counts in (steps)."""

    @property
    def n_lead(self) -> int:
        """Steps of the lead-in before the first cycle."""

    @property
    def n_cycle(self) -> int:
        """Steps of one cycle."""


@runtime_checkable
class ReferenceEnv(Protocol):
    """What :class:`ResidualEnv` reads of the inner env (an A460 env's attributes; this side of
    the layers may not import the simulator's env package)."""

    @property
    def frame_skip(self) -> int:
        """Physics steps of 1 ms per env step."""

    @property
    def reference(self) -> Cycle:
        """The reference the env tracks."""


class ResidualEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """A residual policy's view of a volts env: it acts every ``frame_skip`` ms on top of a base.

    Each :meth:`step` runs ``frame_skip`` steps of the inner env (which must take volts at
    1 ms); the base controller acts at every one of them and sees every observation, so a
    learning base keeps learning. With a zero action the inner env sees exactly the base's
    voltages.

    ## Action space
    ``Box(-1, 1, (3,), float32)``: the residual as a fraction of ``alpha``; the inner env gets
    ``clip(u_base + alpha * a, -V_max, V_max)``.

    ## Observation space
    ``Box(-100, 100, (20,), float32)``, each part divided by its :data:`FEATURE_SCALES` entry
    and clipped to +-:data:`FEATURE_BOUND`; with ``reference_only`` the measured parts (rows
    0-8) are left out: ``(11,)``.

    | index | name  | meaning                                      | scale     |
    |-------|-------|----------------------------------------------|-----------|
    | 0-2   | q     | measured joint angles                        | 1 rad     |
    | 3-5   | qd    | measured joint velocities                    | 1 rad/s   |
    | 6-8   | e     | tracking error ``q_d - q``                   | 1 deg     |
    | 9-11  | q_d   | desired joint angles                         | 1 rad     |
    | 12-14 | qd_d  | desired joint velocities                     | 1 rad/s   |
    | 15-17 | qdd_d | desired joint accelerations                  | 1 rad/s^2 |
    | 18-19 | phase | sin, cos of ``2 pi (k - n_lead) / n_cycle``  | 1         |

    ## Reward
    The inner env's reward averaged over the steps of one action (its tracking term dominates:
    ``-|q_d - q|^2 / (1 deg)^2`` per step).

    ## Episode end
    When the inner env's episode ends, possibly before ``frame_skip`` steps are done.

    ## Info
    The inner env's info after the last step, plus ``volts_base``, ``volts_residual`` (V, the
    held ``alpha * a``) and ``volts_total`` (V, what was commanded, after clipping).

    :param env: the inner env: volts (``normalize_action=False``) at ``frame_skip=1``.
    :param base: name of the base agent, e.g. ``"ff"`` or ``"pd"``.
    :param alpha: residual scale (V), one or one per joint.
    :param frame_skip: 1 ms steps per policy action.
    :param reference_only: observe only the reference and the phase (a feedforward residual).
    """

    def __init__(
        self,
        env: gym.Env,
        base: str = "ff",
        alpha: ArrayLike = ALPHA_DEFAULT,
        frame_skip: int = FRAME_SKIP_DEFAULT,
        reference_only: bool = False,
    ) -> None:
        inner = env.unwrapped
        if not isinstance(inner, ReferenceEnv):
            raise TypeError(
                f"the inner env {inner!r} must have a frame_skip and a reference with n_lead "
                "and n_cycle (an A460 env's)"
            )
        if inner.frame_skip != 1:
            raise ValueError(
                f"the inner env must step 1 ms (frame_skip=1), got frame_skip={inner.frame_skip}"
            )
        spec = ControlSpec.from_env(env)
        self.env = env
        self.controller = ResidualController(
            spec,
            base,
            alpha,
            frame_skip,
            inner.reference.n_lead,
            inner.reference.n_cycle,
            reference_only,
        )
        self.action_space = spaces.Box(-1.0, 1.0, (spec.n_joints,), dtype=np.float32)
        self.observation_space = spaces.Box(
            -FEATURE_BOUND, FEATURE_BOUND, (self.controller.n_features,), dtype=np.float32
        )
        self.observation_space.low[-2:] = -1.0  # sin, cos of the phase
        self.observation_space.high[-2:] = 1.0
        self.render_mode = env.render_mode
        self.metadata = {
            "render_modes": list(env.metadata.get("render_modes", [])),
            # the inner env's frames and their clock of simulated time (A460Env, Rendering)
            "render_fps": env.metadata["render_fps"],
        }
        self._obs: Obs = np.zeros(OBS_DIM, dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset the inner env (``seed`` and ``options`` go to it) and the base controller."""
        super().reset(seed=seed)
        self._obs, info = self.env.reset(seed=seed, options=options)
        self.controller.reset(self._obs)
        return self.controller.features(self._obs), info

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Hold the residual ``alpha * action`` over ``frame_skip`` steps of the base."""
        ctrl = self.controller
        ctrl.hold(action)
        rewards = []
        for _ in range(ctrl.frame_skip):
            volts = ctrl.volts(self._obs)
            obs, r, terminated, truncated, info = self.env.step(volts)
            ctrl.base.observe(self._obs, volts, float(r), obs)
            self._obs = obs
            rewards.append(float(r))
            if terminated or truncated:
                break
        info = {
            **info,
            "volts_base": ctrl.v_base.astype(np.float64),
            "volts_residual": ctrl.v_residual.copy(),
            "volts_total": volts.astype(np.float64),
        }
        return ctrl.features(self._obs), float(np.mean(rewards)), terminated, truncated, info

    def render(self) -> Any:
        """The inner env's frame."""
        return self.env.render()

    def close(self) -> None:
        """Close the inner env."""
        self.env.close()
