"""The drivetrain's stability check and its set-up (``crs_gym.drivetrain``): the two bounds of
:func:`check_stable` at their edges and in their messages, and where :class:`Drivetrain` puts
the parameters and what a reset leaves. The effects' dynamics are in
``tests/test_plant_drivetrain.py``."""

from __future__ import annotations

import numpy as np
import pytest

from crs_gym import drivetrain as dtr
from crs_gym.motor import A460_MOTOR
from crs_gym.presets import load_plant

#: The A460's rotor at the joint: 5e-5 kg m^2 * 100^2.
J_A = 0.5


def _values(**given: float) -> dict[str, np.ndarray]:
    return load_plant(given)[1]


def test_the_flexspline_bound_is_k_dt2_over_the_two_inertias() -> None:
    # K dt^2 / J_a < 1 on the rotor side alone: K < 0.5 / 1e-6 = 5e5 N m/rad.
    dtr.check_stable(_values(stiffness=4.9e5), A460_MOTOR, 1e-3)
    # With a 0.5 kg m^2 link: K dt^2 (1 / J_a + 1 / J_link) < 1, K < 1 / (4 * 1e-6) = 2.5e5.
    link = np.full(3, 0.5)
    dtr.check_stable(_values(stiffness=2.4e5), A460_MOTOR, 1e-3, link)
    message = (
        r"^stiffness=\[250000\.0, 250000\.0, 250000\.0\] is too large for a stable 1 ms step "
        r"with the rotor inertia \[0\.5, 0\.5, 0\.5\] kg m\^2 \(and the link's\): keep it below "
        r"\[250000\.0, 250000\.0, 250000\.0\]$"
    )
    with pytest.raises(ValueError, match=message):  # the bound itself is refused
        dtr.check_stable(_values(stiffness=2.5e5), A460_MOTOR, 1e-3, link)
    with pytest.raises(ValueError, match=r"stable 0\.5 ms step"):  # at half the step, 4x
        dtr.check_stable(_values(stiffness=1.0e6), A460_MOTOR, 5e-4, link)
    dtr.check_stable(_values(stiffness=0.99e6), A460_MOTOR, 5e-4, link)


def test_the_flexspline_bound_is_computed_in_double_precision_at_its_edge() -> None:
    # A single-precision link inertia counts as the double it stands for: the bound below is
    # written out in float64, and a stiffness a part in 1e12 either side of it decides.
    link = np.full(3, 0.3, dtype=np.float32)
    bound = 1.0 / ((1.0 / J_A + 1.0 / float(np.float32(0.3))) * 1e-3**2)
    dtr.check_stable(_values(stiffness=bound * (1 - 1e-12)), A460_MOTOR, 1e-3, link)
    with pytest.raises(ValueError, match=r"^stiffness="):
        dtr.check_stable(_values(stiffness=bound * (1 + 1e-12)), A460_MOTOR, 1e-3, link)


def test_the_drivetrain_checks_its_bound_with_the_link_inertia_it_is_given() -> None:
    # 2.5e5 N m/rad passes the rotor-side bound (5e5) but not the one with a 0.5 kg m^2 link.
    dtr.Drivetrain(_values(stiffness=2.5e5), A460_MOTOR, 1e-3)
    with pytest.raises(ValueError, match=r"^stiffness=\[250000\.0, .*\(and the link's\)"):
        dtr.Drivetrain(_values(stiffness=2.5e5), A460_MOTOR, 1e-3, link_inertia=np.full(3, 0.5))


def test_the_bristle_damping_bound_is_sigma1_n2_dt_over_j_a() -> None:
    # sigma1 N^2 dt / J_a < 1: sigma1 < 0.5 / (1e4 * 1e-3) = 0.05 N m s/rad.
    dtr.check_stable(_values(lugre_sigma1=0.049), A460_MOTOR, 1e-3)
    message = r"^lugre_sigma1=\[0\.05, 0\.05, 0\.05\] is too large .* keep it below \[0\.05, "
    with pytest.raises(ValueError, match=message):
        dtr.check_stable(_values(lugre_sigma1=0.05), A460_MOTOR, 1e-3)
    # At 3 ms the bound is 0.5 / (1e4 * 3e-3) = 1/60, given to six decimals.
    message = r"stable 3 ms step .* keep it below \[0\.016667, 0\.016667, 0\.016667\]$"
    with pytest.raises(ValueError, match=message):
        dtr.check_stable(_values(lugre_sigma1=0.02), A460_MOTOR, 3e-3)


def test_a_compliant_joint_needs_a_rotor_and_a_rigid_one_does_not() -> None:
    no_rotor = A460_MOTOR.replace(J_rotor=0.0)
    message = r"^a compliant joint \(stiffness > 0\) needs a rotor inertia J_rotor > 0$"
    with pytest.raises(ValueError, match=message):
        dtr.check_stable(_values(stiffness=1e3), no_rotor, 1e-3)
    with pytest.raises(ValueError, match=message):  # any stiffness above zero, however small
        dtr.check_stable(_values(stiffness=0.5), no_rotor, 1e-3)
    # Rigid and without bristle damping, no bound applies (both limits are then 0).
    dtr.check_stable(_values(), no_rotor, 1e-3)


def test_the_parameters_go_to_their_rows_of_the_given_storage() -> None:
    values = _values(stiffness=1e4, damping=3.0, brush_drop=1.0, delay_steps=1)
    params = np.full((dtr.N_PARAM_ROWS, 3), np.nan)
    state, out = np.full((len(dtr.STATE), 3), np.nan), np.full((len(dtr.OUT), 3), np.nan)
    train = dtr.Drivetrain(values, A460_MOTOR, 1e-3, params, state, out)
    assert train.params is params and train.state is state and train.out is out
    names = list(dtr.PARAMS)
    for name in names:
        np.testing.assert_array_equal(params[names.index(name)], values[name], err_msg=name)
    assert params[dtr.P_K].tolist() == [1e4] * 3 and params[dtr.P_DELAY].tolist() == [1.0] * 3
    # Then J_a, L and dt.
    np.testing.assert_allclose(params[len(names) :], [[J_A] * 3, [2.5e-3] * 3, [1e-3] * 3])
    assert train.compliant and not dtr.Drivetrain(_values(), A460_MOTOR, 1e-3).compliant
    assert dtr.Drivetrain(_values(stiffness=0.5), A460_MOTOR, 1e-3).compliant
    fresh = dtr.Drivetrain(_values(), A460_MOTOR, 1e-3)
    assert fresh.params.shape == (dtr.N_PARAM_ROWS, 3)
    assert fresh.state.shape == (len(dtr.STATE), 3) and fresh.out.shape == (len(dtr.OUT), 3)


def test_a_reset_puts_the_motor_on_the_link_and_clears_the_rest() -> None:
    train = dtr.Drivetrain(_values(stiffness=1e4), A460_MOTOR, 1e-3)
    train.state[:] = 7.0
    train.out[:] = 7.0
    train.reset(np.array([0.1, -0.2, 0.3]))
    expected = np.zeros((len(dtr.STATE), 3))
    expected[list(dtr.STATE).index("phi")] = [0.1, -0.2, 0.3]
    np.testing.assert_array_equal(train.state, expected)
    np.testing.assert_array_equal(train.out, np.zeros((len(dtr.OUT), 3)))


def test_the_row_constants_follow_the_tables() -> None:
    assert dtr._rows(dtr.STATE, "temp", "phi") == (5, 0)
    assert (dtr.P_K, dtr.P_JC, dtr.P_CTH) == (0, 9, 16)
    assert (dtr.S_PHI, dtr.S_HELD, dtr.O_VOLTS) == (0, 4, 2)
    assert (dtr.P_JA, dtr.P_L, dtr.P_DT, dtr.N_PARAM_ROWS) == (17, 18, 19, 20)
