"""The axially moving mesh of the balance rope: a loop region whose nodes stay with the loop
while the rope's material flows through it (MODEL.md s.4, "time-varying multi-segments").

During a trip the left conveyance rises by the travel c(t) and the right one sinks by as much,
so the U-loop keeps its height while c(t) of rope runs through it. The nodes of the fine
pattern (parts II-VIII of Table 2) are therefore given material coordinates that move with
the travel,

    s_i(t) = s_i^ref + w_i (c(t) - c_ref),        w_i = 1 in the pattern, 0 outside,

and the nodes of parts I and IX stay with the material (w_i = 0), so that the rope's ends are
material points at the attachments. The element between the two kinds (the last of part I,
the first of part IX) lengthens and shortens by c(t) - c_ref; when one of them has changed by
half a coarse element the pattern is re-split (``resplit``): part I gains a whole coarse
element and part IX loses one, with every node of the pattern kept where it is.
A node's coordinates are those of the material point at the node (absolute position, slope,
twist), so the state needs no conversion when the mesh moves; the element kinematics follow
from s_i(t) (plugin/rope_kernel.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh import BalanceRopeMesh, remap

__all__ = ["MeshMotion", "MeshRates", "pattern_weights", "resplit_due", "resplit", "material_rates",
           "hermite_derivatives", "convective_operator", "node_speeds"]


@dataclass(frozen=True)
class MeshRates:
    """Element data of the moving mesh at one time: L (ne,) material lengths, s_a_dot,
    s_a_ddot (ne,) rate of the first node's material coordinate, L_dot, L_ddot (ne,)."""
    L: np.ndarray
    s_a_dot: np.ndarray
    L_dot: np.ndarray
    s_a_ddot: np.ndarray
    L_ddot: np.ndarray

    @property
    def moving(self) -> bool:
        return bool(np.any(self.s_a_dot) or np.any(self.L_dot) or np.any(self.s_a_ddot)
                    or np.any(self.L_ddot))


def node_speeds(rates: MeshRates) -> np.ndarray:
    """(n,) the nodes' material speeds s_i_dot [m/s]: each element's s_a_dot, and for the last
    node s_a_dot + L_dot of the last element."""
    sad, Ld = np.asarray(rates.s_a_dot, float), np.asarray(rates.L_dot, float)
    return np.concatenate([sad, [sad[-1] + Ld[-1]]])


def pattern_weights(mesh: BalanceRopeMesh) -> np.ndarray:
    """w (n,) = 1 on the nodes of parts II-VIII (the first node of part II to the last node of
    part VIII), 0 on the others."""
    n = mesh.part_elements
    first = n[0]                         # first node of part II
    last = sum(n[:8])                    # last node of part VIII
    w = np.zeros(mesh.n_nodes)
    w[first:last + 1] = 1.0
    return w


@dataclass
class MeshMotion:
    """s_i(t) = s_i^ref + w_i (c(t) - c_ref) over a reference mesh (module docstring).

    travel(t) -> (c, c_dot, c_ddot) [m, m/s, m/s^2]: the rope travel of the trip."""
    mesh: BalanceRopeMesh
    weights: np.ndarray
    travel: object
    c_ref: float = 0.0
    coarse: float = None

    def __post_init__(self):
        if self.coarse is None:      # the element length of parts I and IX
            m = self.mesh
            self.coarse = m.part_lengths[0] / m.part_elements[0]

    def rates(self, t) -> MeshRates:
        c, cd, cdd = self.travel(t)
        w = self.weights
        dw = w[1:] - w[:-1]
        dc = float(c) - self.c_ref
        return MeshRates(L=self.mesh.element_lengths + dw * dc, s_a_dot=w[:-1] * float(cd),
                         L_dot=dw * float(cd), s_a_ddot=w[:-1] * float(cdd),
                         L_ddot=dw * float(cdd))

    def mesh_at(self, t) -> BalanceRopeMesh:
        """The mesh of node material coordinates at time t."""
        c = float(self.travel(t)[0])
        s = self.mesh.node_s + self.weights * (c - self.c_ref)
        m = self.mesh
        part_len = _part_lengths(m.element_part, np.diff(s))
        return BalanceRopeMesh(element_lengths=np.diff(s), node_s=s, element_part=m.element_part,
                               part_lengths=part_len, part_elements=m.part_elements)

    def transition_stretch(self, t) -> float:
        """(L - L_coarse) / L_coarse of part I's last element (the pattern's lead): +-1/2 is
        where ``resplit`` is due."""
        m = self.mesh
        c = float(self.travel(t)[0])
        L = m.element_lengths[m.part_elements[0] - 1] + (c - self.c_ref)
        return (L - self.coarse) / self.coarse


def hermite_derivatives(xi, L):
    """D (4, 4): D[k, m] = d^k N_m / ds^k at xi (k = 0..3; MODEL.md Eq. 31, s = xi L)."""
    x2, x3 = xi * xi, xi ** 3
    return np.array([[1 - 3 * x2 + 2 * x3, L * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, L * (x3 - x2)],
                     [6 * (x2 - xi) / L, 1 - 4 * xi + 3 * x2, 6 * (xi - x2) / L, 3 * x2 - 2 * xi],
                     [(12 * xi - 6) / L ** 2, (6 * xi - 4) / L, (6 - 12 * xi) / L ** 2, (6 * xi - 2) / L],
                     [12 / L ** 3, 6 / L ** 2, -12 / L ** 3, 6 / L ** 2]])


def convective_operator(xi, L, s_a_dot, L_dot):
    """C (3, 4): the material-time derivative of D^k N_m at a fixed material point (k = 0..2),
    C[k, m] = -(s_a_dot + xi L_dot) D^(k+1) N_m + (L_dot / L)(p_m - k) D^k N_m (p = 0, 1, 0, 1):
    the material rate of D^k r is D^k N q_dot + C[k] q."""
    D = hermite_derivatives(xi, L)
    p = np.array([0.0, 1.0, 0.0, 1.0])
    k = np.arange(3)[:, None]
    return -(s_a_dot + xi * L_dot) * D[1:] + (L_dot / L) * (p[None, :] - k) * D[:3]


def material_rates(mesh, rates, X, V, s):
    """(n_s, 8) material rates (r_dot, phi_dot, r'_dot, phi'_dot) at the material points s of
    the nodal state X, V ((n, 8) on mesh, moving with ``rates``), from the element field:
    D^k N V + C[k] X (k = 0: values, 1: slopes)."""
    s = np.atleast_1d(np.asarray(s, float))
    e = np.clip(np.searchsorted(mesh.node_s, s, side="right") - 1, 0, mesh.n_elements - 1)
    out = np.empty((s.size, 8))
    for j, (si, ei) in enumerate(zip(s, e)):
        L = mesh.element_lengths[ei]
        xi = (si - mesh.node_s[ei]) / L
        D = hermite_derivatives(xi, L)
        C = convective_operator(xi, L, rates.s_a_dot[ei], rates.L_dot[ei])
        # element nodal values per Hermite function: (value a, slope a, value b, slope b)
        Xe = np.stack([X[ei, 0:4], X[ei, 4:8], X[ei + 1, 0:4], X[ei + 1, 4:8]])
        Ve = np.stack([V[ei, 0:4], V[ei, 4:8], V[ei + 1, 0:4], V[ei + 1, 4:8]])
        out[j, 0:4] = D[0] @ Ve + C[0] @ Xe
        out[j, 4:8] = D[1] @ Ve + C[1] @ Xe
    return out


def _part_lengths(element_part, le):
    return tuple(float(np.sum(le[element_part == k])) for k in range(9))


def resplit_due(motion: MeshMotion, t, limit=0.5) -> int:
    """+1 when part I's transition element has grown by more than ``limit`` coarse elements
    (and part IX's shrunk), -1 for the opposite, 0 otherwise."""
    x = motion.transition_stretch(t)
    return 1 if x > limit else (-1 if x < -limit else 0)


def resplit(motion: MeshMotion, t, X, V, k: int):
    """(new MeshMotion with c_ref = c(t), X, V on its nodes): the pattern's transition
    elements re-split at time t.

    k = +1: part I's long transition element (3/2 coarse) becomes a coarse Lagrangian element
    plus a transition element of 1/2 coarse (a new node, exactly on the old cubic field), and
    part IX's short transition element (1/2 coarse) merges with its coarse neighbour into one
    of 3/2 (that neighbour's node is dropped); k = -1 the mirror image. The pattern's nodes keep
    their values and material coordinates, so the only approximation is the dropped node.
    X, V (n, 8): nodal coordinates and rates (exuhoist order) on the mesh at t; the new node's
    rates are the material rates of the old field there (it is a material point), so position
    and material velocity fields are carried over exactly except at the dropped node."""
    cur = motion.mesh_at(t)
    n = list(cur.part_elements)
    if k not in (1, -1):
        raise ValueError("resplit: k must be +1 or -1")
    if (k == 1 and n[8] < 3) or (k == -1 and n[0] < 3):
        raise ValueError("resplit: the pattern has reached the end of the rope")
    s = cur.node_s
    first, last = n[0], sum(n[:8])             # the pattern's first / last node
    if k == 1:       # split part I's transition element, merge part IX's with its neighbour
        new = s[first - 1] + motion.coarse
        s_new = np.concatenate([s[:first], [new], s[first:last + 1], s[last + 2:]])
        n[0] += 1
        n[8] -= 1
    else:            # the mirror image
        new = s[last + 1] - motion.coarse
        s_new = np.concatenate([s[:first - 1], s[first:last + 1], [new], s[last + 1:]])
        n[0] -= 1
        n[8] += 1
    le = np.diff(s_new)
    part = np.repeat(np.arange(9), n)
    m_new = BalanceRopeMesh(element_lengths=le, node_s=s_new, element_part=part,
                            part_lengths=_part_lengths(part, le), part_elements=tuple(n))
    Xn, Vn = remap(cur, np.stack([X, V]), m_new)
    # the new node is a material point (w = 0): its rates are the material rates of the old
    # element's field there; every other node keeps its material coordinate and its mesh
    # velocity, hence its values
    j = first if k == 1 else last
    Vn[j] = material_rates(cur, motion.rates(t), X, V, [s_new[j]])[0]
    c = float(motion.travel(t)[0])
    return MeshMotion(m_new, pattern_weights(m_new), motion.travel, c, motion.coarse), Xn, Vn
