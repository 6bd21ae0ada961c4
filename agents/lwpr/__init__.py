"""Locally Weighted Projection Regression (Vijayakumar, D'Souza & Schaal 2005).

A complete incremental LWPR learner following the reference library of Klanke, Vijayakumar
& Schaal (JMLR 2008), with the prior-knowledge initialisation of the paper's Algorithm 1.
"""

from agents.lwpr.io import FORMAT_VERSION
from agents.lwpr.model import LWPR
from agents.lwpr.params import LWPRParams

__all__ = ["FORMAT_VERSION", "LWPR", "LWPRParams"]
