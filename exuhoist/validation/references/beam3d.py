"""An independent "ANSYS Beam188-style" reference for the hoist's natural frequencies.

Everything here is separate from exuhoist's own elements and eigen-solver: NumPy / SciPy, Exudyn's
geometrically exact 3-D beam and the planar elastica BVP of ``elastica.py`` (initial guess only).

Element: Exudyn's ``ObjectBeamGeometricallyExact`` (1.13.6; "Beam3D"): a 2-node shear-deformable
Simo-Reissner beam on two rigid-body nodes, strains from the relative SE(3) motion of the node
frames (constant axial, shear, torsion and bending strain per element: no shear locking), lumped
(Lobatto) translational and rotary mass, stress-free in the REFERENCE configuration of its nodes
(checked: a curved reference with zero displacement has zero residual). Like ANSYS Beam188: a
linear Timoshenko beam with 6 dofs per node, large rotations, no axial-torsional (Costello)
coupling; so the comparison with exuhoist is made with Q_b = Q_c = 0.
Nodes: ``NodeRigidBodyRxyz`` (Tait-Bryan x-y-z, R = Rx Ry Rz; 6 coordinates, no algebraic
constraint; the beam axis is the node's local x; with tangents in the X-Y plane the second angle
stays ~0, far from its singularity at +-pi/2).
Section (rope as a beam): EA = Q_a, GJ = Q_d, EI_y = EI_z = EI, shear stiffness GA = 0.4 EA
(shear-rigid in effect: EI / (GA l_e^2) < 1e-6), mass rho per length, rotary inertia
diag(2 J_m, J_m, J_m) per length (polar, bending; the ANCF16LC rotary energy 1/2 J_m (|n_dot|^2 +
|b_dot|^2) has the same inertia).
Gravity: nodal forces rho g (l_{e-1} + l_e)/2 (consistent with the lumped mass). (Exudyn's
LoadMassProportional on this element maps the second node's share to wrong coordinates in
1.13.6, so it is not used.)

What Exudyn provides: the ODE2 residual r(q) (its ComputeODE2RHS, sign: r = internal - applied)
and the mass matrix (ComputeMassMatrix). What is done here: the tangent K = dr/dq by central
differences with graph colouring (a node couples only to its chain neighbours: 3 colours x 6
coordinates x 2 residual calls; steps 1e-6 m / 1e-7 rad: truncation O(h^2), round-off ~1e-5 N/m
against stiffnesses >= 1e2 N/m), because the element's analytic Jacobian in 1.13.6 omits the
derivative of the rotation parametrisation (geometric stiffness of curved states); Newton
iterations on it for the statics; eliminated constraints; shift-invert Lanczos for the modes.

Hoist model (``BeamHoist``), mirroring MODEL.md s.1-5 frozen at one instant:
  * two hoisting ropes: vertical beam chains (n_rope elements each), top node fixed (sheave), all
    nodes held laterally (X, Z) and in rotation: 1-D longitudinal rods (the hoisting-rope model of
    MODEL.md s.3), lumped mass;
  * conveyances: an ObjectRigidBody of mass M_C on each rope's bottom node;
  * balance rope: a beam chain, element lengths h_loop (default 0.2 m) within +-8 m of the loop's
    lowest point s_loop = (l_B - H)/2, growing 0.4 / 0.8 / 1.6 m over 6.4 m each, h_max (2 m) on
    the branches; ends pinned to the conveyances (position; rotations free);
  * statics as exuhoist's (reference/system.py initial_state): the balance rope hung between
    FIXED attachments (0, 0, 0) and (S_c, H, 0), from the elastica BVP shape; its support forces
    are then dead loads on the conveyances, whose ropes stretch statically;
  * modes about that state: balance-rope end displacements tied to the conveyances (dX = dZ = 0,
    dY = dq_C), sheave fixed; RBRSD 'free' (end twist free: a rigid spin mode at 0 Hz) or
    'stuck' (end twist fixed).
Classification of a mode (as in exuhoist, but computed from this model): shares of the potential
energy x^T K x in the left / right hoisting rope (exact: the blocks do not couple), balance-rope
axial strain (sum over elements of EA l_e (t_e . (dr_b - dr_a) / l_e)^2, t_e the static chord),
torsion (GJ l_e (t_e . (dtheta_b - dtheta_a) / l_e)^2, dtheta the nodal rotation increments) and
the rest (bending and the geometric stiffness of the tension: lateral).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

CLASSES = ("hoisting_left", "hoisting_right", "balance_longitudinal", "balance_torsional",
           "balance_lateral")


@dataclass
class Section:
    """Rope section as a beam [SI]: EA, GJ, EI (both axes), rho, J_m (per bending axis)."""
    EA: float
    GJ: float
    EI: float
    rho: float
    J_m: float
    GA_factor: float = 0.4

    def beam_section(self):
        import exudyn as exu
        bs = exu.BeamSection()
        GA = self.GA_factor * self.EA
        bs.stiffnessMatrix = np.diag([self.EA, GA, GA, self.GJ, self.EI, self.EI])
        bs.inertia = np.diag([2.0 * self.J_m, self.J_m, self.J_m])
        bs.massPerLength = self.rho
        return bs


@dataclass
class BeamModes:
    """frequencies (m,) [Hz]; shares (5, m) potential-energy shares in CLASSES order; classes;
    kinetic dict of (m,) shares; shapes (n, m) full mass-normalised vectors (optional)."""
    frequencies: np.ndarray
    shares: np.ndarray
    classes: np.ndarray
    kinetic: dict
    shapes: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    def of_class(self, name):
        return self.frequencies[(self.classes == name) & (self.frequencies > 1e-6)]

    def families(self, name, p_min=0.15, s_min=0.3, gap=None):
        """[(f, summed share)]: modes with a share >= p_min of the class, grouped while
        consecutive ones lie within ``gap`` (relative; default 0.5 for the hoisting ropes, 0.02
        for the balance rope) in frequency and holding at most 1.25 modes' worth of the
        class; groups whose shares add up to >= s_min; f the frequency of the member with the
        largest share (a mode split by an avoided crossing counts once)."""
        if gap is None:   # successive modes of a rope with an end mass are > 2x apart
            gap = 0.5 if name.startswith("hoisting") else 0.02
        share = self.shares[CLASSES.index(name)]
        idx = np.flatnonzero((share >= p_min) & (self.frequencies > 1e-6))
        out, cur = [], []
        for i in list(idx) + [None]:
            if cur and (i is None or self.frequencies[i] > self.frequencies[cur[-1]] * (1 + gap)
                        or share[cur].sum() + share[i] > 1.25):
                S = share[cur].sum()
                if S >= s_min:
                    out.append((float(self.frequencies[cur][np.argmax(share[cur])]), float(S)))
                cur = []
            if i is not None:
                cur.append(int(i))
        return out


class BeamSystem:
    """Chains of Exudyn geometrically exact beams plus the bookkeeping for statics and modes."""

    def __init__(self, g=9.81):
        import exudyn as exu
        self.exu = exu
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()
        self.g = float(g)
        self.chains = {}           # name -> dict(nodes=[...], le=array, section)
        self.node_chain = []       # (chain name, index in chain) per node, in creation order
        self.node_numbers = []
        self.rigid_bodies = {}     # name -> (node index, mass)
        self._assembled = False

    # ---------------------------------------------------------------- building
    def add_chain(self, name, le, ref_start, ref_angle, section, positions=None, angles=None):
        """A chain of len(le) beam elements. Reference (stress-free): straight from ref_start
        along the X-Y direction of angle ref_angle (about Z). Initial configuration: node
        positions (n, 3) and tangent angles (n,) about Z (default: the reference)."""
        from exudyn.itemInterface import Force, MarkerNodePosition, NodeRigidBodyRxyz, \
            ObjectBeamGeometricallyExact
        mbs = self.mbs
        le = np.asarray(le, float)
        s = np.concatenate([[0.0], np.cumsum(le)])
        d = np.array([np.cos(ref_angle), np.sin(ref_angle), 0.0])
        ref = np.asarray(ref_start, float)[None, :] + s[:, None] * d[None, :]
        pos = ref if positions is None else np.asarray(positions, float)
        ang = np.full(s.size, ref_angle) if angles is None else np.asarray(angles, float)
        nodes = []
        bs = section.beam_section()
        for i in range(s.size):
            nodes.append(int(mbs.AddNode(NodeRigidBodyRxyz(
                referenceCoordinates=list(ref[i]) + [0.0, 0.0, float(ref_angle)],
                initialCoordinates=list(pos[i] - ref[i]) + [0.0, 0.0, float(ang[i] - ref_angle)]))))
            self.node_chain.append((name, i))
            self.node_numbers.append(nodes[-1])
        for i in range(le.size):
            mbs.AddObject(ObjectBeamGeometricallyExact(nodeNumbers=[nodes[i], nodes[i + 1]],
                                                       length=float(le[i]), sectionData=bs))
        w = section.rho * self.g * 0.5 * (np.concatenate([[0.0], le]) + np.concatenate([le, [0.0]]))
        for i in range(s.size):
            m = mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[i]))
            mbs.AddLoad(Force(markerNumber=m, loadVector=[0.0, -float(w[i]), 0.0]))
        self.chains[name] = dict(nodes=nodes, le=le, s=s, section=section, ref=ref,
                                 first=len(self.node_numbers) - s.size)
        return nodes

    def add_point_mass(self, name, chain, index, mass):
        """A rigid body of mass ``mass`` (negligible rotary inertia) on a chain node, with its
        weight."""
        from exudyn.itemInterface import Force, MarkerNodePosition, ObjectRigidBody
        node = self.chains[chain]["nodes"][index]
        J = 1e-9 * mass
        self.mbs.AddObject(ObjectRigidBody(nodeNumber=node, mass=float(mass),
                                           inertia=[J, J, J, 0.0, 0.0, 0.0]))
        m = self.mbs.AddMarker(MarkerNodePosition(nodeNumber=node))
        self.mbs.AddLoad(Force(markerNumber=m, loadVector=[0.0, -float(mass) * self.g, 0.0]))
        self.rigid_bodies[name] = (chain, index, float(mass))

    def assemble(self):
        exu = self.exu
        self.mbs.Assemble()
        self.ss = exu.SimulationSettings()
        self.ss.staticSolver.verboseMode = 0
        self.ss.show.statistics = False
        self.ss.show.computationTime = False
        self.ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        self.solver = exu.MainSolverStatic()
        self.solver.InitializeSolver(self.mbs, self.ss)
        self.n = self.solver.GetODE2size()
        self.offset = np.array([self.mbs.GetNodeODE2Index(nd) for nd in self.node_numbers], int)
        self.q = np.array(self.mbs.systemData.GetODE2Coordinates(), float)
        self.extra = np.zeros(self.n)     # dead loads added in the residual (applied, +)
        self._assembled = True

    def index(self, chain, i, c):
        """Global ODE2 index of coordinate c (0-2 position, 3-5 Rxyz angles) of chain node i."""
        ch = self.chains[chain]
        return int(self.offset[ch["first"] + (i % len(ch["nodes"]))] + c)

    def chain_indices(self, chain):
        ch = self.chains[chain]
        return (self.offset[ch["first"]:ch["first"] + len(ch["nodes"])][:, None]
                + np.arange(6)[None, :])

    # ---------------------------------------------------------------- residual, tangent, mass
    def residual(self, q):
        """r(q) = internal - applied forces (Exudyn's -RHS) minus the extra dead loads."""
        exu = self.exu
        self.mbs.systemData.SetODE2Coordinates(np.asarray(q, float), exu.ConfigurationType.Current)
        self.solver.ComputeODE2RHS(self.mbs)
        return -np.array(self.solver.GetSystemResidual(), float)[:self.n] - self.extra

    def tangent(self, q, h_pos=1e-6, h_rot=1e-7):
        """K = dr/dq (CSR) by coloured central differences (module docstring)."""
        q = np.asarray(q, float)
        n = self.n
        h = np.array([h_pos] * 3 + [h_rot] * 3)
        colour = np.array([i for _, i in self.node_chain]) % 3
        nb = self._neighbours()
        rows, cols, vals = [], [], []
        for col in range(3):
            sel = np.flatnonzero(colour == col)
            for c in range(6):
                idx = self.offset[sel] + c
                d = np.zeros(n)
                d[idx] = h[c]
                df = (self.residual(q + d) - self.residual(q - d)) / (2 * h[c])
                for k, node in enumerate(sel):
                    rr = nb[node]
                    v = df[rr]
                    nz = v != 0.0
                    rows.append(rr[nz])
                    cols.append(np.full(nz.sum(), idx[k]))
                    vals.append(v[nz])
        self.residual(q)
        K = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(n, n))
        return 0.5 * (K + K.T)

    def _neighbours(self):
        """Per node: the global rows its coordinates can act on (its own and the chain
        neighbours' coordinates)."""
        out = []
        for k, (name, i) in enumerate(self.node_chain):
            ch = self.chains[name]
            js = [j for j in (i - 1, i, i + 1) if 0 <= j < len(ch["nodes"])]
            out.append(np.concatenate([self.offset[ch["first"] + j] + np.arange(6) for j in js]))
        return out

    def mass(self, q):
        exu = self.exu
        self.mbs.systemData.SetODE2Coordinates(np.asarray(q, float), exu.ConfigurationType.Current)
        self.solver.ComputeMassMatrix(self.mbs)
        return sp.csr_matrix(np.asarray(self.solver.GetSystemMassMatrix())[:self.n, :self.n])

    # ---------------------------------------------------------------- statics
    def newton(self, q, free, tol=1e-8, max_iter=30):
        """Solve r(q)[free] = 0 (other coordinates held), full Newton with the exact tangent
        and backtracking on |r|; tol relative to the largest applied nodal load, with a
        round-off floor of 1e-13 EA (the stiff axial terms)."""
        q = np.array(q, float)
        free = np.asarray(free)
        scale = max(np.abs(self.residual(np.zeros(self.n) + q)).max(), 1.0)
        f_scale = max(self._load_scale(), 1.0)
        floor = 1e-13 * max(ch["section"].EA for ch in self.chains.values())
        for it in range(max_iter):
            r = self.residual(q)[free]
            rn = np.abs(r).max()
            if rn <= max(tol * f_scale, floor):
                return q, it, rn
            K = self.tangent(q)[free][:, free]
            dq = -spla.spsolve(K.tocsc(), r)
            lam = 1.0
            for _ in range(30):
                qt = q.copy()
                qt[free] += lam * dq
                if np.abs(self.residual(qt)[free]).max() < rn or lam < 1e-3:
                    break
                lam *= 0.5
            q = qt
        raise RuntimeError(f"beam statics: no convergence in {max_iter} iterations (residual "
                           f"{rn:.3e} N, scale {scale:.3e})")

    def _load_scale(self):
        le = [ch["le"].max() * ch["section"].rho * self.g for ch in self.chains.values()]
        return max(le + [m * self.g for _, _, m in self.rigid_bodies.values()])

    # ---------------------------------------------------------------- modes
    def reduction(self, fixed, ties=()):
        """T (n x nz) with x = T z: ``fixed`` coordinates zero, each (slave, master) tie
        x_slave = x_master (master free), every other coordinate its own column."""
        fixed = set(int(i) for i in fixed)
        slave = {int(s): int(m) for s, m in ties}
        cols = {}
        for i in range(self.n):
            if i not in fixed and i not in slave:
                cols[i] = len(cols)
        r, c = [], []
        for i, j in cols.items():
            r.append(i)
            c.append(j)
        for s_, m in slave.items():
            if m in cols:
                r.append(s_)
                c.append(cols[m])
        return sp.csr_matrix((np.ones(len(r)), (r, c)), shape=(self.n, len(cols)))

    def eigen(self, K, M, T, f_max, n_min=20, slice_size=120, windows=()):
        """All modes up to f_max [Hz] (overlapping shift-invert slices) plus windows of 40
        modes around the given frequencies [Hz]; returns (lam, X) with X = T Z full vectors."""
        Kr = (T.T @ K @ T).tocsc()
        Mr = (T.T @ M @ T).tocsc()
        Kr, Mr = 0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T)
        nr = Kr.shape[0]

        def window(sigma, k):
            lu = spla.splu((Kr - sigma * Mr).tocsc())
            op = spla.LinearOperator((nr, nr), matvec=lu.solve, dtype=float)
            lam, Z = spla.eigsh(Kr, k=min(k, nr - 2), M=Mr, sigma=sigma, OPinv=op, tol=1e-9,
                                ncv=min(nr, 2 * k + 1))
            return lam, Z

        lam_all, Z_all = [], []

        def add(lam, Z):
            for j in range(lam.size):
                if lam_all:
                    L = np.array(lam_all)
                    close = np.flatnonzero(np.abs(L - lam[j]) <= 1e-6 * max(abs(lam[j]), 1.0))
                    if close.size and np.max(np.abs(Z[:, j] @ (Mr @ np.column_stack(
                            [Z_all[i] for i in close])))) > 0.5:
                        continue
                lam_all.append(lam[j])
                Z_all.append(Z[:, j])

        sigma = -1e-4
        lam, Z = window(sigma, max(n_min, slice_size))
        add(lam, Z)
        top = lam.max()
        lam_max = (2 * np.pi * f_max) ** 2
        while top < lam_max:
            s_new = top + 0.7 * (top - sigma)
            for _ in range(20):
                lam, Z = window(s_new, slice_size)
                if lam.min() <= top * (1 + 1e-9):
                    break
                s_new = 0.5 * (s_new + top)
            add(lam, Z)
            sigma, top = s_new, max(top, lam.max())
        for f in windows:
            lam, Z = window((2 * np.pi * f) ** 2, 40)
            add(lam, Z)
        lam = np.array(lam_all)
        o = np.argsort(lam)
        Z = np.column_stack(Z_all)[:, o]
        return lam[o], T @ Z


# ---------------------------------------------------------------------------------- meshes
def loop_mesh(length, s_loop, h_loop=0.2, h_max=2.0, fine_half=8.0,
              grading=((0.4, 6.4), (0.8, 6.4), (1.6, 6.4))):
    """Element lengths along [0, length]: h_loop within +-fine_half of s_loop, then the
    grading zones (element length, zone length) on both sides, h_max beyond; every zone is cut
    into equal elements no longer than its target (clipped at the rope ends)."""
    edges = [(s_loop - fine_half, s_loop + fine_half, h_loop)]
    a, b = s_loop - fine_half, s_loop + fine_half
    for h, w in grading:
        edges.append((a - w, a, h))
        edges.append((b, b + w, h))
        a, b = a - w, b + w
    edges.append((0.0, a, h_max))
    edges.append((b, length, h_max))
    pts = []
    for lo, hi, h in edges:
        lo, hi = max(lo, 0.0), min(hi, length)
        if hi - lo <= 1e-9:
            continue
        k = max(1, int(np.ceil((hi - lo) / h - 1e-9)))
        pts.append(np.linspace(lo, hi, k + 1))
    s = np.unique(np.round(np.concatenate(pts), 10))
    return np.diff(s)


def u_loop_shape(s, S_c, H):
    """(x, y, theta) of the geometric U through (0, 0) and (S_c, H): left branch down, a half
    circle of diameter S_c, right branch up (tangent angle theta about Z)."""
    s = np.asarray(s, float)
    L = s[-1]
    Rc = 0.5 * S_c
    d = 0.5 * (L - H - np.pi * Rc)
    if d <= 0:
        raise ValueError("rope too short for a U between the attachments")
    x, y, th = np.zeros_like(s), np.zeros_like(s), np.zeros_like(s)
    left, right = s <= d, s >= d + np.pi * Rc
    arc = ~left & ~right
    y[left], th[left] = -s[left], -0.5 * np.pi
    a = (s[arc] - d) / Rc
    x[arc] = Rc - Rc * np.cos(a)
    y[arc] = -d - Rc * np.sin(a)
    th[arc] = a - 0.5 * np.pi
    x[right], y[right], th[right] = S_c, -d + (s[right] - d - np.pi * Rc), 0.5 * np.pi
    return x, y, th


def elastica_u_loop(L, S_c, H, EA, EI, rho, g, s_out):
    """Planar static U-loop from the extensible elastica BVP (elastica.solve_u_loop), sampled at
    s_out: (x, y, theta)."""
    from .elastica import solve_u_loop
    s0 = np.concatenate([[0.0], np.cumsum(loop_mesh(L, 0.5 * (L - H), 0.05, 5.0))])
    x, y, th = u_loop_shape(s0, S_c, H)
    sol = solve_u_loop(L, S_c, H, EA, EI, rho, g, s0, np.vstack([x, y, th]), tol=1e-6)
    Y = sol.sol(np.asarray(s_out, float))
    return Y[0], Y[1], Y[2]


# ---------------------------------------------------------------------------------- models
def rope_with_end_mass(L, section, M, n_el=40, g=9.81, lateral=False, f_max=None, n_modes=6):
    """A vertical rope (beam chain) hanging from a fixed top with an end mass M: returns
    (BeamModes, BeamSystem). lateral=False holds every node laterally and in rotation (a 1-D
    rod); True keeps the beam free in 3-D (pinned top)."""
    bsys = BeamSystem(g)
    le = np.full(n_el, L / n_el)
    bsys.add_chain("rope", le, (0.0, 0.0, 0.0), -0.5 * np.pi, section)
    if M > 0:
        bsys.add_point_mass("mass", "rope", -1, M)
    bsys.assemble()
    idx = bsys.chain_indices("rope")
    fixed = list(idx[0, :3]) + [idx[0, 4]] if lateral else list(idx[0])
    if not lateral:
        fixed += list(idx[1:, [0, 2, 3, 4, 5]].ravel())
    free = np.setdiff1d(np.arange(bsys.n), fixed)
    q, _, _ = bsys.newton(bsys.q, free)
    bsys.q = q
    K, Mm = bsys.tangent(q), bsys.mass(q)
    if lateral:
        fixed = list(idx[0, :3])
    T = bsys.reduction(fixed)
    lam, X = bsys.eigen(K, Mm, T, f_max if f_max is not None else 1e-9, n_min=n_modes,
                        slice_size=max(n_modes, 20))
    f = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
    kin = np.einsum("im,im->m", X, Mm @ X)
    return BeamModes(f, np.zeros((5, f.size)), np.array(["rope"] * f.size), {"total": kin}), bsys


class BeamHoist:
    """The frozen hoist as a beam model (module docstring).

    BeamHoist(l_left, l_right, H, S_c, l_B, M_left, M_right, rope (Section of the hoisting
    ropes), balance (Section of the balance rope), g=9.81, n_rope=60, h_loop=0.2, h_max=2.0).
    ``solve_static()`` then ``modes(f_max, ends='free'|'stuck', windows=())``.
    """

    def __init__(self, l_left, l_right, H, S_c, l_B, M_left, M_right, rope, balance, g=9.81,
                 n_rope=60, h_loop=0.2, h_max=2.0):
        self.p = dict(l_left=float(l_left), l_right=float(l_right), H=float(H), S_c=float(S_c),
                      l_B=float(l_B), M_left=float(M_left), M_right=float(M_right), g=float(g))
        self.rope, self.balance = rope, balance
        b = BeamSystem(g)
        self.s_loop = 0.5 * (l_B - H)
        le_b = loop_mesh(l_B, self.s_loop, h_loop, h_max)
        s_b = np.concatenate([[0.0], np.cumsum(le_b)])
        x, y, th = elastica_u_loop(l_B, S_c, H, balance.EA, balance.EI, balance.rho, g, s_b)
        th = np.unwrap(th)
        P = np.column_stack([x, y, np.zeros_like(x)])
        # ropes: top at the sheave, straight down to the (unstretched) attachment point
        b.add_chain("left", np.full(n_rope, l_left / n_rope), (0.0, l_left, 0.0), -0.5 * np.pi,
                    rope)
        b.add_chain("right", np.full(n_rope, l_right / n_rope), (S_c, H + l_right, 0.0),
                    -0.5 * np.pi, rope)
        b.add_point_mass("conveyance_left", "left", -1, M_left)
        b.add_point_mass("conveyance_right", "right", -1, M_right)
        b.add_chain("balance", le_b, (0.0, 0.0, 0.0), -0.5 * np.pi, balance, positions=P, angles=th)
        b.assemble()
        self.b = b
        self.le_b = le_b
        self.s_b = s_b

    # ---------------------------------------------------------------- statics
    def solve_static(self, tol=1e-8):
        b = self.b
        iL, iR, iB = (b.chain_indices(c) for c in ("left", "right", "balance"))
        # 1. balance rope between fixed attachments (twist gauge at the left end)
        fixed_b = list(iB[0, :3]) + list(iB[-1, :3]) + [iB[0, 4]]
        free = np.setdiff1d(iB.ravel(), fixed_b)
        q, it1, res1 = b.newton(b.q, free, tol)
        r = b.residual(q)
        gauge_torque = r[iB[0, 4]]
        support = np.array([r[iB[0, 1]], r[iB[-1, 1]]])     # force of the supports on the rope, Y
        # 2. ropes: conveyance loaded by the balance rope (the rope pulls with -support)
        b.extra[:] = 0.0
        b.extra[iL[-1, 1]] = -support[0]
        b.extra[iR[-1, 1]] = -support[1]
        free_r = np.concatenate([iL[1:, 1], iR[1:, 1]])
        q, it2, res2 = b.newton(q, free_r, tol)
        b.q = q
        self.static_info = dict(iterations=(it1, it2), residual=(res1, res2),
                                support=support, gauge_torque=gauge_torque,
                                conveyance_stretch=(q[iL[-1, 1]], q[iR[-1, 1]]))
        self._iL, self._iR, self._iB = iL, iR, iB
        return self.static_info

    def positions(self, chain="balance"):
        idx = self.b.chain_indices(chain)
        return self.b.chains[chain]["ref"] + self.b.q[idx[:, :3]]

    # ---------------------------------------------------------------- modes
    def modes(self, f_max=5.0, ends="free", conveyances="free", windows=(), keep_shapes=False):
        """Modes up to f_max [Hz] (plus windows around given frequencies): BeamModes."""
        b = self.b
        q = b.q
        iL, iR, iB = self._iL, self._iR, self._iB
        K, M = b.tangent(q), b.mass(q)
        fixed = list(iL[0]) + list(iR[0])                           # sheave
        for idx in (iL, iR):
            fixed += list(idx[1:, [0, 2, 3, 4, 5]].ravel())         # 1-D ropes
        fixed += [iB[0, 0], iB[0, 2], iB[-1, 0], iB[-1, 2]]          # conveyances on guides
        ties = [(iB[0, 1], iL[-1, 1]), (iB[-1, 1], iR[-1, 1])]      # ends follow the conveyances
        if ends == "stuck":
            fixed += [iB[0, 4], iB[-1, 4]]                          # twist about the +-Y tangent
        elif ends != "free":
            raise ValueError("ends must be 'free' or 'stuck'")
        if conveyances == "fixed":
            fixed += [iL[-1, 1], iR[-1, 1]]
            ties = []
            fixed += [iB[0, 1], iB[-1, 1]]
        T = b.reduction(fixed, ties)
        lam, X = b.eigen(K, M, T, f_max, windows=windows)
        shares, kin = self._shares(K, M, X, lam)
        cls = np.array([CLASSES[i] for i in np.argmax(shares, axis=0)])
        rigid = np.abs(lam) < 1e-6
        cls[rigid] = "balance_torsional"
        f = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
        return BeamModes(f, shares, cls, kin, X if keep_shapes else None,
                         dict(n=b.n, n_reduced=T.shape[1], n_balance_elements=self.le_b.size))

    def _shares(self, K, M, X, lam):
        b = self.b
        iL, iR, iB = (x.ravel() for x in (self._iL, self._iR, self._iB))
        quad = lambda A, Y: np.einsum("im,im->m", Y, A @ Y)
        E_L = quad(K[iL][:, iL], X[iL])
        E_R = quad(K[iR][:, iR], X[iR])
        E_B = quad(K[iB][:, iB], X[iB])
        idx = self._iB
        P0 = self.positions("balance")
        A0 = b.q[idx[:, 3:]] + np.array([0.0, 0.0, -0.5 * np.pi])   # absolute Rxyz angles
        le = self.le_b
        # linearised element strains (axial, torsion) of Exudyn's SE(3) strain measure, by
        # central differences in the mode amplitude
        dP, dA = X[idx[:, :3]], X[idx[:, 3:]]                       # (nn, 3, m)
        amp = 1e-6 / np.maximum(np.abs(dP).max(axis=(0, 1)), 1e-300)
        amp = np.minimum(amp, 1e-7 / np.maximum(np.abs(dA).max(axis=(0, 1)), 1e-300))
        m = X.shape[1]
        eps, tau = np.zeros((le.size, m)), np.zeros((le.size, m))
        for j in range(m):
            hp, hm = (se3_strains(P0 + sg * amp[j] * dP[:, :, j], A0 + sg * amp[j] * dA[:, :, j],
                                  le) for sg in (1.0, -1.0))
            eps[:, j] = (hp[0] - hm[0]) / (2 * amp[j])
            tau[:, j] = (hp[1] - hm[1]) / (2 * amp[j])
        sec = self.balance
        E_ax = sec.EA * np.einsum("e,em->m", le, eps ** 2)
        E_tor = sec.GJ * np.einsum("e,em->m", le, tau ** 2)
        E_lat = E_B - E_ax - E_tor
        S = np.vstack([E_L, E_R, E_ax, E_tor, E_lat]) / np.maximum(np.abs(lam), 1e-300)
        S[:, np.abs(lam) < 1e-6] = 0.0
        kin = {"hoisting_left": quad(M[iL][:, iL], X[iL]),
               "hoisting_right": quad(M[iR][:, iR], X[iR]),
               "balance": quad(M[iB][:, iB], X[iB])}
        return S, kin


def rot_xyz(a):
    """R = Rx(a0) Ry(a1) Rz(a2) for angles a (..., 3) -> (..., 3, 3) (NodeRigidBodyRxyz)."""
    a = np.asarray(a, float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(c[..., 0]), np.zeros_like(c[..., 0])
    Rx = np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c[..., 0], -s[..., 0]], -1),
                   np.stack([zero, s[..., 0], c[..., 0]], -1)], -2)
    Ry = np.stack([np.stack([c[..., 1], zero, s[..., 1]], -1), np.stack([zero, one, zero], -1),
                   np.stack([-s[..., 1], zero, c[..., 1]], -1)], -2)
    Rz = np.stack([np.stack([c[..., 2], -s[..., 2], zero], -1),
                   np.stack([s[..., 2], c[..., 2], zero], -1), np.stack([zero, zero, one], -1)], -2)
    return Rx @ Ry @ Rz


def _skew(v):
    z = np.zeros_like(v[..., 0])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def se3_strains(P, A, le):
    """Axial strain and torsion (ne,) of each 2-node element from the relative SE(3) motion of
    its node frames (the element's own measure): theta = log(R_a^T R_b), u = V(theta)^-1
    R_a^T (p_b - p_a), eps = u_x / l_e - 1, tau = theta_x / l_e."""
    R = rot_xyz(A)
    Ra, Rb = R[:-1], R[1:]
    Rr = np.swapaxes(Ra, -1, -2) @ Rb
    pr = np.einsum("eji,ej->ei", Ra, P[1:] - P[:-1])
    cth = np.clip(0.5 * (np.trace(Rr, axis1=-2, axis2=-1) - 1.0), -1.0, 1.0)
    th = np.arccos(cth)
    w = 0.5 * np.stack([Rr[:, 2, 1] - Rr[:, 1, 2], Rr[:, 0, 2] - Rr[:, 2, 0],
                        Rr[:, 1, 0] - Rr[:, 0, 1]], -1)
    small = th < 1e-4
    f = np.where(small, 1.0 + th ** 2 / 6.0, th / np.where(small, 1.0, np.sin(th)))
    theta = f[:, None] * w                                        # rotation vectors
    W = _skew(theta)
    th2 = np.maximum(th ** 2, 1e-300)
    g = np.where(small, 1.0 / 12.0 + th ** 2 / 720.0,
                 (1.0 - th * np.sin(th) / np.where(small, 1.0, 2.0 * (1.0 - np.cos(th)))) / th2)
    Vinv = np.eye(3) - 0.5 * W + g[:, None, None] * (W @ W)
    u = np.einsum("eij,ej->ei", Vinv, pr)
    return u[:, 0] / le - 1.0, theta[:, 0] / le
