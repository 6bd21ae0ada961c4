#!/usr/bin/env bash
# Build the wheel, install it (no extras) in a fresh venv and use it from outside the checkout,
# as a user who only has the wheel would: gym.make, a step, and `crs-gym evaluate`.
set -euo pipefail
cd "$(dirname "$0")/.."
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
pip wheel . --no-deps -q -w "$work/dist"
python -m venv "$work/venv"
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
PY
"$work/venv/bin/crs-gym" evaluate --agent ff --cycles 1 --no-progress --out "$work/ff.json"
grep -q '"rms_joint_deg_avg"' "$work/ff.json"
echo "wheel: crs-gym evaluate --agent ff --cycles 1 works outside the checkout"
