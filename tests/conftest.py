"""Test-session set-up: numba's on-disk cache keyed by the code it was compiled from.

numba's cache does not notice edits to the functions in other files that a kernel calls, so a
test run could execute stale compiled code. Unless ``NUMBA_CACHE_DIR`` is set already (CI sets a
fresh one), the tests use ``.numba_cache/<source hash>`` in the repository, with the hash that also
keys every run (:func:`agents.experiments.provenance.source_hash`): any edit gives a fresh
cache, an unchanged tree reuses the last one. This runs before any test module imports numba
(the provenance module does not). Clear it with ``rm -rf .numba_cache``.
"""

from __future__ import annotations

import os
from pathlib import Path

from agents.experiments.provenance import source_hash

if "NUMBA_CACHE_DIR" not in os.environ:
    _ROOT = Path(__file__).resolve().parents[1]
    os.environ["NUMBA_CACHE_DIR"] = str(_ROOT / ".numba_cache" / source_hash())
