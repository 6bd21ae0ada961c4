"""The residual policy's file format: no pickle runs, wrong or broken files are refused clearly.

These tests need neither torch nor stable-baselines3: loading and running a policy is numpy.
"""

from __future__ import annotations

import base64
import io
import json
import os
import pickle
import shutil
import subprocess
import sys
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
from safetensors.numpy import save

from agents import ControlSpec, make_agent
from agents.experiments.runner import policy_conditions
from agents.residual import DEFAULT_POLICY, PolicyConditionsWarning, load_policy
from agents.residual.agent import POLICY_DIR
from agents.residual.policy import ARRAYS_FILE, META_FILE, sha256_hex
from crs_gym.presets import plant_digest
from tests.helpers import FIG8

SHIPPED = DEFAULT_POLICY.parent
SPEC = ControlSpec(dt=1e-3, v_max=np.full(3, 32.0))


class _Marker:
    """Unpickling this creates the file ``path`` (as a hostile pickle could run anything)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (open, (str(self.path), "w"))


def _plant_pickles(folder: Path, marker: Path) -> None:
    """A ``vecnormalize.pkl`` and a stable-baselines3-style ``model.zip`` that make ``marker``."""
    payload = pickle.dumps(_Marker(marker))
    (folder / "vecnormalize.pkl").write_bytes(payload)
    entry = {":type:": "<class 'abc.ABCMeta'>", ":serialized:": base64.b64encode(payload).decode()}
    data = {"policy_class": entry}
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr("data", json.dumps(data))
    (folder / "model.zip").write_bytes(buffer.getvalue())


def _copy(name: str, tmp_path: Path) -> Path:
    dest = tmp_path / name
    shutil.copytree(SHIPPED / name, dest)
    return dest


def _rewrite_arrays(folder: Path, data: bytes) -> None:
    """Replace the arrays file by ``data`` and record its hash, as a consistent writer would."""
    (folder / ARRAYS_FILE).write_bytes(data)
    meta = json.loads((folder / META_FILE).read_text())
    meta["arrays"]["sha256"] = sha256_hex(data)
    (folder / META_FILE).write_text(json.dumps(meta))


def test_the_planted_pickles_do_run_code_when_unpickled(tmp_path: Path) -> None:
    """The hostile files below are real: unpickling one creates the marker."""
    marker = tmp_path / "marker"
    _plant_pickles(tmp_path, marker)
    pickle.loads((tmp_path / "vecnormalize.pkl").read_bytes())
    assert marker.exists()


def test_old_format_folder_is_refused_without_unpickling(tmp_path: Path) -> None:
    folder, marker = tmp_path / "old", tmp_path / "marker"
    folder.mkdir()
    _plant_pickles(folder, marker)
    old_meta = json.loads((SHIPPED / "residual_ff" / META_FILE).read_text())
    for key in ("format", "format_version", "arrays", "network", "normalizer"):
        old_meta.pop(key)
    (folder / META_FILE).write_text(json.dumps(old_meta))
    with pytest.raises(ValueError, match=r"convert_sb3_policy\(src, dst, trust_pickle=True\)"):
        make_agent("residual", SPEC, path=folder)
    (folder / META_FILE).unlink()
    with pytest.raises(ValueError, match=r"old pickle-based format.*convert_sb3_policy"):
        load_policy(folder)
    assert not marker.exists()


def test_pickles_beside_a_policy_are_never_loaded(tmp_path: Path) -> None:
    folder, marker = _copy("residual_ff", tmp_path), tmp_path / "marker"
    _plant_pickles(folder, marker)
    agent = make_agent("residual", SPEC, path=folder)
    obs = np.zeros(15, np.float32)
    agent.reset(obs)
    assert agent.act(obs).shape == (3,)
    assert not marker.exists()


def test_metadata_of_another_policy_is_refused(tmp_path: Path) -> None:
    """PD's arrays with FF's metadata: the recorded hash does not match."""
    folder = _copy("residual_ff", tmp_path)
    shutil.copyfile(SHIPPED / "residual_pd" / ARRAYS_FILE, folder / ARRAYS_FILE)
    with pytest.raises(ValueError, match=r"policy\.safetensors.*SHA-256 .* is not the"):
        make_agent("residual", SPEC, path=folder)


def _shipped_arrays() -> dict[str, np.ndarray]:
    return load_policy(SHIPPED / "residual_ff").network.arrays()


def _transposed() -> bytes:
    arrays = _shipped_arrays()
    arrays["layer1.weight"] = np.ascontiguousarray(arrays["layer1.weight"].T[:, :100])
    return save(arrays)


def _missing() -> bytes:
    arrays = _shipped_arrays()
    del arrays["layer2.bias"]
    return save(arrays)


def _nan() -> bytes:
    arrays = _shipped_arrays()
    arrays["layer0.bias"][3] = np.nan
    return save(arrays)


def _ints() -> bytes:
    arrays = _shipped_arrays()
    return save({**arrays, "obs_var": np.ones(20, np.int64)})


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: b"\x00" * 64, "not a valid safetensors file"),
        (lambda: b"", "not a valid safetensors file"),
        (lambda: (SHIPPED / "residual_ff" / ARRAYS_FILE).read_bytes()[:-100], "not a valid"),
        (_transposed, r"'layer1\.weight' has shape \(128, 100\).* needs \(128, 128\)"),
        (_missing, r"arrays .* expected .*'layer2\.bias'"),
        (_nan, "'layer0.bias' must hold finite floats"),
        (_ints, "'obs_var' must hold finite floats"),
    ],
    ids=["zeros", "empty", "truncated", "shape", "missing", "nan", "ints"],
)
def test_malformed_arrays_are_refused_naming_the_file(
    tmp_path: Path, make: object, message: str
) -> None:
    folder = _copy("residual_ff", tmp_path)
    _rewrite_arrays(folder, make())  # type: ignore[operator]
    with pytest.raises(ValueError, match=rf"policy\.safetensors'?: .*{message}"):
        load_policy(folder)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda m: m["network"].update(hidden=[128, 64]), r"needs \(64, 128\)"),
        (lambda m: m["network"].update(activation="gelu"), "activation 'gelu'"),
        (lambda m: m.update(format_version=2), "format_version 2"),
        (lambda m: m.update(arrays="x"), "metadata entry 'arrays' is 'x'"),
        (lambda m: m.pop("reference_probe"), "malformed metadata"),
        (
            lambda m: m["normalizer"].update(epsilon=0.0),
            r"'epsilon'=0.0 must be a finite number in \(0.0",
        ),
    ],
    ids=["hidden", "activation", "version", "arrays", "probe", "epsilon"],
)
def test_malformed_metadata_is_refused(tmp_path: Path, edit: object, message: str) -> None:
    folder = _copy("residual_ff", tmp_path)
    meta = json.loads((folder / META_FILE).read_text())
    edit(meta)  # type: ignore[operator]
    (folder / META_FILE).write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=message):
        make_agent("residual", SPEC, path=folder)


def test_metadata_that_is_not_json_is_refused(tmp_path: Path) -> None:
    folder = _copy("residual_ff", tmp_path)
    (folder / META_FILE).write_text("{not json")
    with pytest.raises(ValueError, match=r"train\.json' is not valid JSON"):
        load_policy(folder)


def test_missing_files_are_named(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nowhere"):
        load_policy(tmp_path / "nowhere")
    folder = _copy("residual_pd", tmp_path)
    (folder / ARRAYS_FILE).unlink()
    with pytest.raises(FileNotFoundError, match=r"has no policy\.safetensors"):
        load_policy(folder)


@pytest.mark.parametrize("name", ["residual_ff", "residual_pd", "residual_ff_reference"])
def test_shipped_policies_are_safe_and_complete(name: str) -> None:
    folder = SHIPPED / name
    assert sorted(p.name for p in folder.iterdir()) == [ARRAYS_FILE, META_FILE]
    policy = load_policy(folder)
    meta = policy.meta
    assert meta["arrays"]["sha256"] == sha256_hex((folder / ARRAYS_FILE).read_bytes())
    assert meta["env"]["kwargs"]["Tc"] == meta["config"]["Tc"] == 8.0
    assert meta["env"]["kwargs"]["payload_kg"] == 0.0
    assert meta["env"]["kwargs"]["plant"] == "paper"  # the default preset
    assert meta["clock"] == {"dt": 0.001, "n_lead": 1000, "n_cycle": 8000}
    n_obs = 11 if meta["config"]["reference_only"] else 20
    assert (policy.network.n_obs, policy.network.n_actions) == (n_obs, 3)
    assert policy.network.hidden == meta["config"]["net_arch"] == [128, 128]


def test_forward_pass_matches_its_equation() -> None:
    """tanh(W2 relu(W1 relu(W0 z + b0) + b1) + b2), z the clipped normalised observation."""
    net = load_policy(SHIPPED / "residual_pd").network
    obs = np.random.default_rng(0).normal(size=(7, net.n_obs)) * 3.0
    z = np.clip((obs - net.obs_mean) / np.sqrt(net.obs_var + net.epsilon), -10.0, 10.0)
    h = z
    for w, b in zip(net.weights[:2], net.biases[:2], strict=True):
        h = np.array([[max(v, 0.0) for v in row] for row in h @ w.T + b])
    expected = np.tanh(h @ net.weights[2].T + net.biases[2])
    np.testing.assert_allclose(net.act(obs), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(net.act(obs[0]), expected[0], rtol=1e-12, atol=1e-12)


def test_running_a_policy_needs_neither_torch_nor_stable_baselines3() -> None:
    """With both made unimportable, the shipped policy still loads and drives the env."""
    script = """
import importlib.abc
import sys


class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.partition(".")[0] in ("torch", "stable_baselines3"):
            raise ImportError(f"{name} is blocked")


sys.meta_path.insert(0, Block())
import gymnasium as gym
import numpy as np
import crs_gym
from agents import ControlSpec, make_agent
env = gym.make("crs_gym/A460Figure8-v0")
agent = make_agent("residual", ControlSpec.from_env(env))
obs, _ = env.reset(seed=0)
agent.reset(obs)
for _ in range(30):
    obs = env.step(agent.act(obs))[0]
assert np.all(np.isfinite(obs)) and agent.controller.v_residual.any()
assert "torch" not in sys.modules and "stable_baselines3" not in sys.modules
print("ok")
"""
    repo = Path(__file__).resolve().parent.parent
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(repo)},
        timeout=300,
    )
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stderr


def test_another_control_period_or_frame_skip_is_an_error() -> None:
    with pytest.raises(
        ValueError, match=r"trained at dt=0\.001 s, this controller runs at dt=0\.002"
    ):
        make_agent("residual", ControlSpec(dt=2e-3, v_max=np.full(3, 32.0)))
    with pytest.raises(ValueError, match=r"conditions frame_skip=2: .*\(frame_skip=1\)"):
        make_agent("residual", SPEC, conditions={"frame_skip": 2})


def test_recorded_conditions_give_no_warning_and_others_say_what_differs() -> None:
    recorded = load_policy(DEFAULT_POLICY).meta["env"]["kwargs"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_agent("residual", SPEC, conditions={**recorded, "n_cycles": 50})
    other = {"Tc": 6.0, "payload_kg": 1.0, "path_params": {"a": 0.05}, "sensor_noise": 1.0}
    with pytest.warns(PolicyConditionsWarning) as caught:
        make_agent("residual", SPEC, conditions=other)
    (message,) = [str(w.message) for w in caught]
    assert message.endswith(
        "trained on: Tc: trained 8.0, now 6.0; path_params: trained None, now {'a': 0.05}; "
        "payload_kg: trained 0.0, now 1.0"
    )


@pytest.mark.parametrize("name", ["residual_ff", "residual_pd", "residual_ff_reference"])
def test_the_shipped_policies_were_trained_on_the_default_plant_as_it_is_now(name: str) -> None:
    """Each shipped policy's recorded plant digest is the current ``paper`` preset's: a re-fit
    of the preset without retraining the policies fails here."""
    recorded = load_policy(POLICY_DIR / name).meta["env"]
    assert recorded["kwargs"]["plant"] == "paper"
    assert recorded["plant_sha256"] == plant_digest("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_agent("residual", SPEC, path=POLICY_DIR / name, conditions=policy_conditions(FIG8))


def test_a_refitted_preset_of_the_same_name_is_reported(tmp_path: Path) -> None:
    """Same name, other parameters: the digest tells them apart and the policy says so."""
    refit = tmp_path / "refit"
    shutil.copytree(DEFAULT_POLICY, refit)
    meta = json.loads((refit / "train.json").read_text())
    meta["env"]["plant_sha256"] = plant_digest({"base": "paper", "brush_drop": 0.5})
    (refit / "train.json").write_text(json.dumps(meta))
    conditions = policy_conditions(FIG8, {"plant": "paper"})
    with pytest.warns(PolicyConditionsWarning) as caught:
        make_agent("residual", SPEC, path=refit, conditions=conditions)
    (message,) = [str(w.message) for w in caught]
    assert f"plant_sha256: trained '{meta['env']['plant_sha256']}', now " in message
    assert "plant:" not in message  # the name is the same
    del meta["env"]["plant_sha256"]  # a policy of a version that did not record it
    (refit / "train.json").write_text(json.dumps(meta))
    with pytest.warns(PolicyConditionsWarning, match=r"plant_sha256: trained '\(not recorded\)'"):
        make_agent("residual", SPEC, path=refit, conditions=conditions)
