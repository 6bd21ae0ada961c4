"""numba's compiled kernels: one cache for the command line and the tests, compiled once, visibly.

numba compiles the env's step, the velocity filter and the LWPR and I-SSGPR libraries on first
use and caches the machine code on disk. Its cache does not notice edits to the functions in
other files that a kernel calls, so the project keys the cache folder by the hash of its sources
(:func:`agents.experiments.provenance.source_hash`): ``.numba_cache/<hash>`` in a checkout,
``$XDG_CACHE_HOME/crs-gym/numba/<hash>`` (``~/.cache/...``) for an installed package. Any edit
gives a fresh folder; an unchanged tree reuses the last one. ``crs-gym`` and the test session
both point ``NUMBA_CACHE_DIR`` there (:func:`use_project_cache`) unless it is set already, so a
fresh install compiles everything once, not once for the tests and once for the runs.

:func:`compile_kernels` compiles (or loads) every kernel a run calls, after a one-line notice
with the expected time when the cache lacks them; a sweep calls it in the parent before its
pool's workers start, so that they all load the same cache instead of each compiling its own.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

from agents.experiments.provenance import source_hash

#: What a first compile costs, for the notice: 142 CPU-s measured from an empty cache on the
#: project's 2-core machine with other work running (406 s by the wall clock at a load of 10).
EXPECTED_COMPILE = "about 2-3 min of CPU time (longer on a busy machine)"


def project_cache_dir() -> Path:
    """The cache folder keyed by the sources' hash: in the checkout when the code runs from
    one (a ``pyproject.toml`` beside the packages), else in the user's cache folder."""
    root = Path(__file__).resolve().parents[2]
    if (root / "pyproject.toml").is_file():
        return root / ".numba_cache" / source_hash()
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "crs-gym" / "numba" / source_hash()


def use_project_cache() -> None:
    """Point ``NUMBA_CACHE_DIR`` at :func:`project_cache_dir` unless it is set already; numba
    reads it once, on import, so this must run first (it imports nothing of numba's)."""
    if "NUMBA_CACHE_DIR" not in os.environ and "numba" not in sys.modules:
        os.environ["NUMBA_CACHE_DIR"] = str(project_cache_dir())


def _entry_points() -> list[object]:
    """The compiled functions Python calls directly (their cache entries exist only once
    :func:`_warm` has run them)."""
    from agents import filters
    from agents.issgpr import entry as issgpr_entry
    from agents.lwpr import kernels, predict_kernels
    from crs_gym.envs import memory

    return [
        memory.actuate,
        memory.sense,
        memory.drive,
        kernels.update,
        kernels.update_many,
        predict_kernels.predict,
        predict_kernels.predict_many,
        filters._sos_step,
        *(dispatcher for dispatcher, _ in issgpr_entry.ENTRY_POINTS),
    ]


def missing_from_cache() -> list[str]:
    """Names of the entry points with no entry in numba's cache (all of them when the cache
    cannot be inspected)."""
    missing = []
    for kernel in _entry_points():
        try:
            index = Path(kernel._cache._cache_file._index_path)  # type: ignore[attr-defined]
        except AttributeError:  # numba's internals moved: assume a compile
            index = None
        if index is None or not index.is_file():
            missing.append(getattr(kernel, "__qualname__", repr(kernel)))
    return missing


def _warm() -> None:
    """One call of every entry point, as a run makes them."""
    import gymnasium as gym
    import numpy as np

    import crs_gym
    from agents.filters import compile_filter
    from agents.issgpr import entry as issgpr_entry
    from agents.lwpr import LWPR

    env = gym.make(crs_gym.ENV_IDS[0], frame_skip=2)
    try:
        env.reset(seed=0)
        env.step(np.zeros(3, dtype=np.float32))
    finally:
        env.close()
    model = LWPR(2, 1)
    model.update(np.zeros(2), np.zeros(1))
    model.update_many(np.zeros((2, 2)), np.zeros((2, 1)))
    model.predict(np.zeros(2))
    model.predict_many(np.zeros((2, 2)))
    compile_filter()
    issgpr_entry.compile_entry_points()


def compile_kernels(say: Callable[[str], None] | None = None) -> float:
    """Compile (or load from the cache) every kernel a run uses; returns the seconds it took.

    :param say: where the one-line notice goes when something must be compiled (stderr by
        default); nothing is said when everything is cached, or with numba's JIT off
        (``NUMBA_DISABLE_JIT=1``), when nothing is compiled or warmed: the kernels then run as
        Python, except LWPR's, whose intrinsics numba cannot run without compiling.
    """
    from agents.jit import jit_disabled

    if jit_disabled():
        return 0.0
    missing = missing_from_cache()
    if missing:
        where = os.environ.get("NUMBA_CACHE_DIR", "numba's default cache beside the sources")
        line = (
            f"crs-gym: compiling the numba kernels ({len(missing)} entry points not in the "
            f"cache), {EXPECTED_COMPILE} once; cached in {where}"
        )
        (say or (lambda text: print(text, file=sys.stderr, flush=True)))(line)
    start = time.perf_counter()
    _warm()
    return time.perf_counter() - start
