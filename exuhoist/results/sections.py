"""Section forces of the balance rope recovered from the elements' equilibrium (MODEL.md s.4).

Why not the strain at a point: the cable is stiff (Q_a / N ~ 1e5..1e8), and in the bend the
axial strain of the cubic element is dominated by its interpolation error, so
N = Q_a eps + Q_bc tau read at a node swings by hundreds of newtons within one 0.2 m element
of the paper's loop and shows compression where the rope is in tension
(docs/section_forces.md). The force an element transmits through its nodes is, in contrast,
fixed by the element's balance with its neighbours; this module reads the section forces
from there.

Element vector (16 rows, exuhoist order [r, phi, r', phi'] for node a then node b; the sign of
reference/ancf16lc.py: everything on the left-hand side)

    f^e = f_el + f_damp + f_inertia - f_grav - (element loads),

  f_el      = d/dq_e of the element strain energy, Eq. 13/25
              1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2 + EI kappa^2], Q_bc = (Q_b + Q_c)/2,
              in the measures of the backend that produced the state (``measures``):
              "paper" (reference): eps Green (r'.r' - 1)/2 (or engineering), kappa^2 =
              |r' x r''|^2/|r'|^6, all on ``n_gauss`` points;
              "exudyn" (plugin): eps = |r'| - 1, axial/coupling/torsion on 5 points, bending
              1/2 EI |r' x r''|^2/|r'|^4 (Exudyn's curvature vector) on 3 points;
  f_damp    = zeta_B times the same quadratic form in the strain rates (Eq. 13, 23); the paper
              measure uses the reference's regularised bending rate
              d(kappa^2)/dt / (2 sqrt(kappa^2 + kappa0^2));
  f_inertia = int N^T rho a (Eq. 12 translational, a the material acceleration) plus the rotary
              part M_u(r') u_tt + f_qv of Eq. 12/22 (kinematics.frame_inertia; J_m);
  f_grav    = int N^T rho (0, -g, 0) (Eq. 14).

The axially moving mesh (model/moving_mesh.py; ``rates``): the nodes' coordinates are those of
the material point at the node, but the nodes move through the material, so their time
derivatives are mesh rates. The strain rates of the damping and the acceleration of the
inertia are then the MATERIAL ones at fixed s: with u = s_a_dot + xi L_dot the mesh speed at
xi, C_k = -u D^(k+1) N + (L_dot/L)(p - k) D^k N (moving_mesh.convective_operator) and
N_tt = u^2 D^2 N + [2 (1 - p) u L_dot/L - (s_a_ddot + xi L_ddot)] D N + p (L_ddot/L) N
(p = 0, 1, 0, 1 the powers of L in the Hermite functions),

    material rate of D^k r = D^k N q_dot + C_k q,   a = N q_ddot + 2 C_0 q_dot + N_tt q.

This is the balance of the material the element holds at time t. The plugin's element
equations (Lagrange's on the element's kinetic energy, plugin/rope_kernel.py
moving_mesh_inertia) differ from it per element by the momentum flux rho s_dot v through the
moving nodes, which cancels between neighbours: the assembled equations are the same, but only
the material balance gives the force in the rope's cross-section (on a rope running round the
loop at speed c it is rho c^2 larger than the flux form's). The rotary inertia keeps the
plugin's form (M_u on the nodal accelerations, f_qv on the material rates: rope_element.py).

f^e is the generalized force the rest of the rope (and the supports) apply to element e
through its 16 nodal coordinates. Section force at node k, SIGN CONVENTION: the action of the
rope beyond the node (larger s) on the rope before it:

    from the element on the left  (e = k-1, its node b):  (F, G, P) =  f^e[8:11], f^e[12:15], f^e[11]
    from the element on the right (e = k,   its node a):  (F, G, P) = -f^e[0:3], -f^e[4:7], -f^e[3]

Both agree when the assembled residual at node k vanishes (statics, or a dynamic state with
its accelerations); their difference is the residual plus any load applied at the node (a
rope-rope contact force). F is the section force vector: N = F . t is the tension (> 0 in
tension), F - N t the shear. The virtual work F . dr + G . dr' + P dphi at the node, written
with the section's virtual rotation dtheta (dr' = d|r'| t + |r'| dtheta x t, and
dtheta . t = dphi + m(r') . dr', m the chart term of kinematics.frame_inertia) gives the moment

    M = |r'| t x (G - P m) + P t :   bending part M_b = |r'| t x (G - P m),  twist T = P

(the component G . t, work-conjugate to d|r'|, and the phi' row have no continuum counterpart:
their section values are discretisation residues and are not returned).

Why it is accurate: the element energy and the damping are invariant under translation, so the
r rows of f_el + f_damp sum to zero in each element, and the nodal F of a chain is exactly the
support reaction plus the integral of the loads (weight, inertia) over the part before the
node: the local strain error does not enter. Rotation invariance about the chart axis (the
bending plane of the planar loop) gives the same for M about that axis. Inside an element
(``xi``) F and M are continued by the balance of the piece [node a, xi] under the distributed
loads q = rho (0, -g, 0) - rho a (rotary inertia left out):

    F(xi) = F_a - int_0^xi q ds,   M(xi) = M_a + (r_a - r(xi)) x F_a - int_0^xi (r - r(xi)) x q ds.

Everything is vectorised over elements and points. Charts (kinematics.py "Charts"): the state
is rotated into chart psi, evaluated there and the vectors rotated back; scalars do not depend
on the chart.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..model import kinematics as kin

__all__ = ["SectionForces", "PointForces", "element_force_vectors", "section_forces",
           "state_section_forces", "material_node_velocity", "material_acceleration",
           "MEASURES", "FIELDS"]

MEASURES = ("paper", "exudyn")
#: the nodal fields a BalanceRopeState / BalanceRopeHistory stores: name -> SectionForces attribute
FIELDS = {"axial_force": "N", "bending_moment": "M_bend", "twisting_moment": "T",
          "curvature": "kappa", "shear_force": "shear_norm"}
_RULE_EXUDYN = (5, 3)          # Gauss points of Exudyn's cable: axial (order 9), bending (order 5)
_P = np.array([0.0, 1.0, 0.0, 1.0])    # power of L in the Hermite functions N1..N4


@dataclass
class PointForces:
    """Section forces at points inside the elements (each (ne, npts) or (ne, npts, 3)):
    s reference arc length, the rest as in SectionForces."""
    s: np.ndarray
    F: np.ndarray
    N: np.ndarray
    shear: np.ndarray
    M: np.ndarray
    M_bend: np.ndarray
    T: np.ndarray
    t: np.ndarray


@dataclass
class SectionForces:
    """Recovered section forces at the nodes (module docstring for the definitions and signs).

    s (n,) node material coordinate [m]; F (n, 3) section force [N] (mean of the two sides);
    F_left, F_right (n, 3) the two sides' values (NaN at the end without that side); N (n,)
    tension [N]; shear (n, 3) F - N t [N]; M (n, 3) moment vector [N m]; M_bend (n,) |bending
    part| [N m]; T (n,) twisting moment [N m]; kappa (n,) = M_bend / EI [1/m], the curvature
    the bending moment implies; t (n, 3) unit tangent; mismatch (n,) |F_left - F_right| [N]
    (the equilibrium residual plus nodal loads); points: PointForces at ``xi`` inside each
    element, or None."""
    s: np.ndarray
    F: np.ndarray
    F_left: np.ndarray
    F_right: np.ndarray
    N: np.ndarray
    shear: np.ndarray
    M: np.ndarray
    M_bend: np.ndarray
    T: np.ndarray
    kappa: np.ndarray
    t: np.ndarray
    mismatch: np.ndarray
    points: PointForces | None = None

    @property
    def shear_norm(self) -> np.ndarray:
        """(n,) |F - N t| [N]."""
        return np.linalg.norm(self.shear, axis=1)

    def fields(self) -> dict:
        """{name: (n,) array} of :data:`FIELDS` (the stored nodal channels)."""
        return {name: np.asarray(getattr(self, attr), float).copy()
                for name, attr in FIELDS.items()}


# ---------------------------------------------------------------- inputs

def _section_values(section, zeta_B, J_m):
    get = (lambda k, d=None: section.get(k, d)) if isinstance(section, Mapping) \
        else (lambda k, d=None: getattr(section, k, d))
    try:
        out = {k: float(get(k)) for k in ("Q_a", "Q_b", "Q_c", "Q_d", "EI", "rho")}
    except TypeError:
        raise ValueError("section needs Q_a, Q_b, Q_c, Q_d, EI and rho (a scenario's "
                         "balance_rope or a mapping)") from None
    out["Q_bc"] = 0.5 * (out["Q_b"] + out["Q_c"])
    out["zeta_B"] = float((get("zeta_B", 0.0) or 0.0) if zeta_B is None else zeta_B)
    out["J_m"] = float((get("J_m", 0.0) or 0.0) if J_m is None else J_m)
    return out


def _nodes(Y, n, name):
    if Y is None:
        return None
    Y = np.asarray(Y, float)
    if Y.shape == (8 * n,):
        Y = Y.reshape(n, 8)
    if Y.shape != (n, 8):
        raise ValueError(f"{name} must have shape ({n}, 8) (exuhoist node order), got {Y.shape}")
    return Y


def _rates(rates, ne):
    """(s_a_dot, L_dot, s_a_ddot, L_ddot), each (ne, 1, 1), of a MeshRates-like object, or
    None for a fixed mesh (or a mesh that does not move)."""
    if rates is None:
        return None
    out = []
    for k in ("s_a_dot", "L_dot", "s_a_ddot", "L_ddot"):
        a = np.asarray(getattr(rates, k), float).ravel()
        if a.shape != (ne,):
            raise ValueError(f"rates.{k} must have shape ({ne},), got {a.shape}")
        out.append(a[:, None, None])
    return None if not any(np.any(a) for a in out) else tuple(out)


def _elements(Y):
    """(ne, 16) element arrays from node arrays (n, 8)."""
    return np.concatenate([Y[:-1], Y[1:]], axis=1)


def _chart_nodes(Y, psi):
    """Node arrays with r and r' rotated into chart psi (kinematics.to_chart per node)."""
    if Y is None or not psi:
        return Y
    R = kin.chart_rotation(psi)
    Y = Y.copy()
    Y[:, 0:3] = Y[:, 0:3] @ R
    Y[:, 4:7] = Y[:, 4:7] @ R
    return Y


# ---------------------------------------------------------------- moving-mesh kinematics

def _mesh_terms(le, xi, N, dN, ddN, mr):
    """Convective operators C_0, C_1, C_2 and N_tt (each (ne, ng, 4)) of the moving mesh at
    the points xi (module docstring)."""
    sad, Ld, sadd, Ldd = mr
    L = le[:, None, None]
    x = np.asarray(xi, float)[None, :, None]
    u = sad + x * Ld
    D3 = np.broadcast_to(np.stack([12 / L ** 3, 6 / L ** 2, -12 / L ** 3, 6 / L ** 2], -1)[:, :, 0],
                         N.shape)
    r = Ld / L
    C0 = -u * dN + r * _P * N
    C1 = -u * ddN + r * (_P - 1.0) * dN
    C2 = -u * D3 + r * (_P - 2.0) * ddN
    Ntt = u * u * ddN + (2.0 * (1.0 - _P) * u * r - (sadd + x * Ldd)) * dN + _P * (Ldd / L) * N
    return C0, C1, C2, Ntt


def _field(N, Y, c0):
    """Hermite field (..., 3) of components c0..c0+2 (r or its rates) of element arrays Y."""
    nodal = np.stack([Y[:, c0:c0 + 3], Y[:, c0 + 4:c0 + 7], Y[:, c0 + 8:c0 + 11],
                      Y[:, c0 + 12:c0 + 15]], axis=1)                 # (ne, 4, 3)
    return np.einsum("e...k,ekc->e...c", N, nodal)


def _acceleration(le, xi, N, dN, ddN, qe, ve, ae, mr):
    """(ne, ng, 3) material acceleration of r at the points xi (N etc. at those points)."""
    a = _field(N, ae, 0)
    if mr is not None:
        C0, _, _, Ntt = _mesh_terms(le, xi, N, dN, ddN, mr)
        a = a + 2.0 * _field(C0, ve, 0) + _field(Ntt, qe, 0)
    return a


def material_acceleration(X, V, A, element_lengths, xi, rates=None):
    """(ne, npts, 3) acceleration of the rope's material at the points ``xi`` (in [0, 1]) of
    every element: N q_ddot + 2 C_0 q_dot + N_tt q on the moving mesh (module docstring), the
    interpolated nodal accelerations on a fixed one.

    Parameters
    ----------
    X, V, A : array_like, shape (n, 8)
        Node coordinates and their (mesh) rates, exuhoist order.
    element_lengths : array_like, shape (n - 1,)
        The current material element lengths [m].
    xi : array_like
        Points in the elements.
    rates : moving_mesh.MeshRates, default None
        The mesh motion (None: a fixed mesh).

    Returns
    -------
    ndarray
    """
    le = np.asarray(element_lengths, float).ravel()
    n = le.size + 1
    X, V, A = (_nodes(Y, n, nm) for Y, nm in ((X, "X"), (V, "V"), (A, "A")))
    xi = np.atleast_1d(np.asarray(xi, float))
    N, dN, ddN = kin.hermite(le, xi)
    return _acceleration(le, xi, N, dN, ddN, _elements(X), _elements(V), _elements(A),
                         _rates(rates, le.size))


# ---------------------------------------------------------------- local stresses (w-space)

def _cross_matrix(v):
    """[v]x (..., 3, 3) with [v]x u = v x u."""
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def _exudyn_curvature(w):
    """Exudyn's curvature vector kappa = (r' x r'')/|r'|^2 (..., 3) and d kappa / d(r', r'')
    (..., 3, 6): d/dr' = (-[r'']x - 2 kappa r'^T)/|r'|^2, d/dr'' = [r']x/|r'|^2."""
    a, c = w[..., 0:3], w[..., 3:6]
    g = np.einsum("...i,...i->...", a, a)[..., None]
    k = np.cross(a, c) / g
    J = np.concatenate([(-_cross_matrix(c) - 2.0 * k[..., :, None] * a[..., None, :]) / g[..., None],
                        _cross_matrix(a) / g[..., None]], axis=-1)
    return k, J


def _axial_torsion_stress(w, wd, m, axial, kappa0, with_bending):
    """w-space stress (..., 7) = dW/dw + dD/dw_dot of the axial, coupling, torsion (and, with
    with_bending, the paper's bending) terms at points with local variables w and rates wd."""
    s, ds = kin.local_strains(w, axial, order=1)
    e, t = s[..., 0], s[..., 1]
    Nn = m["Q_a"] * e + m["Q_bc"] * t
    Mt = m["Q_bc"] * e + m["Q_d"] * t
    sig = Nn[..., None] * ds[..., 0, :] + Mt[..., None] * ds[..., 1, :]
    if with_bending:
        sig = sig + 0.5 * m["EI"] * ds[..., 2, :]
    if wd is not None and m["zeta_B"]:
        ed = np.einsum("...i,...i->...", ds[..., 0, :], wd)
        td = np.einsum("...i,...i->...", ds[..., 1, :], wd)
        z = m["zeta_B"]
        sig = sig + z * ((m["Q_a"] * ed + m["Q_bc"] * td)[..., None] * ds[..., 0, :]
                         + (m["Q_bc"] * ed + m["Q_d"] * td)[..., None] * ds[..., 1, :])
        if with_bending:
            dk = ds[..., 2, :] / (2.0 * np.sqrt(np.maximum(s[..., 2], 0.0) + kappa0 ** 2))[..., None]
            kd = np.einsum("...i,...i->...", dk, wd)
            sig = sig + z * m["EI"] * kd[..., None] * dk
    return sig


def _exudyn_bending_stress(w, wd, m):
    """w-space stress (..., 7) of Exudyn's bending energy 1/2 EI |kappa|^2 and its damping
    zeta_B EI kappa_dot . d kappa (kappa the curvature vector (r' x r'')/|r'|^2)."""
    k, J = _exudyn_curvature(w)
    mom = m["EI"] * k
    if wd is not None and m["zeta_B"]:
        mom = mom + m["zeta_B"] * m["EI"] * np.einsum("...ij,...j->...i", J, wd[..., 0:6])
    sig = np.zeros(w.shape)
    sig[..., 0:6] = np.einsum("...ij,...i->...j", J, mom)
    return sig


def _rotary_inertia(ue, ude, udde, J_m):
    """u-space rotary inertia force (..., 4) M_u(r') u_tt + f_qv (Eq. 12/22) with u = (r', phi):
    f_qv = dM_u/dt u_dot - 1/2 d/dr' (u_dot^T M_u u_dot) (kinematics.frame_inertia)."""
    a = ue[..., 0:3]
    Mu, dM = kin.frame_inertia(a, J_m, order=1)
    f = np.einsum("...ij,...j->...i", Mu, udde)
    if ude is not None:
        Mdot = np.einsum("...kij,...k->...ij", dM, ude[..., 0:3])
        f = f + np.einsum("...ij,...j->...i", Mdot, ude)
        f[..., 0:3] -= 0.5 * np.einsum("...i,...kij,...j->...k", ude, dM, ude)
    return f


# ---------------------------------------------------------------- element vectors

def _rule_forces(le, qe, ve, ae, m, mr, ng, kind, axial, kappa0):
    """f^e (ne, 16) contributions of one Gauss rule: kind "axial" (axial, coupling, torsion,
    and with the paper's measures bending; plus inertia and gravity), "paper" (the same with
    bending) or "bending" (Exudyn's bending only)."""
    xi, wg = kin.gauss_legendre(ng)
    N, dN, ddN = kin.hermite(le, xi)
    B = kin.strain_operator(dN, ddN)                          # (ne, ng, 7, 16)
    wl = le[:, None] * wg[None, :]
    w = np.einsum("egij,ej->egi", B, qe)
    conv = None if mr is None else _mesh_terms(le, xi, N, dN, ddN, mr)
    wd = None
    if ve is not None:
        wd = np.einsum("egij,ej->egi", B, ve)
        if conv is not None:
            wd = wd + np.einsum("egij,ej->egi", kin.strain_operator(conv[1], conv[2]), qe)
    if kind == "bending":
        sig = _exudyn_bending_stress(w, wd, m)
        return np.einsum("eg,egij,egi->ej", wl, B, sig)
    sig = _axial_torsion_stress(w, wd, m, axial, kappa0, kind == "paper")
    f = np.einsum("eg,egij,egi->ej", wl, B, sig)
    S = kin.position_operator(N)                              # (ne, ng, 4, 16)
    load = np.zeros(w.shape[:-1] + (4,))
    load[..., 1] = -m["rho"] * m["g"]
    if ae is not None:
        load[..., 0:3] -= m["rho"] * _acceleration(le, xi, N, dN, ddN, qe, ve, ae, mr)
    f -= np.einsum("eg,egci,egc->ei", wl, S, load)
    if ae is not None and m["J_m"]:
        B0 = kin.frame_operator(N, dN)                        # u = (r', phi) = B0 qe
        u = np.einsum("egij,ej->egi", B0, qe)
        ud = None
        if ve is not None:
            ud = np.einsum("egij,ej->egi", B0, ve)
            if conv is not None:
                ud = ud + np.einsum("egij,ej->egi", kin.frame_operator(conv[0], conv[1]), qe)
        udd = np.einsum("egij,ej->egi", B0, ae)
        f += np.einsum("eg,egij,egi->ej", wl, B0, _rotary_inertia(u, ud, udd, m["J_m"]))
    return f


def element_force_vectors(X, element_lengths, section, g=9.81, V=None, A=None, *,
                          measures="paper", axial="green", n_gauss=5, kappa0=1e-3,
                          zeta_B=None, J_m=None, psi=0.0, element_loads=None, rates=None):
    """The element vectors f^e of the module docstring.

    Parameters
    ----------
    X : array_like, shape (n, 8) or (8n,)
        Node coordinates [r(3), phi, r'(3), phi'] (exuhoist order, absolute, phi in chart psi).
    element_lengths : array_like, shape (n - 1,)
        Material element lengths [m] (on a moving mesh those of the current time).
    section : mapping or object
        Q_a, Q_b, Q_c, Q_d, EI, rho (and zeta_B, J_m, used when V resp. A are given): a
        scenario's ``balance_rope`` or a dict.
    g : float, default 9.81
        Gravity [m/s^2] along -Y.
    V, A : array_like, shape (n, 8), default None
        Nodal velocities and accelerations of the same coordinates (None: no damping, no
        inertia, as for a static state); on a moving mesh the nodal (mesh) rates.
    measures : {"paper", "exudyn"}, default "paper"
        The strain measures and Gauss rules of the backend that produced X: "paper" the
        reference's (``axial``, ``n_gauss``, ``kappa0``), "exudyn" the plugin's.
    axial : {"green", "engineering"}, default "green"
        The axial strain of the "paper" measures.
    n_gauss : int, default 5
        Gauss points of the "paper" measures.
    kappa0 : float, default 1e-3
        The reference's regularisation of the bending damping [1/m].
    zeta_B, J_m : float, default None
        Override the section's damping time [s] and rotary inertia [kg m].
    psi : float, default 0.0
        The chart of phi [rad] (kinematics.py "Charts").
    element_loads : array_like, shape (n - 1, 16), default None
        Further external element forces (right-hand side, global components).
    rates : moving_mesh.MeshRates, default None
        The mesh motion at this time (s_a_dot, L_dot, s_a_ddot, L_ddot per element); None: a
        fixed mesh.

    Returns
    -------
    ndarray, shape (n - 1, 16)
        f^e in global components.

    Raises
    ------
    ValueError
        For an unknown measure, arrays of the wrong shape, a section without its
        coefficients, or a tangent along the chart's singular axis.
    """
    if measures not in MEASURES:
        raise ValueError(f"measures must be one of {MEASURES}, got {measures!r}")
    le = np.asarray(element_lengths, float).ravel()
    n = le.size + 1
    X, V, A = (_nodes(Y, n, nm) for Y, nm in ((X, "X"), (V, "V"), (A, "A")))
    if X is None:
        raise ValueError("X (the node coordinates) is required")
    m = _section_values(section, zeta_B, J_m)
    m["g"] = float(g)
    mr = _rates(rates, le.size)
    qe, ve, ae = (None if Y is None else _elements(_chart_nodes(Y, psi)) for Y in (X, V, A))
    if measures == "exudyn":
        f = (_rule_forces(le, qe, ve, ae, m, mr, _RULE_EXUDYN[0], "axial", "engineering", kappa0)
             + _rule_forces(le, qe, ve, ae, m, mr, _RULE_EXUDYN[1], "bending", None, kappa0))
    else:
        f = _rule_forces(le, qe, ve, ae, m, mr, int(n_gauss), "paper", axial, kappa0)
    f = kin.from_chart_vector(f, psi)
    if element_loads is not None:
        f = f - np.asarray(element_loads, float).reshape(le.size, 16)
    return f


# ---------------------------------------------------------------- recovery

def _chart_term_vector(a):
    """m(r') (..., 3) with omega_t = phi_dot + m . r'_dot (kinematics.frame_inertia):
    m = r'_Z / (rho2 |r'|) (-r'_Y, r'_X, 0), chart components."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    rho2 = ax * ax + ay * ay
    f = az / (rho2 * np.sqrt(rho2 + az * az))
    return np.stack([-f * ay, f * ax, np.zeros_like(ax)], -1)


def _moment(a, G, P, psi):
    """Moment vector (global) from the slope rows G (global) and the phi row P at slopes a
    (global): M = |r'| t x (G - P m) + P t (module docstring; m in the chart, rotated back)."""
    R = kin.chart_rotation(psi) if psi else np.eye(3)
    mg = _chart_term_vector(a @ R) @ R.T
    L = np.linalg.norm(a, axis=-1, keepdims=True)
    t = a / L
    return L * np.cross(t, G - P[..., None] * mg) + P[..., None] * t


def _mean(left, right):
    out = 0.5 * (left + right)
    out[0], out[-1] = right[0], left[-1]
    return out


def section_forces(X, element_lengths, section, g=9.81, V=None, A=None, *, measures="paper",
                   axial="green", n_gauss=5, kappa0=1e-3, zeta_B=None, J_m=None, psi=0.0,
                   element_loads=None, rates=None, xi=None, s0=0.0):
    """Section forces at the nodes (and at ``xi`` inside every element) recovered from the
    element equilibrium (module docstring: definitions, signs, accuracy).

    Parameters
    ----------
    X, element_lengths, section, g, V, A, measures, axial, n_gauss, kappa0, zeta_B, J_m, psi,
    element_loads, rates
        As :func:`element_force_vectors`. A dynamic state needs V and A (with V but no A the
        inertia is left out: an error of about rho l_e |a| / 2 at a node).
    xi : array_like, default None
        Points in [0, 1] inside every element where the forces are also wanted
        (``SectionForces.points``).
    s0 : float, default 0.0
        Material coordinate of node 0 [m].

    Returns
    -------
    SectionForces

    Raises
    ------
    ValueError
        As :func:`element_force_vectors`.
    """
    le = np.asarray(element_lengths, float).ravel()
    n = le.size + 1
    X = _nodes(X, n, "X")
    fe = element_force_vectors(X, le, section, g, V, A, measures=measures, axial=axial,
                               n_gauss=n_gauss, kappa0=kappa0, zeta_B=zeta_B, J_m=J_m, psi=psi,
                               element_loads=element_loads, rates=rates)
    nan3 = np.full((1, 3), np.nan)
    F_left = np.concatenate([nan3, fe[:, 8:11]])
    F_right = np.concatenate([-fe[:, 0:3], nan3])
    G = _mean(np.concatenate([nan3, fe[:, 12:15]]), np.concatenate([-fe[:, 4:7], nan3]))
    P = _mean(np.concatenate([[np.nan], fe[:, 11]]), np.concatenate([-fe[:, 3], [np.nan]]))
    F = _mean(F_left, F_right)
    a = X[:, 4:7]
    t = a / np.linalg.norm(a, axis=1, keepdims=True)
    M = _moment(a, G, P, psi)
    N = np.einsum("ij,ij->i", F, t)
    T = np.einsum("ij,ij->i", M, t)
    Mb = np.linalg.norm(M - T[:, None] * t, axis=1)
    mismatch = np.linalg.norm(F_left - F_right, axis=1)
    mismatch[[0, -1]] = 0.0
    s = s0 + np.concatenate([[0.0], np.cumsum(le)])
    pts = None
    if xi is not None:
        pts = _inside(X, V, A, le, section, g, fe, np.atleast_1d(np.asarray(xi, float)), s,
                      psi, _rates(rates, le.size))
    EI = _section_values(section, 0.0, 0.0)["EI"]
    return SectionForces(s, F, F_left, F_right, N, F - N[:, None] * t, M, Mb, T, Mb / EI, t,
                         mismatch, pts)


def _inside(X, V, A, le, section, g, fe, xi, s_nodes, psi, mr, n_sub=5):
    """PointForces at xi (np,) in every element by the balance of the piece [node a, xi]
    (module docstring), loads by an n_sub-point Gauss rule on [0, xi] (exact for gravity and
    for the translational inertia of cubic fields: degree <= 6 needs 4 points)."""
    rho = _section_values(section, 0.0, 0.0)["rho"]
    qe = _elements(X)
    ve = None if V is None else _elements(V)
    ae = None if A is None else _elements(A)
    Fa = -fe[:, 0:3]                                                  # (ne, 3), global
    Ma = _moment(X[:-1, 4:7], -fe[:, 4:7], -fe[:, 3], psi)
    x_s, w_s = kin.gauss_legendre(n_sub)
    sub = (xi[:, None] * x_s[None, :]).ravel()                        # (np ns,)
    Ns, dNs, ddNs = kin.hermite(le, sub)
    Np, dNp = kin.hermite(le, xi)[:2]                                 # (ne, np, 4)
    r_sub = _field(Ns, qe, 0)                                         # (ne, np ns, 3)
    q_sub = np.zeros_like(r_sub)
    q_sub[..., 1] = -rho * g
    if ae is not None:
        q_sub -= rho * _acceleration(le, sub, Ns, dNs, ddNs, qe,
                                     np.zeros_like(qe) if ve is None else ve, ae, mr)
    shape = (le.size, xi.size, n_sub, 3)
    r_sub, q_sub = r_sub.reshape(shape), q_sub.reshape(shape)
    wsub = le[:, None, None] * xi[None, :, None] * w_s[None, None, :]  # (ne, np, ns)
    r_p = _field(Np, qe, 0)                                           # (ne, np, 3)
    a_p = _field(dNp, qe, 0)
    F = Fa[:, None, :] - np.einsum("eps,epsc->epc", wsub, q_sub)
    arm = r_sub - r_p[:, :, None, :]
    Mq = np.einsum("eps,epsc->epc", wsub, np.cross(arm, q_sub))
    M = Ma[:, None, :] + np.cross(X[:-1, None, 0:3] - r_p, Fa[:, None, :]) - Mq
    t = a_p / np.linalg.norm(a_p, axis=-1, keepdims=True)
    N = np.einsum("epc,epc->ep", F, t)
    T = np.einsum("epc,epc->ep", M, t)
    Mb = np.linalg.norm(M - T[..., None] * t, axis=-1)
    s = s_nodes[:-1, None] + xi[None, :] * le[:, None]
    return PointForces(s, F, N, F - N[..., None] * t, M, Mb, T, t)


# ---------------------------------------------------------------- states

def material_node_velocity(X, V, node_speed=None):
    """(n, 3) material velocity of the rope at its nodes: the nodal rate of r less the mesh's
    transport, V_r - s_dot r' (model/moving_mesh.py: a node's coordinates are those of the
    material point at s_i(t), so d/dt r(s_i(t), t) = r_t + s_i_dot r'); node_speed (n,) the
    nodes' s_dot [m/s] (moving_mesh.node_speeds), None on a fixed mesh (V_r itself)."""
    X, V = np.asarray(X, float), np.asarray(V, float)
    if node_speed is None:
        return V[:, 0:3].copy()
    return V[:, 0:3] - np.asarray(node_speed, float)[:, None] * X[:, 4:7]


def state_section_forces(state, scenario, backend, *, axial=None, V=None, A=None, psi=0.0,
                         xi=None, element_lengths=None, **options):
    """section_forces of a static BalanceRopeState (results/solution.py; its ``q`` (8n,) holds
    the nodes' [r, phi, r', phi']) solved by ``backend``.

    Parameters
    ----------
    state : BalanceRopeState
        With ``q`` and ``s``.
    scenario : Scenario
        Its balance_rope gives the section, its g the gravity.
    backend : {"numpy", "exudyn"}
        "numpy": the reference's measures (axial default 'green', or the static solution's
        info["axial_strain"] passed as ``axial``); "exudyn": the plugin's.
    axial, V, A, psi, xi, options
        As :func:`section_forces`.
    element_lengths : array_like, default None
        Default: the differences of the state's node coordinates s.

    Returns
    -------
    SectionForces

    Raises
    ------
    ValueError
        A state without q, or an unknown backend.
    """
    if state.q is None:
        raise ValueError("the state holds no nodal coordinates q (section-force recovery needs "
                         "r' and phi' as well as r and phi)")
    if element_lengths is None:
        element_lengths = np.diff(np.asarray(state.s, float))
    if backend == "numpy":
        kw = dict(measures="paper", axial=axial or "green")
    elif backend == "exudyn":
        kw = dict(measures="exudyn")
    else:
        raise ValueError(f"backend must be 'numpy' or 'exudyn', got {backend!r}")
    kw.update(options)
    return section_forces(np.asarray(state.q, float).reshape(-1, 8), element_lengths,
                          scenario.balance_rope, scenario.g, V=V, A=A, psi=psi, xi=xi,
                          s0=float(np.asarray(state.s, float)[0]), **kw)
