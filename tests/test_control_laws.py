"""Each fixed control law of the paper (eqs. 2-7) on a hand-made observation, against the
equation written out here: the gains, the nominal drive constants and Pinocchio's inverse
dynamics of the nominal URDF, composed by this file rather than by the controllers' code."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from agents.base import ControlSpec
from agents.nominal import NOMINAL_URDF
from agents.registry import make_agent

SPEC = ControlSpec(dt=1e-3, v_max=np.full(3, 1e4))  # a supply no test's volts reach
KP = np.array([150.0, 450.0, 180.0])
KD = np.array([3.0, 5.0, 7.0])
# The nominal drives (agents/nominal.py): Kt = Ke = 0.09, R = 2.5 ohm, J_rotor = 2.5e-5, N = 100.
KT, KE, R, N, J_ROTOR = 0.09, 0.09, 2.5, 100.0, 2.5e-5
# A state away from the reference in every part, with no two joints alike.
Q = np.array([0.11, 0.52, -0.23])
QD = np.array([-0.31, 0.17, 0.44])
Q_D = np.array([0.15, 0.47, -0.18])
QD_D = np.array([-0.25, 0.21, 0.36])
QDD_D = np.array([0.6, -0.4, 0.9])


def _obs(q=Q, qd=QD, q_d=Q_D, qd_d=QD_D, qdd_d=QDD_D) -> np.ndarray:
    return np.concatenate([q, qd, q_d, qd_d, qdd_d]).astype(np.float32)


def _parts(obs: np.ndarray) -> list[np.ndarray]:
    o = obs.astype(np.float64)
    return [o[0:3], o[3:6], o[6:9], o[9:12], o[12:15]]


def _nominal() -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromUrdf(str(NOMINAL_URDF))
    model.armature[:] = J_ROTOR * N**2
    return model, model.createData()


def _volts(tau: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The quasi-static drive: ``v = R i + Ke N qd`` with ``i = tau / (N Kt)``."""
    return R * tau / (N * KT) + KE * N * qd


def test_pd_is_eq_2_proportional_on_the_error_damping_on_the_velocity() -> None:
    obs = _obs()
    q, qd, q_d, _, _ = _parts(obs)
    agent = make_agent("pd", SPEC, kp=KP.tolist(), kd=KD.tolist())
    expected = KP * (q_d - q) - KD * qd  # eq. (2): u = kp e - kd qd
    np.testing.assert_allclose(agent.act(obs), expected, rtol=1e-6)


def test_pd_does_not_damp_the_reference_velocity() -> None:
    # At q = q_d and qd = 0 eq. (2) is zero whatever the reference's velocity.
    agent = make_agent("pd", SPEC, kp=KP.tolist(), kd=KD.tolist())
    obs = _obs(q=Q_D, qd=np.zeros(3))
    np.testing.assert_array_equal(agent.act(obs), np.zeros(3, np.float32))


def test_ff_is_eqs_3_to_5_the_nominal_model_on_the_reference_plus_pd() -> None:
    obs = _obs()
    q, qd, q_d, qd_d, qdd_d = _parts(obs)
    model, data = _nominal()
    tau_ff = pin.rnea(model, data, q_d, qd_d, qdd_d)  # eq. (5): M(q_d) qdd_d + C + G
    u_fb = KP * (q_d - q) + KD * (qd_d - qd)  # eq. (4)
    expected = _volts(tau_ff, qd_d) + u_fb  # eq. (3)
    agent = make_agent("ff", SPEC, kp=KP.tolist(), kd=KD.tolist())
    np.testing.assert_allclose(agent.act(obs), expected, rtol=1e-5)


def test_ff_on_the_reference_is_the_feedforward_alone() -> None:
    obs = _obs(q=Q_D, qd=QD_D)
    _, _, q_d, qd_d, qdd_d = _parts(obs)
    model, data = _nominal()
    expected = _volts(pin.rnea(model, data, q_d, qd_d, qdd_d), qd_d)
    agent = make_agent("ff", SPEC, kp=KP.tolist(), kd=KD.tolist())
    np.testing.assert_allclose(agent.act(obs), expected, rtol=1e-5)


@pytest.mark.parametrize("kd_scale", [1.0, 0.0])
def test_ct_is_eqs_6_and_7_at_the_measured_state(kd_scale: float) -> None:
    obs = _obs()
    q, qd, q_d, qd_d, qdd_d = _parts(obs)
    model, data = _nominal()
    kd = KD * kd_scale
    # The acceleration gains: FF's volt gains through the drive, k = N Kt / R, over the
    # inertia M_jj at the first desired configuration; the back-EMF adds Ke N to the damping.
    m_jj = np.diag(pin.crba(model, data, q_d))
    k = N * KT / R
    kp_ct, kd_ct = k * KP / m_jj, k * (kd + KE * N) / m_jj
    # After reset on this observation the velocity filter is in steady state at qd.
    qdd_r = qdd_d + kp_ct * (q_d - q) + kd_ct * (qd_d - qd)  # eq. (7)
    expected = _volts(pin.rnea(model, data, q, qd, qdd_r), qd)  # eq. (6)
    agent = make_agent("ct", SPEC, kp=KP.tolist(), kd=kd.tolist())
    agent.reset(obs)
    np.testing.assert_allclose(agent.act(obs), expected, rtol=1e-5)


def test_ct_needs_a_reset_before_it_acts_and_reports_its_filter() -> None:
    agent = make_agent("ct", SPEC, cutoff_hz=25)
    message = r"^call reset\(obs\) before act\(\): it sets the acceleration gains$"
    with pytest.raises(RuntimeError, match=message):
        agent.act(_obs())
    assert agent.config["cutoff_hz"] == 25.0 and isinstance(agent.config["cutoff_hz"], float)


def test_every_law_clips_to_the_supply() -> None:
    spec = ControlSpec(dt=1e-3, v_max=np.array([1.0, 2.0, 3.0]))
    big = _obs(q=Q_D - np.array([1.0, -1.0, 1.0]))
    for name in ("pd", "ff", "ct"):
        agent = make_agent(name, spec, kp=1e4, kd=0.0)
        agent.reset(big)
        np.testing.assert_array_equal(agent.act(big), np.array([1.0, -2.0, 3.0], np.float32))


@pytest.mark.parametrize("name", ["pd", "ff", "ct"])
def test_gains_one_or_one_per_joint_finite_and_not_negative(name: str) -> None:
    agent = make_agent(name, SPEC, kp=2.0, kd=[0.0, 1.0, 2.0])
    assert agent.config["kp"] == [2.0, 2.0, 2.0] and agent.config["kd"] == [0.0, 1.0, 2.0]
    for bad in (-1.0, [1.0, 2.0], float("nan"), "high", [1.0, -0.5, 1.0]):
        with pytest.raises(ValueError) as err:
            make_agent(name, SPEC, kp=bad)
        assert str(err.value) == f"kp={bad!r} must be finite gains >= 0, one or 3 values"
    with pytest.raises(ValueError, match=r"^kd=-2\.0 must be finite gains >= 0"):
        make_agent(name, SPEC, kd=-2.0)
