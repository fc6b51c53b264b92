"""The discretisation of the balance rope's torsion object as plain data: ``TorsionOperators``.

One object holds what every evaluator of the torsion object (the compiled kernels of
plugin/torsion_kernel.py, the NumPy parts of plugin/torsion_coupling.py, the test oracles of
tests/oracles/torsion.py) needs, and nothing else:

  * the mesh: element lengths ``le`` (ne,), the Gauss abscissae ``xi`` (ng,) on [0, 1] and
    weights ``wg`` (ng,); the Hermite shape functions at the Gauss points ``N, dN, ddN``
    (ne, ng, 4) (value, d/ds, d^2/ds^2; kinematics.hermite) and the integration weights
    ``wl`` (ne, ng) = le * wg;
  * the index maps: ``perm`` (object-local -> project order [r, phi, r', phi'] per node,
    cable.ancf16_permutation), ``idx`` (ne, 16): object-local index of element dof
    4 m + comp (m = Hermite function (r_0, r'_0, r_1, r'_1), comp = (r_X, r_Y, r_Z, phi));
  * the CSR pattern of the object's (n, n) matrices: ``indices``, ``indptr``, ``rows``,
    ``cols`` (nnz,) and ``inv`` (256 ne,): the CSR data position of element-block entry
    (e, r, s) (assembly = np.bincount(inv, weights=blocks.ravel(), minlength=nnz));
  * the material constants of the coupling / torsion / rotary part (MODEL.md s.4, Eq. 12-13,
    25): Q_bc = (Q_b + Q_c)/2 [N m], Q_d [N m^2], J_m [kg m], zeta_B [s], and the homotopy
    factor ``coupling_factor`` on Q_bc (static continuation; 1 otherwise);
  * the chart ``psi`` of phi (kinematics.py "Charts"): the evaluators take r, r' rotated by
    -psi about Y (row form r' @ R, R = kinematics.chart_rotation(psi)) and rotate forces and
    blocks back.

The NumPy helpers below (``fields``, ``gather``, ``global_blocks``, ``assemble``, ``csr``)
are the operations the evaluators share on this data.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..model import kinematics as kin
from .cable import ancf16_permutation

__all__ = ["TorsionOperators"]


@dataclass
class TorsionOperators:
    """Shape-function tables, weights, index maps, CSR pattern and material constants of the
    torsion object (module docstring). Build with ``TorsionOperators.build``; a remesh with
    the same element count is ``set_element_lengths``."""
    le: np.ndarray
    xi: np.ndarray
    wg: np.ndarray
    N: np.ndarray
    dN: np.ndarray
    ddN: np.ndarray
    wl: np.ndarray
    perm: np.ndarray
    idx: np.ndarray
    n: int
    nnz: int
    inv: np.ndarray
    indices: np.ndarray
    indptr: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    Q_bc: float
    Q_d: float
    J_m: float
    zeta_B: float
    coupling_factor: float = 1.0
    psi: float = 0.0

    @classmethod
    def build(cls, element_lengths, Q_bc, Q_d, J_m, zeta_B, n_gauss=5):
        """Operators of a mesh with the given element lengths (ne,) [m] and n_gauss Gauss
        points per element; material constants as in the module docstring."""
        le = np.asarray(element_lengths, float).ravel().copy()
        ne, nn = le.size, le.size + 1
        n = 8 * nn
        perm = ancf16_permutation(nn)
        idx = perm[8 * np.arange(ne)[:, None] + np.arange(16)[None, :]]
        xi, wg = kin.gauss_legendre(n_gauss)
        N, dN, ddN = kin.hermite(le, xi)
        rows = np.broadcast_to(idx[:, :, None], (ne, 16, 16)).ravel()
        cols = np.broadcast_to(idx[:, None, :], (ne, 16, 16)).ravel()
        keys, inv = np.unique(rows * n + cols, return_inverse=True)
        indptr = np.concatenate([[0], np.cumsum(np.bincount(keys // n, minlength=n))])
        return cls(le=le, xi=xi, wg=wg, N=N, dN=dN, ddN=ddN, wl=le[:, None] * wg[None, :],
                   perm=perm, idx=idx, n=n, nnz=int(keys.size), inv=inv.ravel(),
                   indices=(keys % n).astype(np.int32), indptr=indptr.astype(np.int32),
                   rows=keys // n, cols=keys % n, Q_bc=float(Q_bc), Q_d=float(Q_d),
                   J_m=float(J_m), zeta_B=float(zeta_B))

    # ------------------------------------------------------------------ derived
    @property
    def ne(self):
        return self.le.size

    @property
    def nn(self):
        return self.le.size + 1

    @property
    def Cbc(self):
        """The coupling stiffness in use: coupling_factor * Q_bc [N m]."""
        return self.coupling_factor * self.Q_bc

    @property
    def R(self):
        """Chart rotation kinematics.chart_rotation(psi) (3, 3), None for psi = 0."""
        return kin.chart_rotation(self.psi) if self.psi else None

    def set_element_lengths(self, element_lengths):
        """New element lengths with the same count (loop-following remesh): the Hermite
        tables and weights; pattern, index maps and material stay."""
        le = np.asarray(element_lengths, float).ravel()
        if le.shape != self.le.shape:
            raise ValueError(f"need {self.ne} element lengths, got {le.size}")
        self.le = le.copy()
        self.N, self.dN, self.ddN = kin.hermite(self.le, self.xi)
        self.wl = self.le[:, None] * self.wg[None, :]

    # ------------------------------------------------------------------ shared NumPy helpers
    def nodal(self, x):
        """Element nodal arrays from an object-local vector x: r-part (ne, 4, 3) in the chart
        (row form times R), phi-part (ne, 4); the 4 = Hermite functions (r_0, r'_0, r_1, r'_1)."""
        xe = np.asarray(x, float)[self.idx].reshape(self.ne, 4, 4)
        Xr, Xp = xe[..., :3], xe[..., 3]
        R = self.R
        return (Xr @ R if R is not None else Xr), Xp

    def fields(self, x, v):
        """Local variables at the Gauss points from object-local absolute coordinates x and
        rates v: ((a, c, p, ad, cd, pd, phd), moving) with a = r', c = r'', ad = r'_dot,
        cd = r''_dot (ne, ng, 3) in the chart, p = phi', pd = phi'_dot, phd = phi_dot
        (ne, ng); moving = any(v != 0), the rates None when not moving."""
        Xr, Xp = self.nodal(x)
        a, c, p = self.dN @ Xr, self.ddN @ Xr, (self.dN @ Xp[..., None])[..., 0]
        if not np.any(v):
            return (a, c, p, None, None, None, None), False
        Vr, Vp = self.nodal(v)
        return (a, c, p, self.dN @ Vr, self.ddN @ Vr, (self.dN @ Vp[..., None])[..., 0],
                (self.N @ Vp[..., None])[..., 0]), True

    def gather(self, fr, fpe):
        """Object-local vector (n,) from element r-forces fr (ne, 4, 3) in chart components
        (rotated back to global ones) and phi-forces fpe (ne, 4)."""
        R = self.R
        if R is not None:
            fr = fr @ R.T
        fe = np.concatenate([fr, np.asarray(fpe)[..., None]], axis=-1).reshape(self.ne, 16)
        return np.bincount(self.idx.ravel(), weights=fe.ravel(), minlength=self.n)

    def global_blocks(self, Ke):
        """Element blocks (ne, 16, 16) computed in the chart back to global components
        (P^T K P, kinematics.from_chart_blocks)."""
        return kin.from_chart_blocks(Ke, self.psi)

    def assemble(self, Ke):
        """CSR data (nnz,) of element blocks (ne, 16, 16) (global components)."""
        return np.bincount(self.inv, weights=np.asarray(Ke).ravel(), minlength=self.nnz)

    def csr(self, data):
        """scipy CSR matrix (n, n) from CSR data (nnz,) on the pattern."""
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))
