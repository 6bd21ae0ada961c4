"""The CRS A460 tracking environment: motor voltages in, encoder readings out."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numba
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from crs_gym.kinematics import ArmKinematics
from crs_gym.motor import A460_MOTOR, MotorDrive, MotorParams
from crs_gym.plant import A460Plant
from crs_gym.sensors import A460_COUNTS_PER_REV, Encoders
from crs_gym.trajectory import Figure8, VerticalCircle, build_reference

DT = 1e-3
PATHS = {"figure8": Figure8, "circle": VerticalCircle}
#: Observation layout: name -> slice of the flat observation vector.
OBS_SLICES = {
    "q": slice(0, 3),
    "qd": slice(3, 6),
    "q_d": slice(6, 9),
    "qd_d": slice(9, 12),
    "qdd_d": slice(12, 15),
}
_Q_MARGIN = 0.2  # rad beyond the joint limits that the measured-angle bounds allow
_QD_OBS_MAX = 10.0  # rad/s, bound of the measured velocity (a velocity register saturates here)
_QDD_D_MAX = 50.0  # rad/s^2, the largest desired acceleration a trajectory may ask for
_HUMAN_RENDER_EVERY = 20  # 1 ms steps between GUI updates in render_mode="human" (50 Hz)
_ERROR_SCALE = np.deg2rad(1.0)  # rad; a 1 deg error on one joint costs 1 per step


class A460Env(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """The first three joints of a CRS A460 arm tracking a task-space path with motor voltages.

    The plant is simulated in PyBullet at 1 ms (the paper's control period, Sec. 5.1): the
    commanded voltages drive DC motors through 100:1 gearboxes (:mod:`crs_gym.motor`), the arm
    moves as rigid bodies plus the motors' reflected rotor inertia (:mod:`crs_gym.plant`), and
    the controller sees only encoder readings (:mod:`crs_gym.sensors`) and the reference.

    ## Action space
    ``Box(-32, 32, (3,), float32)``: armature voltage (V) of the waist, shoulder and elbow
    motors. Values beyond the supply are clipped as a real amplifier does, and
    ``info["volts_clipped"]`` says which were. NaN/inf or a wrong shape raise ``ValueError``.
    With ``normalize_action=True`` the space is ``Box(-1, 1)`` and an action is a fraction of
    the supply (``V = 32 a``), as RL libraries prefer; Gymnasium's checker recommends it and
    warns about the volts space.

    ## Observation space
    ``Box(float32, (15,))`` with finite bounds; :data:`OBS_SLICES` names the parts:

    | index | name    | meaning                                                    | unit    |
    |-------|---------|------------------------------------------------------------|---------|
    | 0-2   | q       | measured joint angles (encoder-quantised, 400,000 counts/rev) | rad   |
    | 3-5   | qd      | measured joint velocities, backward difference of ``q``    | rad/s   |
    | 6-8   | q_d     | desired joint angles at this step                          | rad     |
    | 9-11  | qd_d    | desired joint velocities (analytic)                        | rad/s   |
    | 12-14 | qdd_d   | desired joint accelerations (analytic)                     | rad/s^2 |

    Measured values are clipped to the bounds: ``q`` to the joint limits +-0.2 rad, ``qd`` to
    +-10 rad/s.

    ## Reward
    ``r = -w_track * |q_d - q|^2 / (1 deg)^2 - w_effort * |V / V_max|^2`` per 1 ms step, averaged
    over the ``frame_skip`` steps of one action, with ``(w_track, w_effort) = reward_weights``.

    ## Starting state
    At rest on the reference's first point (plus uniform noise of ``reset_noise_scale`` rad),
    zero motor current. The reference starts with a ``lead_in`` in which the path speed rises
    smoothly from zero; cycle 0 starts when it ends (``info["cycle"]`` is -1 before).

    ## Episode end
    ``terminated`` on a safety violation: a joint beyond its limit or faster than
    ``max_joint_speed``; ``info["termination"]`` says which. ``truncated`` once ``n_cycles``
    cycles are complete (``n_cycles=None``: never). The env ends its own episodes here, instead
    of a registered ``TimeLimit``, because the length depends on ``Tc``, ``lead_in`` and
    ``frame_skip``; ``gym.make(..., max_episode_steps=N)`` still adds a ``TimeLimit`` on top.

    ## Info
    | key | meaning |
    |-----|---------|
    | time, step, cycle | time (s) and 1 ms step since reset; cycle index (-1 in the lead-in) |
    | q, qd | true joint angles (rad) and velocities (rad/s), for evaluation only |
    | x, x_d | actual and desired tool position (m, world frame) |
    | tau | joint torques from the drives, motor torque less friction (N m) |
    | volts, current | applied (clipped) voltages (V) and mean motor currents (A) of the last step |
    | volts_clipped | per joint: the command was clipped to the supply |
    | current_limited | per joint: the current was at the amplifier's limit |
    | payload_kg | payload at the tool now |
    | termination | only when ``terminated``: ``"joint_limit: ..."`` or ``"overspeed: ..."`` |

    ## Arguments
    | kwarg | default | meaning |
    |-------|---------|---------|
    | trajectory | "figure8" | ``"figure8"`` (the paper's, horizontal) or ``"circle"`` (vertical) |
    | Tc | 8.0 | period of one cycle (s), a multiple of 1 ms |
    | n_cycles | 1 | cycles per episode; ``None`` for an endless episode |
    | lead_in | 1.0 | smooth start from rest before cycle 0 (s), a multiple of 1 ms |
    | path_params | None | path geometry overrides, e.g. ``{"center": (0.57, 0, 0.3), "a": 0.1}`` |
    | payload_kg | 0.0 | payload at the tool, unknown to the nominal model; also ``set_payload`` |
    | sensor_noise | 1.0 | std of encoder noise before quantising (counts); 0: quantisation only |
    | frame_skip | 1 | 1 ms steps per action (the action is held) |
    | reward_weights | (1.0, 0.001) | ``(w_track, w_effort)`` of the reward |
    | reset_noise_scale | 0.0 | uniform noise on the initial joint angles (rad) |
    | max_joint_speed | 2 pi | overspeed limit (rad/s) that terminates the episode |
    | motor | None | :class:`~crs_gym.motor.MotorParams` of the plant; the A460's by default |
    | normalize_action | False | actions in [-1, 1] (fractions of the supply), for RL |
    | render_mode | None | ``"rgb_array"`` (headless) or ``"human"`` (PyBullet GUI) |
    | width, height | 480, 360 | rendered frame size (pixels) |
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["human", "rgb_array"],
        "render_fps": 1000,
    }

    def __init__(
        self,
        trajectory: str = "figure8",
        Tc: float = 8.0,
        n_cycles: int | None = 1,
        lead_in: float = 1.0,
        path_params: dict[str, Any] | None = None,
        payload_kg: float = 0.0,
        sensor_noise: float = 1.0,
        frame_skip: int = 1,
        reward_weights: tuple[float, float] = (1.0, 1e-3),
        reset_noise_scale: float = 0.0,
        max_joint_speed: float = 2 * np.pi,
        motor: MotorParams | None = None,
        normalize_action: bool = False,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
    ) -> None:
        self._init_kwargs = {k: v for k, v in locals().items() if k not in ("self", "__class__")}
        if trajectory not in PATHS:
            raise ValueError(f"trajectory={trajectory!r} must be one of {sorted(PATHS)}")
        if n_cycles is not None and not (isinstance(n_cycles, (int, np.integer)) and n_cycles >= 1):
            raise ValueError(f"n_cycles={n_cycles!r} must be an int >= 1 or None")
        if not (isinstance(frame_skip, (int, np.integer)) and frame_skip >= 1):
            raise ValueError(f"frame_skip={frame_skip!r} must be an int >= 1")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r} must be None or one of "
                f"{self.metadata['render_modes']}"
            )
        weights = np.asarray(reward_weights, dtype=np.float64)
        if weights.shape != (2,) or not np.all(np.isfinite(weights)) or np.any(weights < 0):
            raise ValueError(f"reward_weights={reward_weights!r} must be two finite numbers >= 0")
        if not (np.isfinite(reset_noise_scale) and reset_noise_scale >= 0):
            raise ValueError(
                f"reset_noise_scale={reset_noise_scale!r} must be a finite number >= 0"
            )
        if not max_joint_speed > 0:
            raise ValueError(f"max_joint_speed={max_joint_speed!r} must be > 0 (rad/s)")
        for name, value in (("width", width), ("height", height)):
            if not (isinstance(value, (int, np.integer)) and value >= 16):
                raise ValueError(f"{name}={value!r} must be an int >= 16 (pixels)")
        try:
            path = PATHS[trajectory](**(path_params or {}))
        except TypeError as err:
            raise ValueError(
                f"path_params={path_params!r} do not fit the {trajectory!r} path: {err}"
            ) from err

        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / (DT * frame_skip))}
        self.render_mode = render_mode
        self.dt = DT * frame_skip
        self.frame_skip = int(frame_skip)
        self.n_cycles = None if n_cycles is None else int(n_cycles)
        self.reward_weights = weights
        self.reset_noise_scale = float(reset_noise_scale)
        self.max_joint_speed = float(max_joint_speed)
        self.width, self.height = int(width), int(height)
        self.motor = A460_MOTOR if motor is None else motor

        kin = ArmKinematics()
        self.reference = build_reference(path, kin, Tc, DT, lead_in)
        if np.abs(self.reference.all_rows[:, 6:9]).max() > _QDD_D_MAX:
            raise ValueError(
                f"the trajectory needs joint accelerations above {_QDD_D_MAX} rad/s^2: "
                "choose a longer Tc"
            )
        self.Tc = float(Tc)
        self.joint_lower, self.joint_upper = kin.lower, kin.upper

        self.plant = A460Plant(self.motor, DT, gui=render_mode == "human")
        self.drive = MotorDrive(self.motor, DT)
        self.encoders = Encoders(A460_COUNTS_PER_REV, sensor_noise, DT)
        self._payload_default = float(payload_kg)
        self.plant.set_payload(self._payload_default)

        self.normalize_action = bool(normalize_action)
        self._action_scale = self.motor.V_max if normalize_action else np.ones(3)
        a_max = (self.motor.V_max / self._action_scale).astype(np.float32)
        self.action_space = spaces.Box(-a_max, a_max, dtype=np.float32)
        pi = np.float32(np.pi)
        lo = np.concatenate(
            [
                self.joint_lower - _Q_MARGIN,
                [-_QD_OBS_MAX] * 3,
                self.joint_lower,
                [-pi] * 3,
                [-_QDD_D_MAX] * 3,
            ]
        )
        hi = np.concatenate(
            [
                self.joint_upper + _Q_MARGIN,
                [_QD_OBS_MAX] * 3,
                self.joint_upper,
                [pi] * 3,
                [_QDD_D_MAX] * 3,
            ]
        )
        self.observation_space = spaces.Box(
            lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32
        )
        self._obs_low, self._obs_high = self.observation_space.low, self.observation_space.high
        self._safety = np.stack(
            [self.joint_lower, self.joint_upper, np.full(3, self.max_joint_speed)]
        )
        self._geometry = np.array([kin.shoulder_height, kin.upper_arm, kin.forearm])
        self._k = 0
        self._end_step = (
            None
            if self.n_cycles is None
            else self.reference.n_lead + self.n_cycles * self.reference.n_cycle
        )
        self._q_meas = np.zeros(3)
        self._qd_meas = np.zeros(3)
        self._markers: list[int] = []

    # ------------------------------------------------------------------ episode
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start at rest on the reference; ``options={"payload_kg": m}`` sets the payload."""
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"payload_kg"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: ['payload_kg']")
        self.plant.set_payload(options.get("payload_kg", self._payload_default))
        self._k = 0
        q0 = self.reference.sample(0)[:3].copy()
        if self.reset_noise_scale > 0:
            q0 += self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, 3)
        self.plant.reset(q0, np.zeros(3))
        self.drive.reset()
        self._q_meas = self.encoders.reset(q0, self.np_random)
        self._qd_meas = np.zeros(3)
        ref = self.reference.sample(0)
        zeros = np.zeros(3)
        x = self.plant.tool_position()
        info = self._get_info(ref, x, zeros, zeros, zeros, np.zeros(3, bool), np.zeros(3, bool))
        if self.render_mode == "human":
            self.render()
        return self._get_obs(ref), info

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Hold the voltages ``action`` for ``frame_skip`` steps of 1 ms."""
        volts, clipped = self.drive.amplify(self._check_action(action), self._action_scale)
        reward = 0.0
        violation = 0
        steps_done = 0
        w_track, w_effort = self.reward_weights
        for _ in range(self.frame_skip):
            steps_done += 1
            tau, current, limited = self.drive.step(volts, self.plant.qd)
            self.plant.step(tau)
            self._k += 1
            self._q_meas, self._qd_meas = self.encoders.read(self.plant.q, self.np_random)
            ref = self.reference.sample(self._k)
            r, violation, x = _score(
                ref,
                self._q_meas,
                volts,
                self.motor.V_max,
                w_track,
                w_effort,
                self.plant.q,
                self.plant.qd,
                self._safety,
                self._geometry,
            )
            reward += r
            if violation:
                break
        termination = self._describe_violation(violation) if violation else None
        info = self._get_info(ref, x, volts, tau, current, clipped, limited)
        terminated = termination is not None
        if terminated:
            info["termination"] = termination
        truncated = self._end_step is not None and self._k >= self._end_step and not terminated
        if self.render_mode == "human" and self._k % _HUMAN_RENDER_EVERY < self.frame_skip:
            self.render()
        return self._get_obs(ref), reward / steps_done, terminated, truncated, info

    def set_payload(self, kg: float) -> None:
        """Change the tool payload now, mid-episode included (the nominal model is not told)."""
        self.plant.set_payload(kg)

    # ------------------------------------------------------------------ parts
    def _check_action(self, action: NDArray[np.float32]) -> NDArray[np.float64]:
        try:
            volts = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise ValueError(f"action {action!r} must be 3 motor voltages (V)") from err
        if volts.shape != (3,):
            raise ValueError(
                f"action must have shape (3,) (volts per joint), got shape {volts.shape}"
            )
        return volts  # finiteness is checked by the amplifier, in the same pass as clipping

    def _get_obs(self, ref: NDArray[np.float64]) -> NDArray[np.float32]:
        return _observe(self._q_meas, self._qd_meas, ref, self._obs_low, self._obs_high)

    def _describe_violation(self, violation: int) -> str:
        q, qd = self.plant.q, self.plant.qd
        j = abs(violation) - 1
        if violation > 0:
            lo, hi = np.rad2deg(self.joint_lower[j]), np.rad2deg(self.joint_upper[j])
            return (
                f"joint_limit: joint {j + 1} at {np.rad2deg(q[j]):.1f} deg, "
                f"limits [{lo:.0f}, {hi:.0f}] deg"
            )
        return (
            f"overspeed: joint {j + 1} at {qd[j]:.2f} rad/s, limit {self.max_joint_speed:.2f} rad/s"
        )

    def _get_info(
        self,
        ref: NDArray[np.float64],
        x: NDArray[np.float64],
        volts: NDArray[np.float64],
        tau: NDArray[np.float64],
        current: NDArray[np.float64],
        clipped: NDArray[np.bool_],
        limited: NDArray[np.bool_],
    ) -> dict[str, Any]:
        return {
            "time": self._k * DT,
            "step": self._k,
            "cycle": self.reference.cycle_index(self._k),
            "q": self.plant.q,  # the plant makes new arrays every step: no copy needed
            "qd": self.plant.qd,
            "x": x,
            "x_d": ref[9:12].copy(),
            "tau": tau,
            "volts": volts,
            "current": current,
            "volts_clipped": clipped,
            "current_limited": limited,
            "payload_kg": self.plant.payload_kg,
        }

    # ------------------------------------------------------------------ render / lifecycle
    def render(self) -> NDArray[np.uint8] | None:
        """An RGB frame (``rgb_array``) with the path in grey and the current target in red."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called with render_mode=None; pass render_mode='rgb_array' to make()"
            )
            return None
        if not self._markers:
            self.plant.add_floor()
            path = self.reference.cycle[:: max(1, self.reference.n_cycle // 60), 9:12]
            self._markers = self.plant.add_markers(path, 0.006, (0.3, 0.3, 0.3, 1.0))
            self._markers += self.plant.add_markers(path[:1], 0.015, (0.9, 0.1, 0.1, 1.0))
        self.plant.move_marker(self._markers[-1], self.reference.sample(self._k)[9:12])
        if self.render_mode == "rgb_array":
            return self.plant.render(self.width, self.height)
        return None

    def close(self) -> None:
        """Release the PyBullet client."""
        if getattr(self, "plant", None) is not None:
            self.plant.close()
            self.plant = None

    def __getstate__(self) -> dict[str, Any]:
        rng = self._np_random.bit_generator.state if self._np_random is not None else None
        return {
            "kwargs": self._init_kwargs,
            "k": self._k,
            "q": self.plant.q,  # the plant makes new arrays every step: no copy needed
            "qd": self.plant.qd,
            "current": self.drive.current.copy(),
            "q_prev": None if self.encoders.q_prev is None else self.encoders.q_prev.copy(),
            "q_meas": self._q_meas.copy(),
            "qd_meas": self._qd_meas.copy(),
            "payload_kg": self.plant.payload_kg,
            "payload_default": self._payload_default,
            "rng": rng,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state["kwargs"])
        self._k = state["k"]
        self.plant.reset(state["q"], state["qd"])
        self.plant.set_payload(state["payload_kg"])
        self._payload_default = state["payload_default"]
        self.drive.reset(state["current"])
        self.encoders.q_prev = state["q_prev"]
        self._q_meas, self._qd_meas = state["q_meas"], state["qd_meas"]
        if state["rng"] is not None:
            self._np_random = np.random.Generator(np.random.PCG64())
            self._np_random.bit_generator.state = state["rng"]


@numba.njit(cache=True)
def _observe(q_meas, qd_meas, ref, low, high):  # pragma: no cover - compiled
    """The flat float32 observation (layout :data:`OBS_SLICES`), clipped to its bounds."""
    obs = np.empty(15, dtype=np.float32)
    for j in range(3):
        obs[j] = q_meas[j]
        obs[3 + j] = qd_meas[j]
    for j in range(9):
        obs[6 + j] = ref[j]
    for j in range(15):
        obs[j] = min(max(obs[j], low[j]), high[j])
    return obs


@numba.njit(cache=True)
def _score(
    ref, q_meas, volts, v_max, w_track, w_effort, q, qd, safety, geometry
):  # pragma: no cover
    """Reward of one 1 ms step (see the class docstring), the first safety violation, tool position.

    The violation code is 0 for none, ``j + 1`` for joint ``j`` beyond a limit and ``-(j + 1)``
    for joint ``j`` over the speed limit. The tool position is the closed-form forward kinematics
    of :class:`~crs_gym.kinematics.ArmKinematics` (``geometry`` = shoulder height, upper arm,
    forearm), which the tests check against PyBullet's link state.
    """
    track = 0.0
    effort = 0.0
    for j in range(3):
        e = (ref[j] - q_meas[j]) / _ERROR_SCALE
        u = volts[j] / v_max[j]
        track += e * e
        effort += u * u
    violation = 0
    for j in range(3):
        if q[j] < safety[0, j] or q[j] > safety[1, j]:
            violation = j + 1
            break
        if abs(qd[j]) > safety[2, j]:
            violation = -(j + 1)
            break
    h, l2, l3 = geometry[0], geometry[1], geometry[2]
    reach = l2 * np.sin(q[1]) + l3 * np.sin(q[1] + q[2])
    x = np.empty(3)
    x[0] = reach * np.cos(q[0])
    x[1] = reach * np.sin(q[0])
    x[2] = h + l2 * np.cos(q[1]) + l3 * np.cos(q[1] + q[2])
    return -(w_track * track + w_effort * effort), violation, x
