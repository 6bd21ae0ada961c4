#!/usr/bin/env bash
# Build the wheel, install it (no extras) in a fresh venv and use it from outside the checkout,
# as a user who only has the wheel would: gym.make, a step, the URDFs from the wheel, and
# `crs-gym evaluate`.
#
# Usage: wheel_smoke.sh [PYTHON [TEST_FILE...]]. PYTHON makes the venv (default: python); each
# TEST_FILE (a path under tests/) then runs against the installed wheel with pytest alone (and
# pytest-xdist, which the project's pytest options use; no extras), from a copy of tests/ outside the checkout, so the checkout cannot stand in for it.
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$PWD"
python_exe="${1:-python}"
[ "$#" -gt 0 ] && shift
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
pip wheel . --no-deps -q -w "$work/dist"
"$python_exe" -m venv "$work/venv"
"$work/venv/bin/pip" install -q "$work"/dist/crs_gym-*.whl
mkdir "$work/elsewhere"
cd "$work/elsewhere"
export NUMBA_CACHE_DIR="$work/numba-cache"
"$work/venv/bin/python" - <<'PY'
import gymnasium as gym
import numpy as np

import crs_gym

for env_id in crs_gym.ENV_IDS:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    obs, reward, *_ = env.step(np.zeros(3, dtype=np.float32))
    assert obs.shape == (15,) and np.isfinite(reward), (obs, reward)
    env.close()
print("wheel: gym.make and step work for", crs_gym.ENV_IDS)

# The URDFs come from the wheel's package data: the true one inside crs_gym, the nominal one
# inside agents (the checkout keeps them in its top-level urdf/).
from pathlib import Path

import agents
from agents.nominal import NOMINAL_URDF, nominal_model
from crs_gym.assets import TRUE_URDF

for urdf, package in ((TRUE_URDF, crs_gym), (NOMINAL_URDF, agents)):
    assert urdf.is_file() and urdf.parent == Path(package.__file__).parent / "urdf", urdf
assert nominal_model().model.nv == 3
print("wheel: the URDFs load from the wheel:", TRUE_URDF, NOMINAL_URDF)
PY
"$work/venv/bin/crs-gym" evaluate --agent ff --cycles 1 --no-progress --out "$work/ff.json"
grep -q '"rms_joint_deg_avg"' "$work/ff.json"
echo "wheel: crs-gym evaluate --agent ff --cycles 1 works outside the checkout"
if [ "$#" -gt 0 ]; then
  "$work/venv/bin/pip" install -q pytest pytest-xdist
  cp -r "$repo/tests" "$work/elsewhere/tests"
  "$work/venv/bin/python" -m pytest -q -p no:cacheprovider -c "$repo/pyproject.toml" \
    --rootdir "$work/elsewhere" "$@"
  echo "wheel: $* pass on $("$work/venv/bin/python" -V) with the wheel and no extras"
fi
