"""Test maps of the LWPR benchmarks (pure numpy functions)."""

from __future__ import annotations

import numpy as np


def smooth_map_9_3(X: np.ndarray) -> np.ndarray:
    """A smooth map of 9 inputs to 3 outputs with the structure of rigid-body inverse dynamics
    ``y = A(a) c + B(a, b) + g(a)`` (inputs ``a, b, c`` = columns 0-2, 3-5, 6-8): a symmetric
    positive definite, trigonometric ``A``, terms quadratic in ``b`` and a trigonometric ``g``.
    A pure test function in numpy, for benchmarks and tests."""
    X = np.atleast_2d(X)
    a1, a2, a3 = X[:, 0], X[:, 1], X[:, 2]
    b1, b2, b3 = X[:, 3], X[:, 4], X[:, 5]
    c1, c2, c3 = X[:, 6], X[:, 7], X[:, 8]
    k2, k3, k23 = np.cos(a2), np.cos(a3), np.cos(a2 + a3)
    s2, s3, s23 = np.sin(a2), np.sin(a3), np.sin(a2 + a3)
    m11 = 3.0 + k2 + 0.4 * k23 + 0.6 * k3
    m12 = 1.2 + 0.5 * k2 + 0.2 * k23 + 0.6 * k3
    m13 = 0.3 + 0.2 * k23 + 0.3 * k3
    m22 = 1.2 + 0.6 * k3
    m23 = 0.3 + 0.3 * k3
    m33 = 0.3
    h12 = 0.5 * s2 + 0.2 * s23
    h3 = 0.2 * s23 + 0.3 * s3
    g123 = np.cos(a1 + a2 + a3)
    g12 = np.cos(a1 + a2)
    y1 = (
        m11 * c1
        + m12 * c2
        + m13 * c3
        - h12 * (2 * b1 * b2 + b2**2)
        - h3 * (2 * b1 * b3 + 2 * b2 * b3 + b3**2)
        + 9.81 * (1.5 * np.cos(a1) + 0.6 * g12 + 0.2 * g123)
        + 0.1 * b1
    )
    y2 = (
        m12 * c1
        + m22 * c2
        + m23 * c3
        + h12 * b1**2
        - 0.3 * s3 * (2 * (b1 + b2) * b3 + b3**2)
        + 9.81 * (0.6 * g12 + 0.2 * g123)
        + 0.1 * b2
    )
    y3 = (
        m13 * c1
        + m23 * c2
        + m33 * c3
        + h3 * b1**2
        + 0.3 * s3 * (b1 + b2) ** 2
        + 9.81 * 0.2 * g123
        + 0.1 * b3
    )
    return np.stack([y1, y2, y3], axis=1)


def trajectory_9(n: int, seed: int = 0, dt: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Inputs along a smooth trajectory, as an arm's ``(q, qd, qdd)`` in online learning: each
    of the first three coordinates is a sum of three random sinusoids, the next three and last
    three its first and second time derivatives; targets from :func:`smooth_map_9_3`."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    amp = rng.uniform(0.2, 0.5, (3, 3))
    om = rng.uniform(0.3, 1.5, (3, 3))
    phase = rng.uniform(0.0, 2.0 * np.pi, (3, 3))
    arg = om[None] * t[:, None, None] + phase[None]
    q = (amp * np.sin(arg)).sum(axis=2)
    qd = (amp * om * np.cos(arg)).sum(axis=2)
    qdd = (-amp * om**2 * np.sin(arg)).sum(axis=2)
    X = np.hstack([q, qd, qdd])
    return X, smooth_map_9_3(X)
