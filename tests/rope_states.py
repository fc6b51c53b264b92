"""Shared test states of the balance rope (not a test module)."""
from __future__ import annotations

import numpy as np

from exuhoist.plugin.cable import ancf16_permutation


def bent_twisted_chain(le, seed=0):
    """A curved (helix-like), stretched, twisted 3-D state on the element lengths le, an
    arbitrary (different) reference and random rates, seeded. Returns X (n, 8) exuhoist
    order, and object-local (TorsionCoupling order) x = absolute, ref, q_t."""
    le = np.asarray(le, float)
    rng = np.random.default_rng(seed)
    nn, n = le.size + 1, 8 * (le.size + 1)
    s = np.concatenate([[0.0], np.cumsum(le)])
    X = np.zeros((nn, 8))
    X[:, 0], X[:, 1], X[:, 2] = np.sin(s), 1 - np.cos(s), 0.2 * s
    X[:, 4], X[:, 5], X[:, 6] = np.cos(s) * 1.01, np.sin(s) * 1.01, 0.2
    X[:, 3], X[:, 7] = 0.3 * s ** 2, 0.6 * s
    X += 0.02 * rng.standard_normal(X.shape)
    x = np.empty(n)
    x[ancf16_permutation(nn)] = X.ravel()
    ref = x + 0.1 * rng.standard_normal(n)
    return X, x, ref, rng.standard_normal(n)
