"""The paper's experiments (Sec. 5.3) on the simulated arm: runs, tables, claims and figures.

``scripts/reproduce_paper.py`` is the entry point; :func:`reproduce` does the work.
"""

from agents.experiments.paper.reproduce import reproduce
from agents.experiments.paper.runs import Job, Settings, plan

__all__ = ["Job", "Settings", "plan", "reproduce"]
