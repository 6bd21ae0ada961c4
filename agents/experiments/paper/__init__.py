"""The paper's experiments (Sec. 5.3) on the simulated arm: runs, tables, claims and figures.

``crs-gym reproduce`` (``scripts/reproduce_paper.py``) is the entry point; :func:`reproduce`
does the work. Modules: :mod:`.runs` (what is run), :mod:`.records` (runs as arrays),
:mod:`.paper_numbers` (the paper's values), :mod:`.claims`, :mod:`.tables`, :mod:`.figures`,
:mod:`.summary` (the results page) and :mod:`.reproduce`.
"""

from agents.experiments.paper.reproduce import reproduce
from agents.experiments.paper.runs import Settings, plan

__all__ = ["Settings", "plan", "reproduce"]
