"""Controllers for the CRS A460 gym behind one interface (:class:`agents.base.Agent`).

``make_agent(name, spec, **options)`` builds any registered controller; :func:`agent_names`
lists them.
"""

import agents.residual  # noqa: F401  (registers "residual")
from agents import ct, ff, lwpr_ff, pd  # noqa: F401  (registers the agents)
from agents.base import Agent, ControlSpec, agent_names, make_agent

__all__ = ["Agent", "ControlSpec", "agent_names", "make_agent"]
