"""Null space of the constraints and the shift-invert eigensolver.

The constraints G x = 0 are eliminated by a null-space basis T (G T = 0, sparse, from a pivoted
QR of the few constrained columns): x = T z turns K x = omega^2 M x into the reduced pencil
T^T K T z = omega^2 T^T M T z (both symmetric, M positive definite), solved by shift-invert
Lanczos (scipy eigsh) in windows around chosen shifts sigma [rad^2/s^2]. Sign convention:
K is the tangent stiffness d f_el / dq (positive for a stable equilibrium), eigenvalues
omega^2 >= 0; sigma slightly below zero finds the zero-frequency modes of a singular K.
"""
from __future__ import annotations

import numpy as np

__all__ = ["null_space_basis", "ReducedPencil", "constrained_modes"]


def null_space_basis(G, tol=1e-10):
    """Sparse T (n x (n - rank G)) with G T = 0 whose columns are the unconstrained coordinates:
    x = T z keeps every coordinate not chosen as a pivot (identity) and expresses the rank(G)
    pivot coordinates by the others. Pivots: column-pivoted QR of G restricted to the columns
    it touches (robust for any full or rank-deficient G with few rows).

    Parameters
    ----------
    G : array_like or sparse matrix, shape (m, n)
        The linear constraints G x = 0 (few rows).
    tol : float, default 1e-10
        Rank threshold, relative to the largest diagonal entry of the QR's R.

    Returns
    -------
    scipy.sparse.csr_matrix
        T, shape (n, n - rank G); the identity when G has no entries.
    """
    import scipy.linalg as sla
    import scipy.sparse as sp
    G = sp.csr_matrix(G)
    n = G.shape[1]
    cols = np.unique(G.indices)
    if cols.size == 0:
        return sp.identity(n, format="csr")
    Gd = G[:, cols].toarray()
    _, R, piv = sla.qr(Gd, pivoting=True, mode="economic")
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > tol * max(d.max(), 1e-300)))
    p_loc, f_loc = piv[:rank], piv[rank:]
    # pivot coordinates: Gp xp + Gf xf = 0 (least squares: consistent rows, rank-deficient G ok)
    X = -np.linalg.lstsq(Gd[:, p_loc], Gd[:, f_loc], rcond=None)[0]          # (rank, nf_loc)
    pivots = cols[p_loc]
    free = np.setdiff1d(np.arange(n), pivots)
    col_of = np.full(n, -1)
    col_of[free] = np.arange(free.size)
    rows = [free]
    cc = [np.arange(free.size)]
    vals = [np.ones(free.size)]
    fcols = col_of[cols[f_loc]]
    nz = np.abs(X) > 1e-14 * max(np.abs(X).max(initial=0.0), 1.0)
    ii, jj = np.nonzero(nz)
    rows.append(pivots[ii])
    cc.append(fcols[jj])
    vals.append(X[ii, jj])
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cc))),
                         shape=(n, free.size))



class ReducedPencil:
    """Reduced pencil (Kr, Mr) = (T^T K T, T^T M T) with shift-invert Lanczos windows."""

    def __init__(self, K, M, T):
        Kr = (T.T @ K @ T).tocsc()
        Mr = (T.T @ M @ T).tocsc()
        self.Kr = (0.5 * (Kr + Kr.T)).tocsc()
        self.Mr = (0.5 * (Mr + Mr.T)).tocsc()
        self.T = T
        self.calls = 0

    def window(self, sigma, k):
        """The k eigenpairs (omega^2, z) nearest sigma [rad^2/s^2]."""
        import scipy.sparse.linalg as spla
        n = self.Kr.shape[0]
        k = int(min(k, n - 2))
        lu = spla.splu((self.Kr - sigma * self.Mr).tocsc())
        op = spla.LinearOperator((n, n), matvec=lu.solve, dtype=float)
        lam, Z = spla.eigsh(self.Kr, k=k, M=self.Mr, sigma=sigma, which="LM", OPinv=op,
                            ncv=min(n, max(2 * k + 1, k + 40)), tol=1e-9)
        self.calls += 1
        order = np.argsort(lam)
        return lam[order], Z[:, order]


def constrained_modes(K, M, G=None, k=10, sigma=-1e-4):
    """The k eigenpairs nearest sigma [rad^2/s^2] of K x = omega^2 M x subject to G x = 0
    (any small linear constraint set), by the null-space basis and shift-invert Lanczos
    (module docstring). For component models, e.g. a rope composed in Exudyn and linearised by
    ``exuhoist.plugin.linearise``, or built from the backends' element matrices.

    Parameters
    ----------
    K : array_like or sparse matrix, shape (n, n)
        Tangent stiffness (symmetric; its symmetric part is used).
    M : array_like or sparse matrix, shape (n, n)
        Mass matrix (symmetric positive definite on the constrained space).
    G : array_like or sparse matrix, shape (m, n), default None
        Constraint rows (None: unconstrained).
    k : int, default 10
        Number of eigenpairs (at most the reduced size - 2).
    sigma : float, default -1e-4
        Shift [rad^2/s^2]: the eigenvalues nearest it are found (slightly below zero: the
        lowest, zero-frequency modes of a singular K included).

    Returns
    -------
    frequencies : numpy.ndarray
        Shape (k,) [Hz], in ascending order of the eigenvalues.
    shapes : numpy.ndarray
        Shape (n, k): the mass-normalised mode shapes in the full coordinates.
    """
    import scipy.sparse as sp
    K, M = sp.csr_matrix(K), sp.csr_matrix(M)
    T = null_space_basis(G if G is not None else sp.csr_matrix((0, K.shape[0])))
    lam, Z = ReducedPencil(K, M, T).window(sigma, k)
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi), T @ Z

