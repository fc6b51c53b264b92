"""Energy classification of mode shapes and their grouping into families.

Classification of a mode (mass-normalised x, potential energy x^T K0 x = omega^2) by the share of
its potential energy held by
  hoisting_left / hoisting_right   the strain energy of that rope (x_rope^T K_rope x_rope);
  balance_longitudinal             the axial-wave part of the rope's (eps, tau) strain energy;
  balance_torsional                the torsional-wave part;
  balance_lateral                  the rest of the balance rope's energy (bending + the
                                   geometric stiffness of the tension: pendulum/string modes).
The (eps, tau) energy 1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2] (MODEL.md Eq. 13/25) is split
exactly (no cross term) along the two wave directions of the coupled rod, the generalized
eigenvectors of (C = [[Q_a, Q_bc], [Q_bc, Q_d]], R = diag(rho, I_p = 2 J_m))
(validation/references/coupled_rod_modal.py): with Costello coupling the "longitudinal" mode
carries some torsion and vice versa; the axial wave is the one whose eigenvector is mostly
stretch (Q_a u'^2 > Q_d phi'^2). The class is the largest share. Kinetic-energy shares (rope,
conveyance, tangential / in-plane normal / out-of-plane translation and rotation of the
balance rope, Eq. 12) are reported too; lateral modes are labelled in-plane or out-of-plane by
their translational kinetic energy. Zero-frequency modes (no potential energy) are classified
by their kinetic energy.

Families (``families``): avoided crossings with the dense lateral spectrum (and, with coupling,
the torsional series) split one longitudinal mode into a few hybrids. The modes with a share
>= 0.15 of a class are grouped while neighbours lie within 2 % in frequency (50 % for the
hoisting ropes, whose successive modes are > 2x apart) and the group holds <= 1.25 modes' worth
of the class; a group whose shares add up to >= 0.3 is a family, reported at its dominant
member with its summed share (~1: clean; 0.3-0.7: a hybrid).
"""
from __future__ import annotations

import numpy as np

__all__ = ["CLASSES", "SHORT", "EnergySplit", "classify", "families", "FAMILY_MIN",
           "FAMILY_SHARE", "FAMILY_GAP", "FAMILY_GAP_DEFAULT"]

CLASSES = ("hoisting_left", "hoisting_right", "balance_longitudinal", "balance_torsional",
           "balance_lateral")
SHORT = {"hoisting_left": "hoist-L", "hoisting_right": "hoist-R", "balance_longitudinal": "BR-long",
         "balance_torsional": "BR-tors", "balance_lateral": "BR-lat"}


class EnergySplit:
    """Potential- and kinetic-energy shares of mode shapes (module docstring).

    Potential: x^T K0 x split into the ropes' blocks and, for the balance rope, the (eps, tau)
    part of the Eq. 13/25 density 1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2] evaluated with
    the linearised strains (d eps, d tau) = (d s / d w) B x at the Gauss points, split exactly
    along the coupled rod's wave directions (generalized eigenvectors of C and R = diag(rho,
    2 J_m)); the rest of x_B^T K_B x_B (bending, geometric stiffness) is "lateral". Kinetic
    (Eq. 12): rho |dr|^2 along the static tangent t, the in-plane normal e_Z x t and
    t x (e_Z x t), the ropes' x^T M x, and the remainder (rotary inertia)."""

    def __init__(self, system, n_gauss=5):
        import scipy.linalg as sla
        from ..model import kinematics as kin
        br = system.scenario.balance_rope
        le = np.asarray(system.element_lengths, float)
        ne = le.size
        xi, wg = kin.gauss_legendre(n_gauss)
        N, dN, ddN = kin.hermite(le, xi)
        self.B = kin.strain_operator(dN, ddN)                       # (ne, ng, 7, 16)
        self.S = kin.position_operator(N)[..., :3, :]               # (ne, ng, 3, 16)
        self.wl = le[:, None] * wg[None, :]
        self.dofs = 8 * np.arange(ne)[:, None] + np.arange(16)[None, :]
        qe = system.q_static[self.dofs]
        w0 = np.einsum("egij,ej->egi", self.B, qe)
        _, ds = kin.local_strains(w0, system.axial, 1)
        self.ds2 = ds[..., :2, :]                                    # d(eps, tau)/dw
        t = w0[..., 0:3] / np.linalg.norm(w0[..., 0:3], axis=-1, keepdims=True)
        n_in = np.cross(np.array([0.0, 0.0, 1.0]), t)
        n_in /= np.maximum(np.linalg.norm(n_in, axis=-1, keepdims=True), 1e-300)
        self.frame = (t, n_in, np.cross(t, n_in))                    # tangent, in-plane, out
        self.rho = br.rho
        Q_bc = 0.5 * (br.Q_b + br.Q_c)
        C = np.array([[br.Q_a, Q_bc], [Q_bc, br.Q_d]])
        R = np.diag([br.rho, 2.0 * br.J_m])
        mu, V = sla.eigh(R, C)                                      # R v = mu C v, v^T C v = 1
        axialness = br.Q_a * V[0] ** 2 / (br.Q_a * V[0] ** 2 + br.Q_d * V[1] ** 2)
        self.i_axial = int(np.argmax(axialness))
        self.Vinv = np.linalg.inv(V)
        self.wave_speeds = 1.0 / np.sqrt(np.maximum(mu, 1e-300))   # inf for I_p = 0
        self.system = system

    def __call__(self, X, lam, chunk=64):
        """Shares for mass-normalised full mode shapes X (n, m) with eigenvalues lam (m,):
        dict of potential shares (CLASSES order, (5, m)) and kinetic shares."""
        s = self.system
        iL, iR, iB = s.slices
        K, M = s.K, s.M
        quad = lambda A, Y: np.einsum("im,im->m", Y, A @ Y)
        E_L = quad(K[iL, iL], X[iL])
        E_R = quad(K[iR, iR], X[iR])
        E_B = quad(K[iB, iB], X[iB])
        T_L = quad(M[iL, iL], X[iL])
        T_R = quad(M[iR, iR], X[iR])
        m = X.shape[1]
        E_w = np.zeros((2, m))
        T_tr = np.zeros((3, m))
        XB = X[iB]
        t, n_in, b = self.frame
        for a in range(0, m, chunk):
            Xe = XB[:, a:a + chunk][self.dofs]                         # (ne, 16, mc)
            dw = np.einsum("egij,ejm->egim", self.B, Xe)
            dse = np.einsum("egsi,egim->egsm", self.ds2, dw)
            A = np.einsum("ij,egjm->egim", self.Vinv, dse)
            E_w[:, a:a + chunk] = np.einsum("eg,egim->im", self.wl, A * A)
            dr = np.einsum("egci,eim->egcm", self.S, Xe)
            for k, d in enumerate((t, n_in, b)):
                c = np.einsum("egc,egcm->egm", d, dr)
                T_tr[k, a:a + chunk] = self.rho * np.einsum("eg,egm->m", self.wl, c * c)
        E_ax, E_tor = E_w[self.i_axial], E_w[1 - self.i_axial]
        E_lat = E_B - E_ax - E_tor
        P = np.vstack([E_L, E_R, E_ax, E_tor, E_lat])
        tot = P.sum(axis=0)
        kin = {"hoisting_left": T_L, "hoisting_right": T_R, "balance_tangential": T_tr[0],
               "balance_in_plane": T_tr[1], "balance_out_of_plane": T_tr[2]}
        kin["balance_rotation"] = np.maximum(1.0 - T_L - T_R - T_tr.sum(axis=0), 0.0)
        scale = np.maximum(np.abs(lam), 1e-300)
        pot = P / scale
        rigid = np.abs(tot) <= 1e-9 * max(float(np.max(np.abs(lam))), 1.0)
        pot[:, rigid] = 0.0                      # no potential energy: shares undefined
        return pot, kin, rigid, tot


def classify(pot, kin, rigid):
    """Class index per mode (CLASSES) and the lateral plane label."""
    cls = np.argmax(pot, axis=0)
    if np.any(rigid):
        kk = np.vstack([kin["hoisting_left"], kin["hoisting_right"], kin["balance_tangential"],
                        kin["balance_rotation"],
                        kin["balance_in_plane"] + kin["balance_out_of_plane"]])
        cls[rigid] = np.argmax(kk[:, rigid], axis=0)
    plane = np.where(kin["balance_out_of_plane"] > kin["balance_in_plane"], "out-of-plane",
                     "in-plane")
    return cls, plane


FAMILY_MIN = 0.15     # a mode joins a family of class c if its share of c is at least this
FAMILY_SHARE = 0.3    # a family counts if its members' shares of c add up to at least this
FAMILY_GAP = {"hoisting_left": 0.5, "hoisting_right": 0.5}   # relative gap closing a family
FAMILY_GAP_DEFAULT = 0.02
# balance rope: members closer than 2 % in frequency (avoided crossings with the dense lateral
# spectrum split one mode into a few almost equal ones); hoisting ropes: 50 %, since successive
# longitudinal modes of a rope with an end mass lie at least a factor 2 apart (beta_1 < pi/2,
# beta_2 > pi), so fragments closer than that belong to one mode.


def families(freq, share, p_min=FAMILY_MIN, s_min=FAMILY_SHARE, gap=FAMILY_GAP_DEFAULT):
    """Families of one class in a frequency-sorted mode list: modes with share >= p_min,
    grouped while consecutive members are within ``gap`` (relative) in frequency and the
    group's shares stay <= 1.25; a group is a family if its shares add up to >= s_min. A clean
    mode is a family of one (S ~ 1); a mode split by an avoided crossing is reported once, at
    its dominant member.

    Parameters
    ----------
    freq : array_like, shape (m,)
        Mode frequencies, ascending [Hz].
    share : array_like, shape (m,)
        Each mode's share of the class's potential energy.
    p_min : float, default FAMILY_MIN (0.15)
        The smallest share of a member.
    s_min : float, default FAMILY_SHARE (0.3)
        The smallest summed share of a family.
    gap : float, default FAMILY_GAP_DEFAULT (0.02)
        Relative frequency gap that closes a family.

    Returns
    -------
    list of tuple
        [(f, S, members)]: f the frequency of the member with the largest share, S the summed
        share, members the mode indices.
    """
    freq, share = np.asarray(freq, float), np.asarray(share, float)
    idx = np.flatnonzero((share >= p_min) & (freq > 1e-6))
    groups, cur = [], []
    for i in idx:
        # a new family after a gap, or when this member would make the family hold more than
        # one mode's worth (1.25) of the class: two distinct close modes, e.g. the two equal
        # branches of the balance rope near H = 0
        if cur and (freq[i] > freq[cur[-1]] * (1 + gap) or share[cur].sum() + share[i] > 1.25):
            groups.append(cur)
            cur = []
        cur.append(int(i))
    if cur:
        groups.append(cur)
    out = []
    for g in groups:
        S = float(share[g].sum())
        if S >= s_min:
            out.append((float(freq[g][np.argmax(share[g])]), S, g))
    return out

