"""Independent-joint PD control in volts, eq. (2), and the feedback law of eqs. (3)-(4)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agents.base import Agent, ControlSpec, Obs, Volts, split_obs

#: Proportional gains (V/rad) per joint [waist, shoulder, elbow]: the ones chosen with the
#: default ``paper`` plant, fitted with it to the paper's Table 1 by ``crs-gym calibrate``
#: (``crs_gym/data/plants/paper.json``, its ``gains`` entry). With the drive's 4 N m/V
#: (N Kt / R) they are joint stiffnesses of about 580 / 1840 / 760 N m/rad.
KP_DEFAULT = (145.6, 458.8, 188.8)
#: Derivative gains (V s/rad), not fitted (Table 1 barely depends on them): with the motors'
#: back-EMF damping (Kt Ke N^2 / R = 40 N m s/rad) the loops are well damped; higher gains
#: amplify the encoder's differentiation noise (one count per ms is 0.016 rad/s).
KD_DEFAULT = (4.0, 4.0, 4.0)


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

    def __init__(
        self, kp: ArrayLike, kd: ArrayLike, n: int, damp_on_velocity: bool = False
    ) -> None:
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
