"""The plant's physics: rigid bodies, rotor inertia, drives, encoders, references (on the
``ideal`` plant, whose rigid-body model these checks integrate; the drivetrain effects of the
default ``paper`` plant have their own tests in ``test_plant_drivetrain.py``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pinocchio as pin
import pytest

from agents.model import RigidBodyModel
from agents.nominal import nominal_model
from crs_gym.assets import TRUE_URDF
from crs_gym.kinematics import ArmKinematics
from crs_gym.motor import A460_MOTOR, MotorDrive
from crs_gym.plant import PAYLOAD_RADIUS, A460Plant
from crs_gym.sensors import A460_COUNTS_PER_REV, Encoders
from crs_gym.trajectory import Figure8, VerticalCircle, build_reference
from tests.helpers import FIG8

RNG = np.random.default_rng(1234)


def _true_model(payload_kg: float = 0.0) -> tuple[pin.Model, pin.Data]:
    """Pinocchio's model of the true URDF with rotor inertia and a payload sphere at the tool."""
    model = pin.buildModelFromUrdf(str(TRUE_URDF))
    model.armature[:] = A460_MOTOR.J_rotor * A460_MOTOR.N**2
    tool = model.frames[model.getFrameId("tool")]
    inertia = 0.4 * payload_kg * PAYLOAD_RADIUS**2
    sphere = pin.Inertia(payload_kg, tool.placement.translation, np.eye(3) * inertia)
    model.inertias[tool.parentJoint] = model.inertias[tool.parentJoint] + sphere
    return model, model.createData()


def test_pinocchio_and_pybullet_inverse_dynamics_agree() -> None:
    plant = A460Plant(A460_MOTOR, 1e-3)
    model = pin.buildModelFromUrdf(str(TRUE_URDF))
    data = model.createData()
    for _ in range(50):
        q, qd, qdd = RNG.uniform(-1.5, 1.5, (3, 3))
        np.testing.assert_allclose(
            pin.rnea(model, data, q, qd, qdd), plant.inverse_dynamics(q, qd, qdd), atol=1e-8
        )
    plant.close()


@pytest.mark.parametrize("payload_kg", [0.0, 1.0])
def test_a_plant_step_is_semi_implicit_euler_of_the_model_with_rotor_inertia(payload_kg) -> None:
    """PyBullet, armature shaping and payload together give the model's acceleration."""
    plant = A460Plant(A460_MOTOR, 1e-3)
    plant.set_payload(payload_kg)
    model, data = _true_model(payload_kg)
    for _ in range(20):
        q, qd = RNG.uniform(-1.0, 1.0, 3), RNG.uniform(-1.0, 1.0, 3)
        tau = RNG.uniform(-20.0, 20.0, 3)
        plant.reset(q, qd)
        plant.step(tau)
        qd_next = qd + 1e-3 * pin.aba(model, data, q, qd, tau)
        np.testing.assert_allclose(plant.qd, qd_next, atol=1e-10)
        np.testing.assert_allclose(plant.q, q + 1e-3 * qd_next, atol=1e-12)
    plant.close()


def test_with_zero_volts_the_arm_falls_as_the_model_predicts() -> None:
    """Shorted motors brake the fall by back-EMF; integrate that model independently."""
    motor = A460_MOTOR.replace(L=0.0)  # quasi-static current: i = (0 - Ke N qd) / R
    env = gym.make(FIG8, motor=motor, sensor_noise=0.0, n_cycles=None, plant="ideal")
    _, info = env.reset(seed=0)
    model, data = _true_model()
    q, qd = info["q"].copy(), info["qd"].copy()
    m = motor
    for _ in range(1500):
        _, _, terminated, _, info = env.step(np.zeros(3, dtype=np.float32))
        i = np.clip(-m.Ke * m.N * qd / m.R, -m.i_max, m.i_max)
        friction = m.N * (m.b_visc * m.N * qd + m.F_coulomb * np.tanh(m.N * qd / m.omega_c))
        qd = qd + 1e-3 * pin.aba(model, data, q, qd, m.N * m.Kt * i - friction)
        q = q + 1e-3 * qd
        assert not terminated
    np.testing.assert_allclose(info["q"], q, atol=1e-9)
    start = env.unwrapped.reference.sample(0)[:3]
    assert info["q"][1] - start[1] > 0.05  # the shoulder has dropped forward under gravity
    assert abs(info["qd"][1]) < 1.0  # ... and is braked to a slow sink


def _track(model: RigidBodyModel, feedback: bool) -> np.ndarray:
    """RMS task error (mm) of one figure-8 cycle under the model's feedforward (+ PD)."""
    env = gym.make(FIG8, sensor_noise=0.0, n_cycles=1, plant="ideal")
    obs, info = env.reset(seed=0)
    errors = []
    while True:
        o = obs.astype(np.float64)
        u = model.volts(o[6:9], o[9:12], o[12:15])
        if feedback:
            u += 200.0 * (o[6:9] - o[0:3]) + 4.0 * (o[9:12] - o[3:6])
        obs, _, terminated, truncated, info = env.step(u.astype(np.float32))
        if info["cycle"] >= 0:
            errors.append(info["x"] - info["x_d"])
        if terminated or truncated:
            break
    return 1000.0 * np.sqrt(np.mean(np.square(errors), axis=0))


def test_true_model_feedforward_tracks_the_figure8_within_1mm() -> None:
    """Open loop, no feedback: the drive model and the plant agree."""
    true_rms = _track(RigidBodyModel(TRUE_URDF, A460_MOTOR), feedback=False)
    assert np.all(true_rms < 1.0), true_rms
    # The controllers' nominal model, even with PD feedback, is clearly worse.
    nominal_rms = _track(nominal_model(), feedback=True)
    assert nominal_rms.mean() > 5 * true_rms.mean(), (true_rms, nominal_rms)


def test_payload_makes_the_arm_sag_under_the_same_feedforward() -> None:
    model = RigidBodyModel(TRUE_URDF, A460_MOTOR)
    env = gym.make(FIG8, sensor_noise=0.0, n_cycles=None, plant="ideal")
    obs, _ = env.reset(seed=0)
    sag = []
    for k in range(600):
        if k == 200:
            env.unwrapped.set_payload(1.0)
        o = obs.astype(np.float64)
        u = model.volts(o[6:9], o[9:12], o[12:15]) + 200.0 * (o[6:9] - o[0:3])
        obs, _, _, _, info = env.step(u.astype(np.float32))
        sag.append(info["x_d"][2] - info["x"][2])
        assert info["payload_kg"] == (1.0 if k >= 200 else 0.0)
    assert max(sag[:200]) < 1e-4 and np.mean(sag[-100:]) > 1e-3  # > 1 mm once the load is on


def test_drive_current_lag_limit_and_friction() -> None:
    m = A460_MOTOR
    drive = MotorDrive(m, 1e-3)
    qd = np.zeros(3)
    volts = np.array([2.0, -2.0, 0.0])
    currents = [drive.step(volts, qd)[1] for _ in range(20)]
    # first-order lag with L/R = 1 ms towards V/R
    assert currents[0][0] == pytest.approx(0.8 * (1 - (1 - np.exp(-1.0))), rel=1e-9)
    assert currents[-1][0] == pytest.approx(0.8, rel=1e-6) and currents[-1][1] == pytest.approx(
        -0.8, rel=1e-6
    )
    for _ in range(3):  # the current needs a few L/R to reach the limit
        tau, current, limited = drive.step(np.array([32.0, 32.0, 32.0]), qd)
    assert limited.tolist() == [True, True, True]
    np.testing.assert_allclose(np.abs(current), m.i_max)
    np.testing.assert_allclose(tau, m.N * m.Kt * m.i_max)
    drive.reset()
    tau, _, _ = drive.step(np.zeros(3), np.array([0.5, -0.5, 0.0]))
    assert tau[0] < 0 < tau[1] and tau[2] == 0.0  # back-EMF and friction oppose motion


def test_motor_parameters_validate_and_replace() -> None:
    with pytest.raises(ValueError, match="R="):
        A460_MOTOR.replace(R=0.0)
    with pytest.raises(TypeError, match="unknown motor parameter"):
        A460_MOTOR.replace(Kx=1.0)
    assert A460_MOTOR.replace(Kt=0.09).Kt.tolist() == [0.09] * 3
    np.testing.assert_allclose(A460_MOTOR.armature, 0.5)  # 5e-5 kg m^2 * 100^2


def test_encoders_quantise_and_differentiate() -> None:
    enc = Encoders(A460_COUNTS_PER_REV, 0.0, 1e-3)
    rng = np.random.default_rng(0)
    res = 2 * np.pi / 400_000
    q0 = np.array([0.1, -0.2, 0.3])
    enc.reset(q0, rng)
    q_meas, qd_meas = enc.read(q0 + np.array([res * 0.4, res * 1.6, 0.0]), rng)
    assert np.all(np.abs(q_meas / res - np.round(q_meas / res)) < 1e-6)
    assert np.all(np.abs(q_meas - q0) <= 2 * res)
    # velocities come in steps of one count per period
    np.testing.assert_allclose(qd_meas * 1e-3 / res, np.round(qd_meas * 1e-3 / res), atol=1e-6)
    noisy = Encoders(A460_COUNTS_PER_REV, 5.0, 1e-3)
    noisy.reset(q0, rng)
    spread = np.std([noisy.read(q0, rng)[0] for _ in range(500)], axis=0) / res
    assert np.all((spread > 4.0) & (spread < 6.0))


def _pinocchio_tool_position(q: np.ndarray) -> np.ndarray:
    """Forward kinematics by Pinocchio's frame placements, independent of the closed form."""
    model = pin.buildModelFromUrdf(str(TRUE_URDF))
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId("tool")].translation.copy()


@pytest.mark.parametrize("path", [Figure8(), VerticalCircle()], ids=["figure8", "circle"])
def test_reference_has_analytic_derivatives_and_starts_at_rest(path) -> None:
    """q_d from the IK; qd_d and qdd_d against central differences of those q_d."""
    kin = ArmKinematics()
    ref = build_reference(path, kin, Tc=8.0, dt=1e-3, lead_in=1.0)
    rows = ref.rows
    np.testing.assert_array_equal(rows[0, 3:9], 0.0)  # at rest, no acceleration
    # central differences of q: O(dt^2) truncation, far below the tolerances at this Tc
    qd_fd = (rows[2:, 0:3] - rows[:-2, 0:3]) / 2e-3
    qdd_fd = (rows[2:, 0:3] - 2 * rows[1:-1, 0:3] + rows[:-2, 0:3]) / 1e-6
    np.testing.assert_allclose(qd_fd, rows[1:-1, 3:6], atol=1e-6)
    np.testing.assert_allclose(qdd_fd, rows[1:-1, 6:9], atol=1e-3)
    for row in rows[::400]:
        np.testing.assert_allclose(_pinocchio_tool_position(row[:3]), row[9:12], atol=1e-12)


def test_circle_lies_on_its_circle_in_its_plane() -> None:
    """Every desired point of the circle: x = 0.55 m, distance 0.08 m from (y, z) = (0, 0.40) m,
    and one full turn per cycle."""
    ref = build_reference(VerticalCircle(), ArmKinematics(), Tc=8.0, dt=1e-3, lead_in=1.0)
    x_d = ref.rows[:, 9:12]
    np.testing.assert_allclose(x_d[:, 0], 0.55, atol=1e-15)
    np.testing.assert_allclose(np.hypot(x_d[:, 1], x_d[:, 2] - 0.40), 0.08, atol=1e-15)
    angle = np.unwrap(np.arctan2(ref.cycle[:, 10], -(ref.cycle[:, 11] - 0.40)))
    assert angle[-1] - angle[0] == pytest.approx(2 * np.pi * (1 - 1 / 8000), abs=1e-9)


def test_closed_form_forward_kinematics_matches_pinocchio() -> None:
    kin = ArmKinematics()
    for q in RNG.uniform(-2.0, 2.0, (100, 3)):
        np.testing.assert_allclose(kin.fk(q), _pinocchio_tool_position(q), atol=1e-12)


def test_figure8_spectrum_has_y_at_twice_the_frequency_of_x() -> None:
    ref = build_reference(Figure8(), ArmKinematics(), Tc=8.0, dt=1e-3, lead_in=1.0)
    cycle = ref.cycle[:, 9:12]
    spectrum_x = np.abs(np.fft.rfft(cycle[:, 0] - cycle[:, 0].mean()))
    spectrum_y = np.abs(np.fft.rfft(cycle[:, 1] - cycle[:, 1].mean()))
    assert np.argmax(spectrum_x) == 1 and np.argmax(spectrum_y) == 2


def test_inverse_kinematics_round_trip_and_reach() -> None:
    kin = ArmKinematics()
    for _ in range(100):  # the elbow-up branch with the tool in front of the waist
        q = RNG.uniform([-3.0, 0.05, 0.05], [3.0, 1.5, 1.9])
        np.testing.assert_allclose(kin.ik(kin.fk(q)), q, atol=1e-9)
    with pytest.raises(ValueError, match="out of reach"):
        kin.ik(np.array([1.0, 0.0, 0.3]))


def test_rigid_body_model_terms_add_up_to_eq1() -> None:
    """torque = M(q) qdd + C(q, qd) + G(q) (+ friction), and volts invert the drive."""
    model = RigidBodyModel(TRUE_URDF, A460_MOTOR)
    for _ in range(10):
        q, qd, qdd = RNG.uniform(-1.0, 1.0, (3, 3))
        tau = model.torque(q, qd, qdd)
        np.testing.assert_allclose(
            tau, model.mass_matrix(q) @ qdd + model.nonlinear_effects(q, qd), atol=1e-10
        )
        np.testing.assert_allclose(
            model.nonlinear_effects(q, np.zeros(3)), model.gravity(q), atol=1e-10
        )
        v = model.volts(q, qd, qdd)
        m = A460_MOTOR
        np.testing.assert_allclose(m.N * m.Kt * (v - m.Ke * m.N * qd) / m.R, tau, atol=1e-10)


def test_components_keep_their_state_in_given_storage() -> None:
    block = np.zeros((6, 3))
    plant = A460Plant(A460_MOTOR, 1e-3, state=block[0:2])
    drive = MotorDrive(A460_MOTOR, 1e-3, current=block[2])
    encoders = Encoders(A460_COUNTS_PER_REV, 0.0, 1e-3, reading=block[3:5])
    q0 = np.array([0.1, 0.5, 1.0])
    plant.reset(q0, np.zeros(3))
    encoders.reset(q0, np.random.default_rng(0))
    tau, _, _ = drive.step(np.array([5.0, 5.0, 5.0]), plant.qd)
    plant.step(tau)
    np.testing.assert_array_equal(block[0], plant.q)
    assert block[1, 1] != 0.0 and block[2, 0] == drive.current[0] != 0.0
    np.testing.assert_allclose(block[3], q0, atol=2 * np.pi / A460_COUNTS_PER_REV)
    plant.close()
    for bad in (np.zeros(2), np.zeros(3, dtype=np.float32), np.zeros((3, 2)).T[0]):
        with pytest.raises(ValueError, match="current storage"):
            MotorDrive(A460_MOTOR, 1e-3, current=bad)
    with pytest.raises(ValueError, match="reading storage"):
        Encoders(A460_COUNTS_PER_REV, 0.0, 1e-3, reading=np.zeros((3, 2)))
