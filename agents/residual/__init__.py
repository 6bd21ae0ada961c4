"""Residual policy learning over a base controller: ``u = u_base + α π(s)``.

- :mod:`agents.residual.env`: the residual sum (:class:`ResidualController`) and the env a
  policy learns in (:class:`ResidualEnv`).
- :mod:`agents.residual.policy`: the saved policy (arrays in safetensors, JSON metadata, no
  pickle) and its forward pass in numpy.
- :mod:`agents.residual.agent`: the registered ``residual`` agent that runs a saved policy;
  it needs neither torch nor stable-baselines3.
- :mod:`agents.experiments.train_residual`: SAC/TD3 training and the converter of
  stable-baselines3 files (imports stable-baselines3 and torch, the ``rl`` extra).
"""

from agents.residual.agent import DEFAULT_POLICY, PolicyConditionsWarning, ResidualAgent
from agents.residual.env import ALPHA_DEFAULT, FRAME_SKIP_DEFAULT, ResidualController, ResidualEnv
from agents.residual.policy import PolicyNetwork, SavedPolicy, load_policy, save_policy

__all__ = [
    "ALPHA_DEFAULT",
    "DEFAULT_POLICY",
    "FRAME_SKIP_DEFAULT",
    "PolicyConditionsWarning",
    "PolicyNetwork",
    "ResidualAgent",
    "ResidualController",
    "ResidualEnv",
    "SavedPolicy",
    "load_policy",
    "save_policy",
]
