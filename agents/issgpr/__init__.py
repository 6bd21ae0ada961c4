"""Incremental sparse-spectrum Gaussian process regression (Gijsberts & Metta, 2013).

Bayesian linear regression on random Fourier features, learned online by a rank-1 Cholesky
update at a constant cost per point, with hyperparameters fitted on a batch by maximising
the marginal likelihood (:func:`fit_hyperparameters`).
"""

from agents.issgpr.hyper import fit_hyperparameters
from agents.issgpr.io import FORMAT_VERSION
from agents.issgpr.model import ISSGPR
from agents.issgpr.params import ISSGPRParams

__all__ = ["FORMAT_VERSION", "ISSGPR", "ISSGPRParams", "fit_hyperparameters"]
