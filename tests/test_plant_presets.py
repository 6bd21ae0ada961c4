"""Plant presets and the env with drivetrain effects: files, errors, motor-side encoders, info."""

from __future__ import annotations

import hashlib
import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from crs_gym.drivetrain import PARAMS
from crs_gym.presets import PRESETS, load_plant, plant_digest, preset_path
from tests.helpers import FIG8, pd_volts
from tests.test_env_api import assert_pickled_copy_continues

RES = 2 * np.pi / 400_000  # one encoder count at the joint (rad)


@pytest.mark.parametrize("name", PRESETS)
def test_every_preset_value_has_its_origin_and_lies_in_its_typical_range(name: str) -> None:
    doc = json.loads(preset_path(name).read_text())
    assert set(doc["parameters"]) == set(PARAMS)
    for key, entry in doc["parameters"].items():
        assert entry["source"].strip(), key
        if "typical" in entry:
            lo, hi = entry["typical"]
            assert np.all(
                (lo <= np.asarray(entry["value"])) & (np.asarray(entry["value"]) <= hi)
            ), key
    # ideal has nothing to calibrate; literature is typical values; paper is fitted to Table 1
    assert doc["calibrated"] is (name != "literature")


@pytest.mark.parametrize(
    "spec, error, message",
    [
        ({"stifness": 1e4}, ValueError, r"unknown plant parameter\(s\) \['stifness'\]; valid:"),
        ({"base": "real"}, ValueError, "plant base='real' must be one of"),
        ({"damping": "high"}, TypeError, "plant parameter damping='high' must be a number"),
        ({"damping": [1.0, 2.0]}, ValueError, "must be one number or 3 numbers"),
        ({"load_loss": 1.0}, ValueError, r"load_loss=\[1.0, 1.0, 1.0\] must be < 1"),
        ({"delay_steps": 2}, ValueError, "delay_steps=.* must be 0 or 1"),
        ({"stiffness": -1.0}, ValueError, "stiffness=.* must be >= 0"),
        ({"lugre_sigma0": 30.0, "stiction": 0.0}, ValueError, "stiction=.* must be > 0 where"),
        ("realistic", ValueError, "plant='realistic' is not a preset"),
        (3, TypeError, "plant=3 must be a preset name, a path or a mapping, got int"),
        ("missing.json", FileNotFoundError, "plant file 'missing.json' does not exist"),
    ],
)
def test_bad_plants_raise_naming_what_is_wrong(spec, error, message: str) -> None:
    with pytest.raises(error, match=message):
        gym.make(FIG8, plant=spec)


def test_a_plant_file_with_a_base_and_a_mapping_give_the_same_values(tmp_path) -> None:
    path = tmp_path / "stiff.json"
    path.write_text(json.dumps({"base": "paper", "parameters": {"stiffness": {"value": 2e4}}}))
    name, from_file = load_plant(path)
    _, from_mapping = load_plant({"base": "paper", "stiffness": 2e4})
    _, paper = load_plant("paper")
    assert name == "stiff"
    for key in PARAMS:
        np.testing.assert_array_equal(from_file[key], from_mapping[key])
        if key != "stiffness":
            np.testing.assert_array_equal(from_file[key], paper[key])
    np.testing.assert_array_equal(from_file["stiffness"], [2e4] * 3)

    digest = plant_digest(path)
    assert digest == plant_digest({"base": "paper", "stiffness": [2e4] * 3})
    assert digest != plant_digest("paper")


def test_the_plant_digest_tells_parameters_apart_not_names(tmp_path) -> None:
    """Equal values under another name or form give the same digest; one value moved by one
    ulp gives another. Independent expectation: SHA-256 over the names and float64 bytes."""
    copy = tmp_path / "renamed.json"
    copy.write_text(preset_path("paper").read_text())
    assert plant_digest(copy) == plant_digest("paper") == plant_digest({"base": "paper"})
    assert plant_digest("paper") != plant_digest("literature") != plant_digest("ideal")
    _, values = load_plant("paper")
    expected = hashlib.sha256()
    for key in PARAMS:
        expected.update(key.encode() + values[key].astype("<f8").tobytes())
    assert plant_digest("paper") == expected.hexdigest()
    nudged = {"base": "paper", "load_loss": np.nextafter(values["load_loss"], 1.0).tolist()}
    assert plant_digest(nudged) != plant_digest("paper")


def test_the_default_plant_is_the_paper_preset() -> None:
    default, paper = gym.make(FIG8), gym.make(FIG8, plant="paper")
    assert default.unwrapped.plant_name == "paper"
    assert default.unwrapped.drivetrain is not None
    obs_a, _ = default.reset(seed=0)
    obs_b, _ = paper.reset(seed=0)
    for _ in range(200):
        obs_a, r_a, *_ = default.step(pd_volts(obs_a))
        obs_b, r_b, *_ = paper.step(pd_volts(obs_b))
        np.testing.assert_array_equal(obs_a, obs_b)
        assert r_a == r_b
    ideal = gym.make(FIG8, plant="ideal")
    assert ideal.unwrapped.drivetrain is None


def test_the_controllers_default_gains_are_the_ones_chosen_with_the_default_preset() -> None:
    from agents.pd import KD_DEFAULT, KP_DEFAULT

    gains = json.loads(preset_path("paper").read_text())["gains"]
    assert list(KP_DEFAULT) == gains["kp"] and list(KD_DEFAULT) == gains["kd"]
    ideal = json.loads(preset_path("ideal").read_text())["gains"]
    assert ideal["kp"] != gains["kp"]  # the ideal plant's runs name theirs explicitly


def test_paper_plant_reads_the_motor_side_and_reports_its_effects() -> None:
    env = gym.make(FIG8, plant="paper", sensor_noise=0.0)
    obs, info = env.reset(seed=0)
    extra = {"motor_angle", "spring_torque", "friction_torque", "motor_volts", "winding_temp_rise"}
    assert extra <= set(info)
    deflections = []
    for _ in range(1500):
        obs, _, terminated, _, info = env.step(pd_volts(obs))
        assert not terminated
        # the observation is the motor angle / N, quantised; not the link angle
        np.testing.assert_allclose(obs[0:3], RES * np.round(info["motor_angle"] / RES), atol=1e-6)
        deflections.append(info["motor_angle"] - info["q"])
    stiffness = load_plant("paper")[1]["stiffness"]
    # the shoulder's flexspline winds up under gravity: tens of counts between motor and link
    assert np.abs(np.mean(deflections[-200:], axis=0)[1]) > 20 * RES
    # the link's torque is the flexspline's K times the deflection, within its ripple, damping
    # and the link-side friction
    values = load_plant("paper")[1]
    ripple = stiffness * values["ripple_amplitude"]
    spring_part = stiffness * (info["motor_angle"] - info["q"])
    bound = ripple + values["joint_coulomb"] + 1.0
    assert np.all(np.abs(info["spring_torque"] - spring_part) < bound)
    assert np.all(info["winding_temp_rise"] > 0)  # the windings warm up
    # the delay and the electronics: the armature volts differ from the command
    assert np.all(np.abs(info["motor_volts"] - info["volts"]) > 1e-3)


def test_paper_plant_is_deterministic_pickles_and_passes_the_checker() -> None:
    env = gym.make(FIG8, plant="paper", normalize_action=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    base = gym.make(FIG8, plant="paper").unwrapped
    obs, _ = base.reset(seed=2)
    for _ in range(300):
        obs, *_ = base.step(pd_volts(obs))
    info, info_clone = assert_pickled_copy_continues(base, obs, 300)
    np.testing.assert_array_equal(info["friction_torque"], info_clone["friction_torque"])


def test_the_flexspline_stability_bound_counts_the_link_inertia() -> None:
    """2e5 N m/rad passes the rotor-side bound (5e5) but not with the elbow's ~0.16 kg m^2;
    just below the bound (1e5) the arm tracks without blowing up."""
    with pytest.raises(ValueError, match=r"stiffness=\[200000.0, .* too large for a stable 1 ms"):
        gym.make(FIG8, plant={"base": "paper", "stiffness": 2e5})
    env = gym.make(FIG8, plant={"base": "paper", "stiffness": 1e5})
    obs, _ = env.reset(seed=0)
    for _ in range(1000):
        obs, _, terminated, _, info = env.step(pd_volts(obs))
        assert not terminated
    assert np.all(np.abs(info["spring_torque"]) < 50.0)
