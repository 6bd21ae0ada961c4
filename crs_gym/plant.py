"""The simulated arm: PyBullet rigid bodies, the reflected rotor inertia, and the payload.

PyBullet has no joint armature, so the plant adds the drives' reflected rotor inertia ``J_a``
exactly: with Pinocchio's articulated-body algorithm on the same true model plus ``armature``,

    qdd = ABA_{M + J_a}(q, qd, tau),    tau_bullet = tau - J_a qdd,

is the torque under which PyBullet's own forward dynamics, ``M qdd + h = tau - J_a qdd``, gives
the same acceleration; PyBullet then integrates it (semi-implicit Euler, 1 ms). The payload is a
small sphere at the tool flange, set both in PyBullet (the tool link's mass) and in the Pinocchio
model, so the two keep agreeing; the controllers' nominal model never knows it.
"""

from __future__ import annotations

import functools
import struct
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet as pb
from numpy.typing import NDArray

from crs_gym.assets import TRUE_URDF
from crs_gym.buffers import state_array
from crs_gym.bullet import connect
from crs_gym.kinematics import TOOL_FRAME
from crs_gym.motor import MotorParams

#: Writes the six floats of (q, qd) into a buffer, faster than a numpy assignment from a tuple.
_PACK_STATE = struct.Struct("6d").pack_into
# The per-step calls, bound once (the step runs every simulated millisecond).
_ABA = pin.aba
_SET_MOTORS = pb.setJointMotorControlArray
_STEP = pb.stepSimulation
_GET_STATES = pb.getJointStates
_TORQUE = pb.TORQUE_CONTROL
GRAVITY = 9.81
#: Radius of the payload sphere (m); its rotational inertia is a solid sphere's, 2/5 m r^2.
PAYLOAD_RADIUS = 0.03
#: Largest payload (kg): five times the heaviest in the project's experiments (2 kg), a bound
#: of the simulation's meaning; a huge mass makes the dynamics NaN (1e308 kg did).
MAX_PAYLOAD_KG = 10.0


#: NumPy's kinds of real numbers: signed and unsigned integers and floats (not ``"b"``, bool).
_REAL_KINDS = ("i", "u", "f")


def _reals(values: NDArray[np.generic]) -> NDArray[np.float64] | None:
    """``values`` as float64 if every element is a real number (not a string, not a bool), else
    None."""
    if values.dtype.kind == "O":
        real = all(isinstance(v, (int, float, np.integer, np.floating))
                   and not isinstance(v, bool) for v in values.ravel())  # fmt: skip
    else:
        real = values.dtype.kind in _REAL_KINDS
    return np.asarray(values, dtype=np.float64) if real else None


def load_arm(cid: int, urdf: str | Path = TRUE_URDF) -> tuple[int, list[int], int]:
    """Load the arm into PyBullet client ``cid`` as the plant simulates it: fixed base, the
    URDF's own inertias (``URDF_USE_INERTIA_FROM_FILE``), no link or joint damping, even where
    the URDF declares some (the drive model owns all friction), and the default velocity
    motors off. The benchmark's raw loop
    loads it through here too, so both simulate the same dynamics.

    :return: the body id, the revolute joints' indices and the tool link's index.
    """
    robot = pb.loadURDF(
        str(urdf), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid
    )
    infos = [
        pb.getJointInfo(robot, j, physicsClientId=cid)
        for j in range(pb.getNumJoints(robot, physicsClientId=cid))
    ]
    names = [info[12].decode() for info in infos]
    joints = [j for j, info in enumerate(infos) if info[2] == pb.JOINT_REVOLUTE]
    # The fixed base never moves, so only the links' damping matters.
    for link in range(len(names)):
        pb.changeDynamics(
            robot, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
            physicsClientId=cid,
        )  # fmt: skip
    pb.setJointMotorControlArray(
        robot, joints, pb.VELOCITY_CONTROL, forces=[0.0] * 3, physicsClientId=cid
    )
    return robot, joints, names.index(TOOL_FRAME)


class A460Plant:
    """One PyBullet world with one arm, stepped by joint torques.

    :param motor: drive parameters, for the reflected rotor inertia.
    :param dt: physics step (s).
    :param urdf: the robot description simulated.
    :param gui: open PyBullet's GUI (``render_mode="human"``) instead of a headless client.
    :param state: storage for :attr:`state`, ``(2, 3)`` (allocated if None).
    :raises ValueError: for a ``state`` of another shape, dtype or layout, before any client
        is opened.
    """

    def __init__(
        self,
        motor: MotorParams,
        dt: float,
        urdf: str | Path = TRUE_URDF,
        gui: bool = False,
        state: NDArray[np.float64] | None = None,
    ) -> None:
        #: Joint angles (row 0, rad) and velocities (row 1, rad/s), updated in place each step;
        #: :attr:`q` and :attr:`qd` are views of it.
        self.state = state_array(state, (2, 3), "state")
        self.q, self.qd = self.state
        # numpy's stubs give ndarray its buffer protocol (__buffer__) only from Python 3.12 on
        flat = memoryview(self.state)  # type: ignore[arg-type]
        self._pack_state = functools.partial(_PACK_STATE, flat, 0)
        self.dt = float(dt)
        self.client = connect(gui)
        c = self.client
        self._cid = c._client
        if gui:
            c.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0)
        c.setGravity(0.0, 0.0, -GRAVITY)
        c.setTimeStep(self.dt)
        self.robot, self.joints, self.tool_link = load_arm(self._cid, urdf)

        self.model = pin.buildModelFromUrdf(str(urdf))
        self.model.armature[:] = motor.armature
        self.data = self.model.createData()
        tool = self.model.frames[self.model.getFrameId(TOOL_FRAME)]
        self._tool_joint = tool.parentJoint
        self._tool_placement = tool.placement
        self._forearm_inertia = self.model.inertias[self._tool_joint].copy()
        # The armature's torque J_a qdd, only where there is an armature (a compliant drive
        # carries its rotor on the motor side, crs_gym.drivetrain): None skips the ABA.
        self._armature = motor.armature.tolist() if np.any(motor.armature) else None
        self.payload_kg = 0.0

    def set_payload(self, kg: float) -> None:
        """Attach a point-like payload of ``kg`` at the tool flange (0 removes it).

        :raises TypeError: for a ``kg`` that is not a real number.
        :raises ValueError: for one outside ``[0, MAX_PAYLOAD_KG]`` (NaN and inf included).
        """
        if isinstance(kg, (bool, np.bool_)) or not isinstance(
            kg, (int, float, np.integer, np.floating)
        ):
            raise TypeError(
                f"payload_kg={kg!r} must be a real number (kg), got {type(kg).__name__}"
            )
        if not 0 <= kg <= MAX_PAYLOAD_KG:  # false for NaN; exact for ints of any size
            raise ValueError(
                f"payload_kg={kg!r:.40} must be a finite number in [0, {MAX_PAYLOAD_KG:g}] kg"
            )
        kg = float(kg)
        inertia = 0.4 * kg * PAYLOAD_RADIUS**2
        self.client.changeDynamics(
            self.robot, self.tool_link, mass=kg, localInertiaDiagonal=[inertia] * 3
        )
        sphere = pin.Inertia(kg, np.zeros(3), np.eye(3) * inertia)
        self.model.inertias[self._tool_joint] = self._forearm_inertia + self._tool_placement.act(
            sphere
        )
        self.payload_kg = kg

    def reset(self, q: NDArray[np.float64], qd: NDArray[np.float64]) -> None:
        """Put the arm at ``q`` (rad) moving at ``qd`` (rad/s).

        :raises ValueError: unless each is three finite real numbers (not strings or booleans);
            the plant is left as it was.
        """
        given_q, given_qd = np.asarray(q), np.asarray(qd)
        new_q, new_qd = _reals(given_q), _reals(given_qd)
        if (new_q is None or new_qd is None or new_q.shape != (3,) or new_qd.shape != (3,)
                or not np.isfinite([new_q, new_qd]).all()):  # fmt: skip
            raise ValueError(
                "reset needs q and qd of three finite numbers each, "
                f"got q={given_q!r} and qd={given_qd!r}"
            )
        for j, joint in enumerate(self.joints):
            self.client.resetJointState(self.robot, joint, new_q[j], new_qd[j])
        self.q[:] = new_q
        self.qd[:] = new_qd

    def step(self, tau: NDArray[np.float64]) -> None:
        """Apply joint torques ``tau`` (3 floats) for one step; updates :attr:`state`."""
        # This runs once per millisecond: plain floats and the raw pybullet calls (BulletClient's
        # per-call wrapper costs ~20 %), no temporary arrays.
        robot, joints, cid = self.robot, self.joints, self._cid
        forces: NDArray[np.float64] | list[float]
        if self._armature is None:  # no rotor inertia on the links: the torque as it is
            forces = tau
        else:
            d1, d2, d3 = _ABA(self.model, self.data, self.q, self.qd, tau).tolist()
            t1, t2, t3 = tau.tolist()
            a1, a2, a3 = self._armature
            forces = [t1 - a1 * d1, t2 - a2 * d2, t3 - a3 * d3]
        _SET_MOTORS(robot, joints, _TORQUE, forces=forces, physicsClientId=cid)
        _STEP(physicsClientId=cid)
        (q1, v1, _, _), (q2, v2, _, _), (q3, v3, _, _) = _GET_STATES(
            robot, joints, physicsClientId=cid
        )
        self._pack_state(q1, q2, q3, v1, v2, v3)

    def tool_position(self) -> NDArray[np.float64]:
        """The tool point in the world (m), from PyBullet's forward kinematics of the current state.

        (Without ``computeForwardKinematics`` PyBullet returns the link frame of the step's start.)
        """
        state = pb.getLinkState(
            self.robot, self.tool_link, computeForwardKinematics=1, physicsClientId=self._cid
        )
        return np.array(state[4])

    def mass_matrix(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """The joint-space inertia matrix at ``q`` (kg m^2), with the armature the plant adds."""
        M: NDArray[np.float64] = pin.crba(self.model, self.data, np.asarray(q, dtype=np.float64))
        return np.triu(M) + np.triu(M, 1).T

    def inverse_dynamics(
        self, q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """PyBullet's own inverse dynamics of the rigid bodies (no rotor inertia, no payload)."""
        return np.array(
            self.client.calculateInverseDynamics(self.robot, list(q), list(qd), list(qdd))
        )

    def render(self, width: int, height: int) -> NDArray[np.uint8]:
        """An RGB frame, ``(height, width, 3)``, headless (TinyRenderer), from a fixed camera:
        1 m from the point (0.32, 0, 0.28) m, at yaw 50 deg and pitch -25 deg (PyBullet's
        ``computeViewMatrixFromYawPitchRoll``, z up), with a 45 deg vertical field of view and
        the frame's own aspect ratio; it sees from 0.05 m to 5 m."""
        c = self.client
        view = c.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=[0.32, 0.0, 0.28],
            distance=1.0,
            yaw=50.0,
            pitch=-25.0,
            roll=0.0,
            upAxisIndex=2,
        )
        proj = c.computeProjectionMatrixFOV(
            fov=45.0, aspect=width / height, nearVal=0.05, farVal=5.0
        )
        _, _, rgba, _, _ = c.getCameraImage(width, height, view, proj, renderer=pb.ER_TINY_RENDERER)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    def add_markers(
        self, points: NDArray[np.float64], radius: float, rgba: tuple[float, ...]
    ) -> list[int]:
        """Visual-only spheres at ``points`` (no mass, no collision); returns their body ids."""
        c = self.client
        shape = c.createVisualShape(pb.GEOM_SPHERE, radius=radius, rgbaColor=list(rgba))
        return [
            c.createMultiBody(baseMass=0.0, baseVisualShapeIndex=shape, basePosition=list(p))
            for p in points
        ]

    def add_floor(self) -> int:
        """A visual-only floor for rendered frames (no mass, no collision): a 1.6 m square,
        centred under (0.2, 0) with its top at z = 0, 1 cm thick, light grey
        (0.85, 0.85, 0.82); returns its body id."""
        c = self.client
        shape = c.createVisualShape(
            pb.GEOM_BOX, halfExtents=[0.8, 0.8, 0.005], rgbaColor=[0.85, 0.85, 0.82, 1.0]
        )
        return int(
            c.createMultiBody(
                baseMass=0.0, baseVisualShapeIndex=shape, basePosition=[0.2, 0.0, -0.005]
            )
        )

    def move_marker(self, body: int, point: NDArray[np.float64]) -> None:
        """Move a marker made by :meth:`add_markers` to ``point``, unrotated."""
        self.client.resetBasePositionAndOrientation(body, list(point), [0.0, 0.0, 0.0, 1.0])

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        self.client.disconnect()
