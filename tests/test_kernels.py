"""One numba cache for the tests and ``crs-gym``, keyed by the sources; the compile notice."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from agents.experiments import kernels
from agents.experiments.provenance import source_hash

ROOT = Path(__file__).resolve().parents[1]


def test_the_cache_folder_is_keyed_by_the_sources_in_the_checkout() -> None:
    assert kernels.project_cache_dir() == ROOT / ".numba_cache" / source_hash()


def test_a_cache_folder_set_already_is_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", "elsewhere")
    kernels.use_project_cache()
    assert os.environ["NUMBA_CACHE_DIR"] == "elsewhere"


def test_nothing_is_set_once_numba_is_imported(monkeypatch: pytest.MonkeyPatch) -> None:
    import numba  # noqa: F401  (numba read its settings on import: too late to change them)

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    kernels.use_project_cache()
    assert "NUMBA_CACHE_DIR" not in os.environ


def test_compiling_says_one_line_with_the_expected_time(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(kernels, "missing_from_cache", lambda: ["memory.actuate"])
    monkeypatch.setattr(kernels, "_warm", lambda: None)
    said: list[str] = []
    kernels.compile_kernels(said.append)
    assert len(said) == 1 and "\n" not in said[0]
    assert "compiling" in said[0] and kernels.EXPECTED_COMPILE in said[0]


def test_once_compiled_every_entry_point_is_cached_and_nothing_is_said() -> None:
    kernels.compile_kernels(lambda _: None)  # compiles here if no test did before
    assert kernels.missing_from_cache() == []
    said: list[str] = []
    kernels.compile_kernels(said.append)
    assert said == []


def test_with_numbas_jit_off_nothing_is_compiled_and_the_python_kernels_run() -> None:
    # NUMBA_DISABLE_JIT=1 (a debugger's switch, and the mutation runs'): the kernels are plain
    # functions, so neither the warm-up nor an entry point's one-signature compile may be
    # attempted; the env's kernels and the velocity filter (as CT and FF build it) run as
    # Python. (LWPR's kernels use numba intrinsics, which cannot run uncompiled.)
    code = (
        "import gymnasium as gym, numpy as np, crs_gym\n"
        "from agents.experiments import kernels\n"
        "from agents.filters import Butterworth\n"
        "from agents.issgpr import entry\n"
        "said = []\n"
        "assert kernels.compile_kernels(said.append) == 0.0 and said == [], said\n"
        "entry.compile_entry_points()\n"
        "smooth = Butterworth(20.0, 1e-3, 3)\n"
        "smooth.reset(np.zeros(3))\n"
        "out = [smooth(np.ones(3)) for _ in range(200)][-1]\n"
        "assert np.allclose(out, 1.0, atol=1e-3), out\n"
        "env = gym.make(crs_gym.ENV_IDS[0])\n"
        "env.reset(seed=0)\n"
        "obs = env.step(np.zeros(3, dtype=np.float32))[0]\n"
        "assert np.isfinite(obs).all()\n"
        "print('ran as Python')\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().endswith("ran as Python")
