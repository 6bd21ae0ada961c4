"""Test-session set-up: numba's on-disk cache keyed by the code it was compiled from.

numba's cache does not notice edits to functions inlined from another file, so a test run
could execute stale compiled code. Unless ``NUMBA_CACHE_DIR`` is set already (CI sets a fresh
one), the tests use ``.numba_cache/<hash of every source file of the packages>`` in the
repository: any edit gives a fresh cache, an unchanged tree reuses the last one. This runs
before any test module imports numba. Clear it with ``rm -rf .numba_cache``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[1]


def _source_digest() -> str:
    h = hashlib.sha256()
    for package in ("agents", "crs_gym"):
        for path in sorted((_ROOT / package).rglob("*.py")):
            h.update(str(path.relative_to(_ROOT)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = str(_ROOT / ".numba_cache" / _source_digest())
