"""Fixed-model nonlinear feedforward control, eqs. (3)-(5)."""

from __future__ import annotations

from typing import Any

from numpy.typing import ArrayLike

from agents.base import Agent, ControlSpec, Obs, Volts, split_obs
from agents.nominal import nominal_model
from agents.pd import KD_DEFAULT, KP_DEFAULT, Feedback


class FFAgent(Agent):
    """``u = u_FF + u_FB`` (3): the nominal model on the desired trajectory (5) plus PD (4).

    ``u_FF = v(M^(q_d) qdd_d + C^(q_d, qd_d) + G^(q_d))``, with ``v(.)`` the nominal drive
    equation (torque to volts, back-EMF included). The reference's derivatives are analytic, so
    the feedforward carries no differentiation noise (the reason the paper finds FF ahead of CT).

    :param kp: proportional gain(s) (V/rad).
    :param kd: derivative gain(s) on the velocity error (V s/rad).
    """

    name = "ff"

    def __init__(self, spec: ControlSpec, kp: ArrayLike = KP_DEFAULT, kd: ArrayLike = KD_DEFAULT):
        super().__init__(spec)
        self.model = nominal_model()
        self.feedback = Feedback(kp, kd, spec.n_joints)

    @property
    def config(self) -> dict[str, Any]:
        """Gains."""
        return self.feedback.config()

    def act(self, obs: Obs) -> Volts:
        """Eqs. (3)-(5)."""
        parts = split_obs(obs)
        u_ff = self.model.volts(parts["q_d"], parts["qd_d"], parts["qdd_d"])
        return self.clip(u_ff + self.feedback(parts))
