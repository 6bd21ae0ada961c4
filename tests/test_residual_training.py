"""Training and converting residual policies: nothing lost on interruption, shipped policies
kept unless forced, converted actors act exactly as stable-baselines3's."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from agents.experiments import train_residual as tr
from agents.experiments.commands.train_residual import main as train_main
from agents.residual import DEFAULT_POLICY, load_policy

REPO = Path(__file__).resolve().parent.parent
SHIPPED = DEFAULT_POLICY.parent
TC = 4.0


def _config(**overrides: object) -> tr.TrainConfig:
    settings = {"Tc": TC, "learning_starts": 100, "batch_size": 64, "eval_freq": 1000}
    return tr.TrainConfig(**{**settings, "timesteps": 50, **overrides})


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _policy_copy(tmp_path: Path, name: str = "residual_pd") -> Path:
    dest = tmp_path / "out" / name
    shutil.copytree(SHIPPED / name, dest)
    return dest


def test_failure_during_training_leaves_the_destination_byte_identical(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The first evaluation checkpoints the zero residual; then a callback fails."""
    dest = _policy_copy(tmp_path)
    before = _snapshot(dest)
    checkpoints: list[set[str]] = []

    def fail(self: tr._EvalCurve) -> bool:
        checkpoints.append({p.name for p in self.stage.iterdir()})
        raise RuntimeError("injected failure")

    monkeypatch.setattr(tr._EvalCurve, "_on_step", fail)
    with pytest.raises(RuntimeError, match="injected failure"):
        tr.train_residual(_config(), dest, progress=False)
    assert checkpoints == [{"policy.safetensors", "train.json"}]  # written, into the stage
    assert _snapshot(dest) == before
    assert [p.name for p in dest.parent.iterdir()] == [dest.name]  # no staged folder left


@pytest.mark.parametrize(
    "sig",
    [pytest.param(signal.SIGINT, marks=pytest.mark.slow), signal.SIGTERM],  # ~12 s each
    ids=["SIGINT", "SIGTERM"],
)
def test_killed_training_leaves_the_destination_byte_identical(
    tmp_path: Path, sig: signal.Signals
) -> None:
    dest = _policy_copy(tmp_path)
    before = _snapshot(dest)
    args = ["--Tc", "4", "--timesteps", "100000", "--learning-starts", "100000", "--no-progress"]
    proc = subprocess.Popen(
        [sys.executable, str(REPO / "scripts" / "train_residual.py"), *args, "--out", str(dest)],
        env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        # a shell that runs the tests in the background starts them with SIGINT ignored, which
        # the child would inherit (and Python then installs no KeyboardInterrupt handler)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120.0
    staged: list[Path] = []
    while not staged and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)  # until the first evaluation has checkpointed into the staged folder
        staged = [p for p in dest.parent.glob(".residual_pd.*.tmp") if (p / "train.json").exists()]
    assert staged, f"no checkpoint appeared; rc {proc.poll()}"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == {signal.SIGINT: 130, signal.SIGTERM: 128 + signal.SIGTERM}[sig], err
    assert _snapshot(dest) == before
    assert [p.name for p in dest.parent.iterdir()] == [dest.name]


def test_shipped_policies_are_replaced_only_with_force(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in ("residual_ff", "residual_pd", "residual_ff_reference"):
        with pytest.raises(ValueError, match=r"shipped with the package.*--force"):
            tr.check_destination(SHIPPED / name, force=False)
    monkeypatch.setattr(tr, "SHIPPED_POLICIES", tmp_path / "out")
    dest = _policy_copy(tmp_path)
    before = _snapshot(dest)
    with pytest.raises(ValueError, match=r"--force"):
        tr.train_residual(_config(), dest, progress=False)
    assert _snapshot(dest) == before
    tr.train_residual(_config(), dest, progress=False, force=True)
    meta = load_policy(dest).meta
    assert (meta["config"]["base"], meta["config"]["Tc"], meta["steps"]) == ("ff", TC, 50)


def test_cli_refuses_a_shipped_policy_without_force(capsys: pytest.CaptureFixture[str]) -> None:
    before = _snapshot(SHIPPED / "residual_ff")
    assert train_main(["--out", str(SHIPPED / "residual_ff"), "--timesteps", "10"]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert _snapshot(SHIPPED / "residual_ff") == before


def test_bad_destinations_are_refused_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_work(*args: object) -> None:
        raise AssertionError("work started before the output path was checked")

    monkeypatch.setattr(tr.TrainConfig, "inner_env", no_work)
    monkeypatch.setattr(tr.TrainConfig, "make_env", no_work)
    results = tmp_path / "results"
    results.mkdir()
    (results / "notes.txt").write_text("keep me")
    with pytest.raises(ValueError, match=r"holds \['notes.txt'\], not just a residual policy"):
        tr.train_residual(_config(), results, progress=False)
    assert (results / "notes.txt").read_text() == "keep me"
    with pytest.raises(ValueError, match="exists and is not a folder"):
        tr.train_residual(_config(), results / "notes.txt", progress=False)


# ------------------------------------------------------------------ the converter
def _old_format_policy(folder: Path, algo: str) -> tuple[object, VecNormalize]:
    """A policy as the previous version saved it: SB3 model.zip, VecNormalize pickle, JSON."""
    config = _config(algo=algo, timesteps=300, net_arch=(32, 16))
    venv = VecNormalize(DummyVecEnv([lambda: config.make_env(0)]), norm_reward=False)
    model = tr.algo_class(algo)(
        "MlpPolicy",
        venv,
        learning_starts=100,
        batch_size=64,
        policy_kwargs={"net_arch": [32, 16]},
        seed=0,
        device="cpu",
    )
    model.learn(300)
    folder.mkdir()
    model.save(folder / "model.zip")
    venv.save(str(folder / "vecnormalize.pkl"))
    meta = tr.policy_meta(config)
    old = {key: meta[key] for key in ("config", "clock", "feature_scales")}
    (folder / "train.json").write_text(json.dumps({**old, "steps": 300, "wall_time_s": 1.0}))
    return model, venv


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_converted_actor_acts_as_stable_baselines3_predicts(tmp_path: Path, algo: str) -> None:
    model, venv = _old_format_policy(tmp_path / "old", algo)
    tr.convert_sb3_policy(tmp_path / "old", tmp_path / "new", trust_pickle=True)
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == [
        "policy.safetensors",
        "train.json",
    ]
    network = load_policy(tmp_path / "new").network
    rng = np.random.default_rng(1)
    spread = np.sqrt(venv.obs_rms.var) * rng.normal(size=(500, 20)) * 3.0
    obs = (venv.obs_rms.mean + spread).astype(np.float32)
    expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    assert np.abs(expected).max() > 0.05  # trained: not the zero residual it started from
    np.testing.assert_allclose(network.act(obs), expected, rtol=0.0, atol=1e-5)


def test_converter_refuses_without_trust(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="pass trust_pickle=True only for files you trust"):
        tr.convert_sb3_policy(SHIPPED / "residual_ff", tmp_path / "new")
    assert not (tmp_path / "new").exists()


# ------------------------------------------------------------------ parallel envs
def test_each_training_env_gets_its_own_seed() -> None:
    assert _config(seed=7, n_envs=3).env_seeds() == [7, 8, 9]
    assert _config(seed=7).env_seeds() == [7]
    with pytest.raises(ValueError, match="n_envs=0 must be an int >= 1"):
        _config(n_envs=0)


@pytest.mark.slow
def test_parallel_envs_train_reproducibly(tmp_path: Path) -> None:
    config = _config(n_envs=2, timesteps=200, eval_freq=100)
    metas = [tr.train_residual(config, tmp_path / f"run{i}", progress=False) for i in (0, 1)]
    assert [p["timesteps"] for p in metas[0]["eval_curve"]] == [0, 100, 200]
    assert metas[0]["arrays"]["sha256"] == metas[1]["arrays"]["sha256"]
    assert metas[0]["eval_curve"] == metas[1]["eval_curve"]
