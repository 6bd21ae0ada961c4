"""The interface of an online regression learner, as the learned-feedforward agent uses it.

:class:`agents.lwpr.LWPR` and :class:`agents.issgpr.ISSGPR` satisfy it structurally (neither
imports this module); so does any class of a user's own with these members.
"""

from __future__ import annotations

import os
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class OnlineLearner(Protocol):
    """A map ``R^n_in -> R^n_out`` learned one point (or a batch of points) at a time.

    ``update`` and ``update_many`` learn (what they return, if anything, is the learner's own);
    ``predict`` gives ``(n_out,)`` for an ``(n_in,)`` query and ``predict_many``
    ``(N, n_out)`` for ``(N, n_in)``; ``save`` writes the learner to a file that ``load``
    reads back into a learner that predicts the same. Bad input raises ``ValueError`` /
    ``TypeError`` without changing the learner.
    """

    n_in: int
    n_out: int

    def update(self, x: np.ndarray, y: np.ndarray) -> object:
        """Learn the point ``x`` ``(n_in,)`` -> ``y`` ``(n_out,)``."""
        ...

    def update_many(self, X: np.ndarray, Y: np.ndarray) -> object:
        """Learn the rows of ``X`` ``(N, n_in)`` -> ``Y`` ``(N, n_out)`` in order."""
        ...

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The prediction at ``x`` ``(n_in,)``: ``(n_out,)``."""
        ...

    def predict_many(self, X: np.ndarray) -> np.ndarray:
        """The predictions at the rows of ``X`` ``(N, n_in)``: ``(N, n_out)``."""
        ...

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the learner to ``path``."""
        ...

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> OnlineLearner:
        """A learner read from a file written by :meth:`save`."""
        ...
