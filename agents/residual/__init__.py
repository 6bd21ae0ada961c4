"""Residual policy learning over a base controller: ``u = u_base + α π(s)``.

- :mod:`agents.residual.env`: the residual sum (:class:`ResidualController`) and the env a
  policy learns in (:class:`ResidualEnv`).
- :mod:`agents.residual.agent`: the registered ``residual`` agent that runs a saved policy.
- :mod:`agents.experiments.train_residual`: SAC/TD3 training (imports stable-baselines3
  and torch, the ``rl`` extra; the other two modules import them only when a policy is loaded).
"""

from agents.residual.agent import DEFAULT_POLICY, ResidualAgent, load_policy
from agents.residual.env import ALPHA_DEFAULT, FRAME_SKIP_DEFAULT, ResidualController, ResidualEnv

__all__ = [
    "ALPHA_DEFAULT",
    "DEFAULT_POLICY",
    "FRAME_SKIP_DEFAULT",
    "ResidualAgent",
    "ResidualController",
    "ResidualEnv",
    "load_policy",
]
