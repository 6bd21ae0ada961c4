"""The drivetrain effects (crs_gym.drivetrain) against independent integrations of the same
equations, energy and passivity checks, and the ideal drive as the all-off case."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from crs_gym import drivetrain as dtr
from crs_gym.motor import A460_MOTOR, MotorDrive, MotorParams, drive_step_into
from crs_gym.presets import load_plant

RNG = np.random.default_rng(7)
#: One joint: the A460's drive with a current limit never reached in these runs.
MOTOR_1 = MotorParams(
    Kt=0.1, Ke=0.1, R=2.5, L=2.5e-3, J_rotor=5e-5, b_visc=1e-4, F_coulomb=0.03, N=100.0,
    V_max=32.0, i_max=50.0, n_joints=1,
)  # fmt: skip
#: The single joint's link: inertia (kg m^2) and gravity moment m g l (N m).
J_LINK, MGL = 0.3, 4.0
#: Every effect on (delay apart: a one-sample delay depends on the step, see its own test).
ALL_ON = {
    "stiffness": 1.0e4, "damping": 3.0, "ripple_amplitude": 1.5e-4, "ripple_phase": 0.5,
    "lugre_sigma0": 30.0, "lugre_sigma1": 0.02, "stiction": 0.045, "stribeck_speed": 10.0,
    "load_loss": 0.2, "joint_coulomb": 1.5, "brush_drop": 1.0, "gain_error": 0.05,
    "amp_bandwidth": 300.0, "delay_steps": 0, "temp_coeff": 0.00393, "thermal_resistance": 8.0,
    "thermal_capacity": 0.5,
}  # fmt: skip


def _command(t: float) -> float:
    """The test's command (V), sampled and held every 1 ms."""
    return 2.0 + 6.0 * np.sin(2 * np.pi * 1.5 * t)


def _values(**overrides: float) -> dict[str, np.ndarray]:
    _, values = load_plant({**ALL_ON, **overrides}, n_joints=1)
    return values


def _simulate(values, dt: float, seconds: float, motor: MotorParams = MOTOR_1, state0=None):
    """The drivetrain kernel on one joint driving a pendulum link integrated by semi-implicit
    Euler (as PyBullet does); returns per 1 ms: q, phi, current, temperature rise."""
    train = dtr.Drivetrain(values, motor, dt)
    train.reset(np.zeros(1))
    if state0 is not None:
        train.state[:] = state0
    drive = MotorDrive(motor, dt)
    q, qd = np.zeros(1), np.zeros(1)
    tau, i_mean, limited = np.zeros(1), np.zeros(1), np.zeros(1, dtype=np.bool_)
    sub = round(1e-3 / dt)
    out = []
    for k in range(round(seconds / 1e-3)):
        volts = np.array([_command(k * 1e-3)])
        for _ in range(sub):
            dtr.drivetrain_step_into(volts, q, qd, drive.current, drive.coeffs, train.params,
                                     train.state, train.out, tau, i_mean, limited)  # fmt: skip
            qd += dt * (tau - MGL * np.sin(q)) / J_LINK
            q += dt * qd
        out.append([q[0], train.state[dtr.S_PHI, 0], drive.current[0], train.state[dtr.S_TEMP, 0]])
    return np.array(out)


def _rhs(values, motor: MotorParams, command: float):
    """The module docstring's equations, continuous, for one joint at a held command."""
    p = {k: float(v[0]) for k, v in values.items()}
    N, Kt, Ke, R0, L = (float(getattr(motor, n)[0]) for n in ("N", "Kt", "Ke", "R", "L"))
    fc, b, wc, ja = (
        float(motor.F_coulomb[0]),
        float(motor.b_visc[0]),
        float(motor.omega_c[0]),
        (float(motor.armature[0])),
    )
    c = command * (1 + p["gain_error"])
    bw = 2 * np.pi * p["amp_bandwidth"]

    def f(_t, y):
        i, phi, om, z, ua, temp, q, qd = y
        v = np.sign(ua) * max(abs(ua) - p["brush_drop"], 0.0)
        R = R0 * (1 + p["temp_coeff"] * temp)
        w = N * om
        g = fc + (p["stiction"] - fc) * np.exp(-((w / p["stribeck_speed"]) ** 2))
        zd = w - p["lugre_sigma0"] * abs(w) * z / g
        friction = p["lugre_sigma0"] * z + p["lugre_sigma1"] * zd + b * w
        spring = p["stiffness"] * (phi - q + p["ripple_amplitude"] * np.sin(
            2 * N * phi + p["ripple_phase"])) + p["damping"] * (om - qd)  # fmt: skip
        tau_f = N * friction + p["load_loss"] * abs(spring) * np.tanh(w / wc)
        return [
            (v - R * i - Ke * w) / L,
            om,
            (N * Kt * i - tau_f - spring) / ja,
            zd,
            bw * (c - ua),
            (R * i * i - temp / p["thermal_resistance"]) / p["thermal_capacity"],
            qd,
            (spring - p["joint_coulomb"] * np.tanh(N * qd / wc) - MGL * np.sin(q)) / J_LINK,
        ]

    return f


def _solve_ivp(values, seconds: float, motor: MotorParams = MOTOR_1) -> np.ndarray:
    y = np.zeros(8)
    out = []
    for k in range(round(seconds / 1e-3)):
        sol = solve_ivp(_rhs(values, motor, _command(k * 1e-3)), (0.0, 1e-3), y,
                        method="DOP853", rtol=1e-10, atol=1e-12)  # fmt: skip
        y = sol.y[:, -1]
        out.append([y[6], y[1], y[0], y[5]])
    return np.array(out)


def test_all_effects_off_is_the_ideal_drive_exactly() -> None:
    _, values = load_plant("ideal")
    train = dtr.Drivetrain(values, A460_MOTOR, 1e-3)
    ideal = MotorDrive(A460_MOTOR, 1e-3)
    current_a, current_b = np.zeros(3), np.zeros(3)
    for _ in range(200):
        volts, q, qd = RNG.uniform(-32, 32, 3), RNG.uniform(-1, 1, 3), RNG.uniform(-3, 3, 3)
        a = np.zeros(3), np.zeros(3), np.zeros(3, dtype=np.bool_)
        b = np.zeros(3), np.zeros(3), np.zeros(3, dtype=np.bool_)
        dtr.drivetrain_step_into(volts, q, qd, current_a, ideal.coeffs, train.params,
                                 train.state, train.out, *a)  # fmt: skip
        drive_step_into(volts, qd, current_b, ideal.coeffs, *b)
        for x, y in zip(a, b, strict=True):  # one motor equation: bit for bit
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(current_a, current_b)


def test_single_joint_with_every_effect_matches_solve_ivp_and_converges() -> None:
    """DOP853 at rtol 1e-10 on the continuous equations is the reference: it stays within 6e-10
    of each range of Radau's at the same tolerances, in a tenth of the time (the equations are
    not stiff at these values). At 1 ms the kernel stays within 1 % of the range of the link
    and motor angles (6.4e-4 of 0.136 rad measured) and of the winding's heating, 10 % of the
    current's (it lags through L/R = 1 ms); at 0.25 ms every error falls at least 3x (4x
    measured for the angles): a consistent first-order integration of the same equations
    (frozen speeds, explicit mechanics)."""
    values, seconds = _values(), 0.4
    exact = _solve_ivp(values, seconds)
    coarse = _simulate(values, 1e-3, seconds)
    fine = _simulate(values, 2.5e-4, seconds)
    span = np.ptp(exact, axis=0)
    assert span[0] > 0.05 and span[2] > 0.5  # the joint really moves and draws current
    err_coarse = np.abs(coarse - exact).max(axis=0) / span
    err_fine = np.abs(fine - exact).max(axis=0) / span
    assert np.all(err_coarse < [0.01, 0.01, 0.1, 0.01]), err_coarse
    assert np.all(err_fine < err_coarse / 3), (err_fine, err_coarse)


def test_lugre_bristles_are_passive_and_follow_the_stribeck_curve() -> None:
    """Per step, the power into the bristles bounds the change of their stored energy
    sigma0 z^2 / 2 (Canudas de Wit et al. 1995); at a constant speed the friction settles on
    g(w) = Fc + (Fs - Fc) exp(-(w/vs)^2)."""
    s0, fc, fs, vs, dt = 30.0, 0.03, 0.045, 10.0, 1e-3
    z = 0.0
    speeds = np.concatenate([20 * np.sin(np.linspace(0, 12, 3000)), RNG.normal(0, 5, 2000)])
    for w in speeds:
        f, z_new = dtr.lugre_step(w, z, s0, 0.0, fc, fs, vs, dt)
        assert f * w * dt >= s0 * (z_new**2 - z**2) / 2 - 1e-15
        z = z_new
    for w in (-30.0, -3.0, 0.5, 8.0, 40.0):
        z = 0.0
        for _ in range(2000):
            f, z = dtr.lugre_step(w, z, s0, 0.02, fc, fs, vs, dt)
        g = fc + (fs - fc) * np.exp(-((w / vs) ** 2))
        assert f == pytest.approx(np.sign(w) * g, rel=1e-9)


def _spring_energy_run(damping: float) -> tuple[np.ndarray, float]:
    """Free two-mass oscillation (no friction, no current, no gravity): energies per step and
    the energy the damper took."""
    motor = MOTOR_1.replace(Kt=1e-12, Ke=1e-12, b_visc=0.0, F_coulomb=0.0)
    values = load_plant({"stiffness": 1.0e4, "damping": damping}, n_joints=1)[1]
    train = dtr.Drivetrain(values, motor, 1e-3)
    train.reset(np.zeros(1))
    train.state[dtr.S_PHI] = 0.01
    drive = MotorDrive(motor, 1e-3)
    q, qd = np.zeros(1), np.zeros(1)
    tau, i_mean, limited = np.zeros(1), np.zeros(1), np.zeros(1, dtype=np.bool_)
    ja = float(motor.armature[0])
    energy, dissipated = [], 0.0
    for _ in range(2000):
        rel = train.state[dtr.S_PHID, 0] - qd[0]
        dtr.drivetrain_step_into(np.zeros(1), q, qd, drive.current, drive.coeffs, train.params,
                                 train.state, train.out, tau, i_mean, limited)  # fmt: skip
        dissipated += damping * rel**2 * 1e-3
        qd += 1e-3 * tau / J_LINK
        q += 1e-3 * qd
        deflection = train.state[dtr.S_PHI, 0] - q[0]
        energy.append(0.5 * ja * train.state[dtr.S_PHID, 0] ** 2 + 0.5 * J_LINK * qd[0] ** 2
                      + 0.5 * 1.0e4 * deflection**2)  # fmt: skip
    return np.array(energy), dissipated


def test_flexspline_energy_is_conserved_without_damping_and_dissipated_with_it() -> None:
    e0 = 0.5 * 1.0e4 * 0.01**2
    energy, _ = _spring_energy_run(0.0)
    # symplectic Euler: the energy oscillates by O(omega dt) but does not drift
    assert np.all(np.abs(energy / e0 - 1) < 0.15)
    assert np.mean(energy[-300:]) == pytest.approx(np.mean(energy[:300]), rel=5e-3)
    energy, dissipated = _spring_energy_run(3.0)
    assert np.all(np.diff(energy[::50]) < 0)  # it only loses energy
    assert e0 - energy[-1] == pytest.approx(dissipated, rel=0.1)


def test_one_sample_delay_shifts_the_volts_by_one_step() -> None:
    values = load_plant({"delay_steps": 1}, n_joints=1)[1]
    train = dtr.Drivetrain(values, MOTOR_1, 1e-3)
    drive = MotorDrive(MOTOR_1, 1e-3)
    tau, i_mean, limited = np.zeros(1), np.zeros(1), np.zeros(1, dtype=np.bool_)
    commands = RNG.uniform(-10, 10, 50)
    applied = []
    for c in commands:
        dtr.drivetrain_step_into(np.array([c]), np.zeros(1), np.zeros(1), drive.current,
                                 drive.coeffs, train.params, train.state, train.out, tau,
                                 i_mean, limited)  # fmt: skip
        applied.append(train.out[dtr.O_VOLTS, 0])
    np.testing.assert_array_equal(applied, np.concatenate([[0.0], commands[:-1]]))


def test_an_unstable_stiffness_is_refused() -> None:
    with pytest.raises(ValueError, match=r"stiffness=.*too large for a stable 1 ms step"):
        dtr.Drivetrain(load_plant({"stiffness": 1e6})[1], A460_MOTOR, 1e-3)
    with pytest.raises(ValueError, match="needs a rotor inertia"):
        dtr.Drivetrain(load_plant({"stiffness": 1e4})[1], A460_MOTOR.replace(J_rotor=0.0), 1e-3)
