"""Rope-rope contact of the balance rope with itself (not in the paper, MODEL.md has none):
frictionless penalty contact between the node chords of parts of the rope that lie far apart
along it (the two sides of the loop), so that a big swing in which the branches meet (the
paper case at about 117 s) is carried on instead of letting the rope pass through itself.

Geometry: the rope as the polyline of its nodes (the chords of the elements: 0.2 m on the
loop, sagitta le^2 kappa / 8 < 1 mm there); for a pair of segments [A0, A1], [B0, B1] the
closest points A = (1-u) A0 + u A1, B = (1-w) B0 + w B1 (segment_distances),
distance d = |A - B|, normal n = (A - B)/d, gap g = d - D (D the rope diameter: centrelines
closer than D overlap). Pairs count when their closest points lie more than ``min_arc`` apart
along the rope (default 1 m: neighbours never touch, a fold of the loop onto itself does; on
the paper trip the loop folds so that points 3-8 m apart along the rope meet).
Force on the rope at A (and -F n at B), Kelvin-Voigt and never pulling, with the overlap
delta = D - d and the smoothing length e (``smoothing``):
    F = max(0, f_e(delta) - c s(delta) g_dot),  g_dot = n . (A_dot - B_dot),
    f_e = k delta^2 / (2 e),  s = delta / e      for delta < e,
    f_e = k (delta - e / 2),  s = 1              for delta >= e,
(e = 0: f_e = k delta, s = 1, the plain penalty law). The smoothed law is C1 in delta at first
touch (f_e and its slope k delta / e start from zero) and its damping force starts from zero
too, so a pair that touches inside a Newton iteration does not switch the stiffness k and
the damping force c g_dot of sides meeting with speed on and off between iterates (an
active-set two-cycle of the plain law); beyond e it is the plain law shifted by k e / 2. The force is distributed to the four
nodes' positions with the chord weights (1-u, u, -(1-w), -w) (the chord point's virtual
work; the slopes get nothing). Jacobian of the applied nodal forces f_i = c_i F n with the
closest-point parameters held (standard for segment contact), k_d = d f_e / d delta:
    d f_i / d x_j = c_i c_j [-(k_d - c g_dot s') n n^T - c s n ((I - n n^T) g_rel / d)^T
                             + (F/d)(I - n n^T)],
    d f_i / d x_dot_j = -c s c_i c_j n n^T
(g_rel = A_dot - B_dot, s' = d s / d delta; the c terms where F > 0). Defaults: D = 40 mm
(the section behind the J_m default), k = 1e6 N/m per contact pair (5 mm overlap under 5 kN),
c = 5e3 N s/m (about twice critical for the 1.3 kg of a 0.2 m loop element: a contact that
does not bounce); e = 0 here, 2 mm in a scenario (``[contact] smoothing``: below the 5 mm
working overlap).
Several ropes (a set of balance ropes side by side, exuhoist/model/rope_set.py): one contact over
the nodes of all ropes, concatenated rope after rope (``starts``: the first node of each rope).
Pairs within one rope follow the rule above; pairs of segments of different ropes count
whatever their arc lengths, with the same force law (the ropes' arc coordinates are kept apart
by more than min_arc, and no segment joins the last node of one rope to the first of the next).
The broad phase (candidate pairs: closer than D + ``margin``) comes from a uniform grid over
the segments' bounding boxes (near_segment_pairs), over the whole rope by default
(``height``: only the segments within that height of the lowest node). It also keeps for each
segment k its exit bound G_k: the smallest gap beyond D to a segment that may touch it but is
not a candidate, searched within ``reach`` (G_k >= margin, and = reach with none nearer). A
pair that is no candidate can touch only after its distance has shrunk by G_k, which needs
u_k + u_max >= G_k (u_k the largest displacement of segment k's nodes since the broad phase,
u_max the largest of all nodes: a distance shrinks by at most the two points' displacements,
and a chord point moves by at most its nodes' largest displacement), so the broad phase is
rebuilt only then: on the paper trip the branches' nodes flow a few cm per step far from
everything else, and their bound is the reach, not the margin."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np


__all__ = ["RopeContact", "ContactParameters", "segment_distances", "segment_pairs",
           "near_segment_pairs", "assemble_blocks"]


def segment_distances(P0, P1, Q0, Q1):
    """Closest distances between the segment pairs [P0_k, P1_k], [Q0_k, Q1_k] (3-D, clamped
    closed form; arrays (..., 3) broadcast against each other) and the parameters (u, w) in
    [0, 1] of the closest points."""
    d1, d2 = P1 - P0, Q1 - Q0
    r = P0 - Q0
    a, e = (d1 * d1).sum(-1), (d2 * d2).sum(-1)
    b, c, f = (d1 * d2).sum(-1), (d1 * r).sum(-1), (d2 * r).sum(-1)
    den = a * e - b * b
    tiny = 1e-14 * np.maximum(a * e, 1e-300)
    u = np.where(den > tiny, np.clip((b * f - c * e) / np.where(den > tiny, den, 1.0), 0, 1), 0.0)
    w = (b * u + f) / np.maximum(e, 1e-300)
    lo, hi = w < 0, w > 1
    w = np.clip(w, 0, 1)
    u = np.where(lo, np.clip(-c / np.maximum(a, 1e-300), 0, 1),
                 np.where(hi, np.clip((b - c) / np.maximum(a, 1e-300), 0, 1), u))
    dv = r + u[..., None] * d1 - w[..., None] * d2
    return np.sqrt((dv * dv).sum(-1)), u, w


@lru_cache(maxsize=8)
def segment_pairs(m):
    """Index arrays (a, b), a < b, of all pairs of m segments (cached per m)."""
    return np.triu_indices(m, k=1)


def near_segment_pairs(P0, P1, reach):
    """Index arrays (a, b), a < b, of the segments [P0_k, P1_k] whose bounding boxes, grown by
    ``reach`` on every side, overlap: every pair closer than 2 reach is among them. A uniform
    grid with the largest grown box as cell (each box then meets at most 2 cells per axis)
    gives the candidates in O(m) instead of all m (m - 1)/2 pairs."""
    P0, P1 = np.asarray(P0, float), np.asarray(P1, float)
    m = P0.shape[0]
    if m < 2:
        return np.zeros(0, int), np.zeros(0, int)
    lo, hi = np.minimum(P0, P1) - reach, np.maximum(P0, P1) + reach
    cell = float(np.max(hi - lo))
    c0 = np.floor(lo / cell).astype(np.int64)
    c1 = np.floor(hi / cell).astype(np.int64)
    cmin = c0.min(0)
    c0, c1 = c0 - cmin, c1 - cmin
    dim = c1.max(0) + 2
    seg, key, cell_of = [], [], []
    for off in np.ndindex(2, 2, 2):
        c = c0 + np.array(off)
        ok = np.all(c <= c1, axis=1)
        seg.append(np.flatnonzero(ok))
        cc = c[ok]
        cell_of.append(cc)
        key.append((cc[:, 0] * dim[1] + cc[:, 1]) * dim[2] + cc[:, 2])
    seg, key, cell_of = np.concatenate(seg), np.concatenate(key), np.concatenate(cell_of)
    order = np.argsort(key, kind="stable")
    seg, key, cell_of = seg[order], key[order], cell_of[order]
    start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    count = np.diff(np.r_[start, key.size])
    end = np.repeat(start + count, count)                       # group end of each entry
    partners = end - np.arange(key.size) - 1                    # later entries in its cell
    first = np.repeat(np.arange(key.size), partners)
    base = np.repeat(np.cumsum(partners) - partners, partners)
    second = first + 1 + (np.arange(first.size) - base)
    a, b = seg[first], seg[second]
    a, b = np.minimum(a, b), np.maximum(a, b)
    # a pair sharing several cells is reported once: in the cell of the larger of its two
    # boxes' lower corners (which both boxes meet when they overlap)
    ref = np.maximum(c0[a], c0[b])
    keep = (a != b) & np.all(cell_of[first] == ref, axis=1)
    a, b = a[keep], b[keep]
    touch = np.all((lo[a] <= hi[b]) & (lo[b] <= hi[a]), axis=1)
    return a[touch], b[touch]


@dataclass(frozen=True)
class ContactParameters:
    """Rope-rope contact parameters (module docstring): diameter D [m], stiffness k [N/m],
    damping c [N s/m], min_arc [m] along the rope, margin [m] of the broad phase, height [m]
    of the searched region above the lowest node (default inf: the whole rope; the broad
    phase is a grid, near_segment_pairs, so its cost does not grow with the square of it),
    smoothing e [m]: the overlap over which the force law is smoothed (default 0: the plain
    penalty law; the scenario's ``[contact] smoothing`` is 2 mm), reach [m]: the search
    distance of the broad phase's exit bound (module docstring; at least the margin)."""
    diameter: float = 0.04
    stiffness: float = 1.0e6
    damping: float = 5.0e3
    min_arc: float = 1.0
    margin: float = 0.5
    height: float = np.inf
    smoothing: float = 0.0
    reach: float = 2.0

    def __post_init__(self):
        for name in ("diameter", "stiffness", "min_arc", "margin", "height"):
            if not getattr(self, name) > 0:
                raise ValueError(f"contact {name} must be positive, got {getattr(self, name)!r}")
        if not self.reach >= self.margin:
            raise ValueError(f"contact reach must be at least the margin ({self.margin!r} m), "
                             f"got {self.reach!r}")
        for name in ("damping", "smoothing"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"contact {name} must be >= 0, got {getattr(self, name)!r}")
        if not self.smoothing < self.diameter:
            raise ValueError(f"contact smoothing must be below the diameter "
                             f"({self.diameter!r} m), got {self.smoothing!r}")

    @classmethod
    def of_scenario(cls, contact):
        """The parameters of a scenario's ``[contact]`` section (model/scenario.py Contact).

        Parameters
        ----------
        contact : Contact
            The section (diameter, stiffness, damping, min_arc, smoothing).

        Returns
        -------
        ContactParameters
            Those values, the broad-phase settings at their defaults.
        """
        return cls(diameter=contact.diameter, stiffness=contact.stiffness,
                   damping=contact.damping, min_arc=contact.min_arc,
                   smoothing=contact.smoothing)

    def elastic(self, delta):
        """(f_e, k_d, s, s'): the elastic force k-law of the overlap delta (array), its
        derivative, the damping scale and its derivative (module docstring)."""
        k, e = self.stiffness, self.smoothing
        if e <= 0:
            one = np.ones_like(delta)
            return k * delta, k * one, one, 0.0 * one
        soft = delta < e
        return (k * np.where(soft, delta * delta / (2.0 * e), delta - 0.5 * e),
                k * np.where(soft, delta / e, 1.0), np.where(soft, delta / e, 1.0),
                np.where(soft, 1.0 / e, 0.0))


class RopeContact:
    """Contact of one rope with itself, or of several ropes with themselves and each other
    (module docstring). s (n,) the nodes' arc lengths (set_arc after a remesh); starts: the
    first node of each rope when the n nodes are several ropes one after the other (default:
    one rope). ``forces(R, V)`` gives the applied nodal forces (n, 3) and keeps the active
    contacts for ``jacobian_blocks``; ``clearance`` is the smallest gap (beyond the diameter)
    of the candidate pairs where they were last evaluated (0 touching, inf no pair within the
    broad phase's margin); ``stats`` counts broad phases and the largest overlap."""

    def __init__(self, s, params=None, starts=None):
        self.p = ContactParameters() if params is None else params
        self.starts = None if starts is None else np.asarray(starts, int).ravel()
        self.set_arc(s)
        self.stats = {"broad_phases": 0, "max_overlap": 0.0, "contacts": 0}

    @classmethod
    def of_ropes(cls, arcs, params=None):
        """The contact of several ropes: arcs, a list of each rope's node arc lengths."""
        arcs = [np.asarray(a, float).ravel() for a in arcs]
        starts = np.cumsum([0] + [a.size for a in arcs[:-1]])
        return cls(np.concatenate(arcs), params, starts)

    def set_arc(self, s):
        """Node arc lengths: one rope's, or all ropes' one after the other (``starts``)."""
        s = np.asarray(s, float).ravel()
        n = s.size
        self.rope = np.zeros(n, int)              # rope of each node
        if self.starts is not None and self.starts.size > 1:
            self.rope[self.starts[1:]] = 1
            self.rope = np.cumsum(self.rope)
            # arc coordinates of different ropes further apart than min_arc (and any length)
            span = float(np.ptp(s)) + 2.0 * self.p.min_arc + 1.0
            s = s + span * self.rope
        self.s = s
        # segments join consecutive nodes of one rope
        self._segment_ok = self.rope[:-1] == self.rope[1:]
        self._R_bp = None
        self._gap = np.inf
        self._bound = np.zeros(max(n - 1, 0))
        self._pairs = (np.zeros(0, int), np.zeros(0, int))
        self.active = None
        self.clearance = np.inf

    # ---------------------------------------------------------------- broad phase
    def _broad(self, R):
        """Candidate pairs, their smallest gap and each segment's exit bound at R."""
        p = self.p
        y0 = R[:, 1].min()
        low = R[:, 1] < y0 + p.height
        seg = np.flatnonzero((low[:-1] | low[1:]) & self._segment_ok)
        a, b = near_segment_pairs(R[seg], R[seg + 1], 0.5 * (p.diameter + p.reach))
        a, b = seg[a], seg[b]
        # may hold points min_arc apart; neighbours (b = a + 1) are closest at their common
        # node, zero arc apart, and never count
        far = (self.s[b + 1] - self.s[a] > p.min_arc) & (b > a + 1)
        a, b = a[far], b[far]
        # segments outside the searched height keep the margin as their bound; segments
        # joining two ropes are none
        bound = np.where(self._segment_ok, p.margin, np.inf)
        bound[seg] = p.reach
        self._gap = np.inf
        if a.size:
            d, _, _ = segment_distances(R[a], R[a + 1], R[b], R[b + 1])
            keep = d < p.diameter + p.margin
            g = d[~keep] - p.diameter
            np.minimum.at(bound, a[~keep], g)
            np.minimum.at(bound, b[~keep], g)
            a, b, d = a[keep], b[keep], d[keep]
            if d.size:
                self._gap = float(d.min() - p.diameter)
        self._pairs = (a, b)
        self._bound = bound
        self.clearance = max(0.0, self._gap)
        self._R_bp = R.copy()
        self.stats["broad_phases"] += 1

    def broad_phase_state(self):
        """The broad phase's cache (candidate pairs, the positions and the gap they were found
        at) and the clearance: with it a restored run makes the same contact decisions as the
        uninterrupted one."""
        return dict(contact_pairs=np.stack([np.asarray(self._pairs[0], int),
                                            np.asarray(self._pairs[1], int)]),
                    contact_positions=(np.zeros((0, 3)) if self._R_bp is None
                                       else np.asarray(self._R_bp, float).copy()),
                    contact_gap=float(self._gap), contact_clearance=float(self.clearance),
                    contact_bound=np.asarray(self._bound, float).copy())

    def set_broad_phase_state(self, state):
        """Restore a ``broad_phase_state``; without the gap or the exit bounds (older
        checkpoints) the next call runs a fresh broad phase."""
        P = np.asarray(state["contact_positions"], float)
        self._pairs = tuple(np.asarray(state["contact_pairs"], int))
        if "contact_gap" in state and "contact_bound" in state and P.size:
            self._R_bp = P.copy()
            self._gap = float(state["contact_gap"])
            self._bound = np.asarray(state["contact_bound"], float).copy()
        else:
            self._R_bp = None
            self._gap = np.inf
        self.clearance = float(state.get("contact_clearance", np.inf))

    def _moved(self, R):
        """(displacement of each node since the last broad phase, the largest; None before
        the first or when the node count changed)."""
        if self._R_bp is None or self._R_bp.shape != R.shape:
            return None
        u = R - self._R_bp
        u = np.sqrt(np.einsum("ij,ij->i", u, u))
        return u, float(u.max())

    def _must_rebuild(self, moved):
        """True when a pair that is no candidate may have come closer than D (module
        docstring: u_k + u_max >= G_k for a segment k)."""
        if moved is None:
            return True
        u, u_max = moved
        return bool(np.any(np.maximum(u[:-1], u[1:]) + u_max >= self._bound))

    def candidates(self, R, moved=False):
        """Segment pairs (a, b) that may touch before the next broad phase."""
        moved = self._moved(R) if moved is False else moved
        if self._must_rebuild(moved):
            self._broad(R)
        return self._pairs

    def may_touch(self, R, moved=False):
        """False when no pair can touch: no pair outside the candidates can (the exit
        bounds), and the closest candidate pair of the last broad phase was ``gap`` apart
        (beyond the diameter) and no node has moved by gap / 2 since (a distance changes by
        at most the two points' displacements)."""
        moved = self._moved(R) if moved is False else moved
        if self._must_rebuild(moved):
            return True
        return 2.0 * moved[1] >= self._gap

    # ---------------------------------------------------------------- narrow phase and forces
    def forces(self, R, V=None):
        """Applied contact forces (n, 3) on the node positions R (n, 3) moving at V (n, 3)."""
        R = np.asarray(R, float)
        F = np.zeros_like(R)
        self.active = None
        moved = self._moved(R)
        if not self.may_touch(R, moved):
            return F
        a, b = self.candidates(R, moved)
        if a.size == 0:
            return F
        p = self.p
        d, u, w = segment_distances(R[a], R[a + 1], R[b], R[b + 1])
        self.clearance = max(0.0, float(d.min()) - p.diameter)
        on = d < p.diameter
        if not np.any(on):
            return F
        # the closest points must lie more than min_arc apart along the rope (the criterion of
        # analysis.branch_clearance: a fold of the rope onto itself counts, neighbours do not)
        sa = self.s[a] + u * (self.s[a + 1] - self.s[a])
        sb = self.s[b] + w * (self.s[b + 1] - self.s[b])
        on &= sb - sa > p.min_arc
        if not np.any(on):
            return F
        a, b, d, u, w = a[on], b[on], d[on], u[on], w[on]
        A = (1 - u)[:, None] * R[a] + u[:, None] * R[a + 1]
        B = (1 - w)[:, None] * R[b] + w[:, None] * R[b + 1]
        n = (A - B) / np.maximum(d, 1e-12)[:, None]
        Fn, kd, sc, dsc = p.elastic(p.diameter - d)
        damped = np.zeros(d.size, bool)
        rel = np.zeros_like(n)
        gd = np.zeros(d.size)
        if V is not None and p.damping > 0:
            V = np.asarray(V, float)
            Ad = (1 - u)[:, None] * V[a] + u[:, None] * V[a + 1]
            Bd = (1 - w)[:, None] * V[b] + w[:, None] * V[b + 1]
            rel = Ad - Bd
            gd = np.einsum("ki,ki->k", n, rel)
            Fd = Fn - p.damping * sc * gd
            damped = Fd > 0
            Fn = np.maximum(Fd, 0.0)
        nodes = np.stack([a, a + 1, b, b + 1], 1)                       # (m, 4)
        coef = np.stack([1 - u, u, -(1 - w), -w], 1)                     # (m, 4)
        f = coef[..., None] * (Fn[:, None] * n)[:, None, :]             # (m, 4, 3)
        np.add.at(F, nodes.ravel(), f.reshape(-1, 3))
        # kd: dF / d delta; cs: -dF / d g_dot (where damped)
        self.active = dict(nodes=nodes, coef=coef, n=n, d=d, F=Fn, damped=damped, rel=rel,
                           kd=np.where(damped, kd - p.damping * gd * dsc, kd),
                           cs=p.damping * sc)
        self.clearance = 0.0
        self.stats["contacts"] = int(d.size)
        self.stats["max_overlap"] = max(self.stats["max_overlap"], float(p.diameter - d.min()))
        return F

    def state(self, R, V=None):
        """(number of touching pairs, largest overlap D - d [m], total normal force [N]) at
        R, V (a diagnostic: evaluates ``forces``)."""
        self.forces(R, V)
        act = self.active
        if act is None:
            return 0, 0.0, 0.0
        return int(act["d"].size), float(self.p.diameter - act["d"].min()), float(act["F"].sum())

    def touching_rope_pairs(self):
        """Rope pairs (i, j), i < j, of different ropes touching in the last ``forces`` call (a
        sorted list, each pair once)."""
        act = self.active
        if act is None:
            return []
        ra, rb = self.rope[act["nodes"][:, 0]], self.rope[act["nodes"][:, 2]]
        cross = ra != rb
        pairs = {(int(min(i, j)), int(max(i, j))) for i, j in zip(ra[cross], rb[cross])}
        return sorted(pairs)

    def jacobian_blocks(self):
        """(nodes (m, 4), Kx (m, 4, 4, 3, 3), Kv (m, 4, 4, 3, 3)): derivatives of the applied
        nodal forces of the last ``forces`` call w.r.t. the node positions and velocities
        (module docstring); None without active contacts."""
        act = self.active
        if act is None:
            return None
        n, d, Fn = act["n"], act["d"], act["F"]
        nn = n[:, :, None] * n[:, None, :]
        I = np.eye(3)
        live = (Fn > 0)[:, None, None]
        di = 1.0 / np.maximum(d, 1e-12)
        kd, cs = act["kd"][:, None, None], act["cs"][:, None, None]
        G = -kd * nn + (Fn * di)[:, None, None] * (I - nn)
        # damping force -c s n.g_dot also turns with n: d(n.rel)/dDelta = (I - n n^T) rel / d
        tr = np.einsum("kij,kj->ki", I - nn, act["rel"]) * di[:, None]
        damped = act["damped"][:, None, None]
        G = G - np.where(damped, cs * n[:, :, None] * tr[:, None, :], 0.0)
        G = np.where(live, G, 0.0)
        H = np.where(damped, -cs * nn, 0.0)
        cc = act["coef"][:, :, None] * act["coef"][:, None, :]           # (m, 4, 4)
        return (act["nodes"], cc[..., None, None] * G[:, None, None],
                cc[..., None, None] * H[:, None, None])


def assemble_blocks(nodes, blocks, stride, size):
    """CSR (size, size) of node blocks (m, 4, 4, 3, 3) at nodes (m, 4), the position of node i at
    rows stride * i + (0, 1, 2) (6 for Exudyn's cable nodes, 8 in the exuhoist order)."""
    import scipy.sparse as sp
    m = nodes.shape[0]
    ri = stride * nodes[:, :, None, None, None] + np.arange(3)[None, None, None, :, None]
    ci = stride * nodes[:, None, :, None, None] + np.arange(3)[None, None, None, None, :]
    ri = np.broadcast_to(ri, (m, 4, 4, 3, 3)).ravel()
    ci = np.broadcast_to(ci, (m, 4, 4, 3, 3)).ravel()
    return sp.csr_matrix((np.asarray(blocks).ravel(), (ri, ci)), shape=(size, size))
