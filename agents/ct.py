"""Fixed-model computed-torque (inverse dynamics) control, eqs. (6)-(7)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agents.base import Agent, ControlSpec, Obs, Volts, split_obs
from agents.filters import CUTOFF_HZ_DEFAULT, VelocityFilter
from agents.nominal import nominal_model
from agents.pd import KD_DEFAULT, KP_DEFAULT, Feedback


class CTAgent(Agent):
    """Computed torque: ``u = v(M^(q) qdd_r + C^(q, qd_f) + G^(q))`` (6) with the nominal model.

    ``qdd_r = qdd_d + Kp_ct e + Kd_ct (qd_d - qd_f)`` (7, feedback of eq. 4 in acceleration
    units), ``e = q_d - q``, at the measured angles ``q`` and the filtered velocity ``qd_f``
    (:class:`VelocityFilter`); ``v(.)`` is the nominal drive equation (torque to volts,
    back-EMF at ``qd_f``).

    Gains, chosen "the same as FF": ``kp``, ``kd`` are FF's volt gains, and at
    :meth:`reset` they become acceleration gains with the closed-loop bandwidth FF has. Per
    joint ``j``, FF's error dynamics about the reference are
    ``M_jj e'' + k (Kd + Ke N) e' + k Kp e = 0`` with ``k = N Kt / R`` the drive's torque per
    volt (the back-EMF damps the velocity error, since FF feeds forward ``Ke N qd_d``), so
    ``Kp_ct = k Kp / M_jj`` and ``Kd_ct = k (Kd + Ke N) / M_jj``, with the nominal model's ``k``,
    ``Ke`` and inertia ``M_jj`` at the episode's first desired configuration.

    :param kp: FF-equivalent proportional gain(s) (V/rad), one or one per joint.
    :param kd: FF-equivalent derivative gain(s) (V s/rad).
    :param cutoff_hz: cutoff of the velocity filter (Hz).
    """

    name = "ct"

    def __init__(
        self,
        spec: ControlSpec,
        kp: ArrayLike = KP_DEFAULT,
        kd: ArrayLike = KD_DEFAULT,
        cutoff_hz: float = CUTOFF_HZ_DEFAULT,
    ) -> None:
        super().__init__(spec)
        self.model = nominal_model()
        self.volt_gains = Feedback(kp, kd, spec.n_joints)  # its gains only; eq. (7) uses them
        self.velocity = VelocityFilter(cutoff_hz, spec.dt, spec.n_joints)
        self.cutoff_hz = float(cutoff_hz)
        #: The acceleration gains (Kp, Kd) of eq. (7), set by :meth:`reset`.
        self.ct_gains: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    @property
    def config(self) -> dict[str, Any]:
        """Volt gains and filter cutoff."""
        return {**self.volt_gains.config(), "cutoff_hz": self.cutoff_hz}

    def reset(self, obs: Obs) -> None:
        """Derive the acceleration gains at the first desired configuration; reset the filter."""
        parts = split_obs(obs)
        motor = self.model.motor
        k = motor.N * motor.Kt / motor.R
        m_jj = np.diag(self.model.mass_matrix(parts["q_d"]))
        self.ct_gains = (
            k * self.volt_gains.kp / m_jj,
            k * (self.volt_gains.kd + motor.Ke * motor.N) / m_jj,
        )
        self.velocity.reset(parts)

    def act(self, obs: Obs) -> Volts:
        """Eqs. (6)-(7)."""
        if self.ct_gains is None:
            raise RuntimeError("call reset(obs) before act(): it sets the acceleration gains")
        kp_ct, kd_ct = self.ct_gains
        parts = split_obs(obs)
        q, qd_f = parts["q"], self.velocity(parts)
        qdd_r = parts["qdd_d"] + kp_ct * (parts["q_d"] - q) + kd_ct * (parts["qd_d"] - qd_f)
        return self.clip(self.model.volts(q, qd_f, qdd_r))
