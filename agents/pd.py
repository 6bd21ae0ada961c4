"""Independent-joint PD control in volts, eq. (2), and the feedback law of eqs. (3)-(4)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agents.base import Agent, ControlSpec, Obs, Volts, register_agent, split_obs

#: Proportional gain (V/rad). With the drive's 4 N m/V (N Kt / R) it is a joint stiffness of
#: 800 N m/rad: against the reflected rotor inertia (0.5 kg m^2) and the links, a closed loop of
#: about 4-5 Hz, and a gravity sag of about 1.5 deg at the shoulder for PD alone, the size of
#: error the paper's controllers show (Table 1).
KP_DEFAULT = 200.0
#: Derivative gain (V s/rad). With the motors' back-EMF damping (Kt Ke N^2 / R = 40 N m s/rad)
#: it makes the loop about critically damped; higher gains amplify the encoder's differentiation
#: noise (one count per ms is 0.016 rad/s).
KD_DEFAULT = 4.0


def _gains(value: ArrayLike, name: str, n: int) -> NDArray[np.float64]:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
    except (TypeError, ValueError):
        arr = np.full(n, np.nan)  # reported below with the offending value
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name}={value!r} must be finite gains >= 0, one or {n} values")
    return arr


class Feedback:
    """Joint-space feedback in volts: ``u_FB = Kp e + Kd (qd_d - qd)``, ``e = q_d - q`` (eq. 4).

    With ``damp_on_velocity`` the derivative acts on the measured velocity alone,
    ``u_FB = Kp e - Kd qd`` (eq. 2, the independent-joint PD).
    """

    def __init__(self, kp: ArrayLike, kd: ArrayLike, n: int, damp_on_velocity: bool) -> None:
        self.kp = _gains(kp, "kp", n)
        self.kd = _gains(kd, "kd", n)
        self.damp_on_velocity = damp_on_velocity

    def __call__(self, parts: dict[str, NDArray[np.float64]]) -> NDArray[np.float64]:
        """The feedback voltage for an observation's parts (:func:`agents.base.split_obs`)."""
        e = parts["q_d"] - parts["q"]
        ed = -parts["qd"] if self.damp_on_velocity else parts["qd_d"] - parts["qd"]
        return self.kp * e + self.kd * ed

    def config(self) -> dict[str, Any]:
        """The gains as lists."""
        return {"kp": self.kp.tolist(), "kd": self.kd.tolist()}


@register_agent
class PDAgent(Agent):
    """Independent-joint PD (eq. 2): ``u = Kp (q_d - q) - Kd qd`` per joint, in volts.

    No model at all: gravity and coupling are disturbances, so the shoulder sags (the paper's
    Fig. 3 z error).

    :param kp: proportional gain(s) (V/rad), one or one per joint.
    :param kd: derivative gain(s) on the measured velocity (V s/rad).
    """

    name = "pd"

    def __init__(self, spec: ControlSpec, kp: ArrayLike = KP_DEFAULT, kd: ArrayLike = KD_DEFAULT):
        super().__init__(spec)
        self.feedback = Feedback(kp, kd, spec.n_joints, damp_on_velocity=True)

    @property
    def config(self) -> dict[str, Any]:
        """Gains."""
        return self.feedback.config()

    def act(self, obs: Obs) -> Volts:
        """Eq. (2)."""
        return self.clip(self.feedback(split_obs(obs)))
