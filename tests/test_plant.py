"""The plant's interface by value (``crs_gym.plant``): the arm loaded from any URDF without
damping, on any client, the GUI's set-up, the payload refused, set and replaced in both models,
a step without rotor inertia, the mass matrix, a reset, the tool point, the markers and the
rendered frame's size. The dynamics with rotor inertia are in ``tests/test_env_physics.py``,
the frame's content in ``tests/test_plant_frame.py``."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet as pb
import pytest

import crs_gym.plant
from crs_gym.assets import TRUE_URDF
from crs_gym.bullet import connect, connect_raw
from crs_gym.kinematics import ArmKinematics
from crs_gym.motor import A460_MOTOR
from crs_gym.plant import GRAVITY, MAX_PAYLOAD_KG, A460Plant, load_arm

KIN = ArmKinematics()
Q = np.array([0.4, -0.3, 0.8])


@pytest.fixture
def plant():
    p = A460Plant(A460_MOTOR, 1e-3)
    yield p
    p.close()


@pytest.fixture
def other_urdf(tmp_path: Path) -> Path:
    """The true arm with a lighter forearm (2.5 kg, not 3.43) and 3 N m s/rad of damping
    declared on every joint."""
    text = TRUE_URDF.read_text()
    assert text.count('<mass value="3.43"/>') == 1
    text = text.replace('<mass value="3.43"/>', '<mass value="2.5"/>')
    text, n = re.subn(r"(<limit [^>]*/>)", r'\1<dynamics damping="3.0"/>', text)
    assert n == 3
    path = tmp_path / "other.urdf"
    path.write_text(text)
    return path


@pytest.fixture
def first_client():
    """A PyBullet client opened before the plant's, left empty: a call that forgets the
    plant's client id goes to it (PyBullet's default, the first client) and fails."""
    cid = connect_raw()
    yield cid
    pb.disconnect(physicsClientId=cid)


def file_inertias(urdf: Path) -> dict[str, tuple[float, list[float]]]:
    """Each link's mass and inertia diagonal as the URDF writes them."""
    inertias = {}
    for link in ET.parse(urdf).getroot().iter("link"):
        mass, tensor = link.find("inertial/mass"), link.find("inertial/inertia")
        if mass is not None and tensor is not None:
            diagonal = [float(tensor.attrib[k]) for k in ("ixx", "iyy", "izz")]
            inertias[link.attrib["name"]] = (float(mass.attrib["value"]), diagonal)
    return inertias


def test_the_arm_is_loaded_with_the_files_inertias_and_no_damping(other_urdf, first_client) -> None:
    cid = connect_raw()
    try:
        pb.setGravity(0.0, 0.0, -GRAVITY, physicsClientId=cid)
        pb.setTimeStep(1e-3, physicsClientId=cid)
        robot, joints, tool = load_arm(cid, other_urdf)
        infos = [pb.getJointInfo(robot, j, physicsClientId=cid) for j in joints]
        assert [info[1].decode() for info in infos] == ["waist", "shoulder", "elbow"]
        assert pb.getJointInfo(robot, tool, physicsClientId=cid)[12] == b"tool"
        inertias = file_inertias(other_urdf)
        for link in range(pb.getNumJoints(robot, physicsClientId=cid)):
            name = pb.getJointInfo(robot, link, physicsClientId=cid)[12].decode()
            mass, _, diagonal = pb.getDynamicsInfo(robot, link, physicsClientId=cid)[:3]
            assert mass == pytest.approx(inertias[name][0], abs=1e-12), name
            np.testing.assert_allclose(diagonal, inertias[name][1], atol=1e-12, err_msg=name)
        # A step without torque is the undamped forward dynamics of the file: no joint
        # damping, no link damping and no velocity motor holding the joints.
        qd = np.array([0.5, -0.4, 0.3])
        for j, qj, qdj in zip(joints, Q, qd, strict=True):
            pb.resetJointState(robot, j, qj, qdj, physicsClientId=cid)
        pb.setJointMotorControlArray(
            robot, joints, pb.TORQUE_CONTROL, forces=[0.0] * 3, physicsClientId=cid
        )
        pb.stepSimulation(physicsClientId=cid)
        model = pin.buildModelFromUrdf(str(other_urdf))
        qd_next = qd + 1e-3 * pin.aba(model, model.createData(), Q, qd, np.zeros(3))
        states = pb.getJointStates(robot, joints, physicsClientId=cid)
        np.testing.assert_allclose([s[1] for s in states], qd_next, atol=1e-10)
    finally:
        pb.disconnect(physicsClientId=cid)


def test_a_plant_simulates_the_urdf_it_is_given(other_urdf) -> None:
    plant = A460Plant(A460_MOTOR.replace(J_rotor=0.0), 1e-3, urdf=other_urdf)
    try:
        masses = {name: mass for name, (mass, _) in file_inertias(other_urdf).items()}
        for link in range(plant.client.getNumJoints(plant.robot)):
            name = plant.client.getJointInfo(plant.robot, link)[12].decode()
            assert plant.client.getDynamicsInfo(plant.robot, link)[0] == pytest.approx(
                masses[name], abs=1e-12
            ), name
    finally:
        plant.close()


def test_a_gui_plant_opens_the_gui_without_its_panels(monkeypatch) -> None:
    """The GUI itself needs a display: a headless client stands in for it, recording what the
    plant asks of the visualiser."""
    asked: list[tuple[object, ...]] = []

    class Recording:
        def __init__(self) -> None:
            self.client = connect(False)
            self.visualiser: list[tuple[object, ...]] = []

        def __getattr__(self, name: str) -> object:
            return getattr(self.client, name)

        def configureDebugVisualizer(self, *args: object) -> None:
            self.visualiser.append(args)

    def fake_connect(*args: object) -> Recording:
        asked.append(args)
        return Recording()

    monkeypatch.setattr(crs_gym.plant, "connect", fake_connect)
    for gui in (True, False):
        plant = A460Plant(A460_MOTOR, 1e-3, gui=gui)
        try:
            assert asked.pop() == (gui,)
            assert plant.client.visualiser == ([(pb.COV_ENABLE_GUI, 0)] if gui else [])
        finally:
            plant.close()


@pytest.mark.parametrize("kg, kind", [(True, "bool"), ("1", "str"), (None, "NoneType")])
def test_a_payload_that_is_no_real_number_is_a_type_error(plant, kg, kind) -> None:
    message = rf"^payload_kg={kg!r} must be a real number \(kg\), got {kind}$"
    with pytest.raises(TypeError, match=message):
        plant.set_payload(kg)


@pytest.mark.parametrize("kg", [-0.1, math.nan, math.inf, 10.5, 10**400])
def test_a_payload_outside_its_range_is_refused(plant, kg) -> None:
    message = r" must be a finite number in \[0, 10\] kg$"
    with pytest.raises(ValueError, match=rf"^payload_kg={kg!r:.40}{message}"):
        plant.set_payload(kg)
    assert plant.payload_kg == 0.0


def test_the_payload_adds_a_point_mass_at_the_tool_to_the_model(plant) -> None:
    plant.set_payload(MAX_PAYLOAD_KG)  # the limit itself is accepted
    plant.set_payload(np.int64(2))
    assert plant.payload_kg == 2.0 and isinstance(plant.payload_kg, float)
    bare = A460Plant(A460_MOTOR, 1e-3)
    try:
        # A point mass m at the tool point adds m Jp^T Jp (its sphere's own 2/5 m r^2 is 0.7 g m^2).
        jp = KIN.jacobian(Q)
        added = plant.mass_matrix(Q) - bare.mass_matrix(Q)
        np.testing.assert_allclose(added, 2.0 * jp.T @ jp, atol=2e-3)
        plant.set_payload(0.0)  # replacing, not adding: no payload is the bare arm again
        np.testing.assert_allclose(plant.mass_matrix(Q), bare.mass_matrix(Q), atol=1e-12)
    finally:
        bare.close()


@pytest.mark.parametrize("kind", [np.float32, object, int])
def test_the_mass_matrix_takes_an_array_of_any_real_numbers(plant, kind) -> None:
    q = np.array([1, -1, 2]) if kind is int else Q.astype(kind)
    M = plant.mass_matrix(np.array(q, dtype=np.float64))
    np.testing.assert_array_equal(plant.mass_matrix(q), M)


def test_state_storage_of_another_shape_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"^state storage must be .* of shape \(2, 3\), got "):
        A460Plant(A460_MOTOR, 1e-3, state=np.zeros((3, 2)))


def test_the_mass_matrix_is_the_true_models_with_the_rotor_inertia(plant) -> None:
    model = pin.buildModelFromUrdf(str(TRUE_URDF))
    data = model.createData()
    rigid = pin.crba(model, data, Q)
    rigid = np.triu(rigid) + np.triu(rigid, 1).T
    M = plant.mass_matrix(Q)
    np.testing.assert_allclose(M, rigid + np.diag([0.5] * 3), atol=1e-12)  # J_rotor N^2
    np.testing.assert_array_equal(M, M.T)


def test_without_rotor_inertia_a_step_is_pybullets_forward_dynamics() -> None:
    plant = A460Plant(A460_MOTOR.replace(J_rotor=0.0), 1e-3)
    try:
        model = pin.buildModelFromUrdf(str(TRUE_URDF))
        data = model.createData()
        qd, tau = np.array([0.2, -0.1, 0.3]), np.array([5.0, -20.0, 8.0])
        plant.reset(Q, qd)
        plant.step(tau)
        qd_next = qd + 1e-3 * pin.aba(model, data, Q, qd, tau)  # no armature
        np.testing.assert_allclose(plant.qd, qd_next, atol=1e-10)
        np.testing.assert_allclose(plant.q, Q + 1e-3 * qd_next, atol=1e-12)
    finally:
        plant.close()


def test_a_plant_after_another_client_steps_its_own_world(first_client) -> None:
    """Every call names the plant's client: here the first client is another, empty one. After
    a step the tool point is the new state's (PyBullet's link frames are the step's start
    unless it computes the forward kinematics)."""
    plant = A460Plant(A460_MOTOR, 1e-3)
    try:
        assert plant._cid != first_client
        qd = np.array([0.5, -0.4, 0.3])
        plant.reset(Q, qd)
        plant.step(np.zeros(3))
        np.testing.assert_allclose(plant.q, Q + 1e-3 * plant.qd, atol=1e-12)
        assert not np.allclose(plant.qd, qd, rtol=0.0, atol=1e-6)  # gravity acted
        np.testing.assert_allclose(plant.tool_position(), KIN.fk(plant.q), atol=1e-9)
        assert np.linalg.norm(KIN.fk(plant.q) - KIN.fk(Q)) > 1e-4
    finally:
        plant.close()


@pytest.mark.parametrize(
    "q, qd",
    [([0.1, 0.2], [0.0] * 3), ([0.1] * 4, [0.0] * 3), ([0.1] * 3, [0.0] * 2),
     ([0.1, math.nan, 0.1], [0.0] * 3), ([0.1] * 3, [0.0, 0.0, math.inf]),
     (["0.1", "0.2", "0.3"], [0.0] * 3), ([0.1] * 3, [True, False, True]),
     (np.array([0.1, "0.2", 0.3], dtype=object), [0.0] * 3)],
)  # fmt: skip
def test_a_reset_to_other_than_three_finite_numbers_is_refused_and_changes_nothing(
    plant, q, qd
) -> None:
    plant.reset(Q, np.array([0.1, 0.2, -0.3]))
    before = plant.state.copy()
    message = r"^reset needs q and qd of three finite numbers each, got q=array\(.*\) and qd="
    with pytest.raises(ValueError, match=message):
        plant.reset(np.array(q), np.array(qd))
    np.testing.assert_array_equal(plant.state, before)
    states = pb.getJointStates(plant.robot, plant.joints, physicsClientId=plant._cid)
    np.testing.assert_array_equal([[s[0] for s in states], [s[1] for s in states]], before)


@pytest.mark.parametrize("kind", [object, int, np.uint8])
def test_a_reset_takes_arrays_of_any_real_numbers(plant, kind) -> None:
    integers = {int: ([1, -1, 2], [0, 1, -1]), np.uint8: ([1, 0, 2], [0, 1, 3])}
    q, qd = (np.array(v) for v in integers.get(kind, (Q, Q / 2)))
    plant.reset(q.astype(kind), qd.astype(kind))
    np.testing.assert_array_equal(plant.state, [q, qd])
    states = pb.getJointStates(plant.robot, plant.joints, physicsClientId=plant._cid)
    np.testing.assert_array_equal([[s[0] for s in states], [s[1] for s in states]], [q, qd])


def test_a_reset_sets_both_pybullet_and_the_state(plant) -> None:
    plant.reset(Q, np.array([0.1, 0.2, -0.3]))
    np.testing.assert_array_equal(plant.state, [Q, [0.1, 0.2, -0.3]])
    states = pb.getJointStates(plant.robot, plant.joints, physicsClientId=plant._cid)
    np.testing.assert_allclose([s[0] for s in states], Q, atol=1e-15)
    np.testing.assert_allclose([s[1] for s in states], [0.1, 0.2, -0.3], atol=1e-15)
    np.testing.assert_allclose(plant.tool_position(), KIN.fk(Q), atol=1e-9)


def test_markers_lie_where_they_are_put_and_move(plant) -> None:
    points = np.array([[0.5, 0.0, 0.3], [0.6, 0.1, 0.2]])
    bodies = plant.add_markers(points, 0.01, (1.0, 0.0, 0.0, 1.0))
    assert len(bodies) == 2
    for body, point in zip(bodies, points, strict=True):
        position, _ = plant.client.getBasePositionAndOrientation(body)
        np.testing.assert_allclose(position, point, atol=1e-12)
        assert plant.client.getDynamicsInfo(body, -1)[0] == 0.0  # no mass
    plant.move_marker(bodies[1], np.array([0.1, 0.2, 0.3]))
    position, orientation = plant.client.getBasePositionAndOrientation(bodies[1])
    np.testing.assert_allclose(position, [0.1, 0.2, 0.3], atol=1e-12)
    np.testing.assert_array_equal(orientation, [0.0, 0.0, 0.0, 1.0])  # moved, not turned


def test_a_frame_is_rgb_of_the_asked_size_and_shows_the_arm_on_its_floor(plant) -> None:
    empty = plant.render(48, 32)
    assert empty.shape == (32, 48, 3) and empty.dtype == np.uint8
    plant.add_floor()
    floor = plant.render(48, 32)
    assert (floor != empty).any()  # the floor is in view
    plant.reset(np.array([0.0, 0.6, 0.6]), np.zeros(3))
    assert (plant.render(48, 32) != floor).any()  # and so is the arm


def test_a_closed_plant_is_disconnected() -> None:
    plant = A460Plant(A460_MOTOR, 1e-3)
    cid = plant._cid
    plant.close()
    assert not pb.isConnected(physicsClientId=cid)
