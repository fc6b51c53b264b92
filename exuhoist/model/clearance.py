"""Clearance between the balance ropes of a set (scenario ``balance_rope.count`` > 1).

The geometry is that of the rope-rope contact (exuhoist/model/contact.py): each rope is the polyline
of its nodes, and two ropes touch where their centrelines come closer than the rope diameter D
(contact.diameter). For every pair of ropes (i, j), i < j, and every output:
  * the distance d_ij: the smallest distance between the two polylines (closest points of
    their segments, contact.segment_distances);
  * its height above the loop bottom: the height of the midpoint of the two closest points
    above the lowest node of the two ropes at that time;
and from these over the run: for neighbouring ropes (j = i + 1, attachment points one
``spacing`` apart) the smallest distance and when, the first contact time (the first output
with d_ij < D for any pair) with its height and pair, and the number of touching pairs per
output (pairs with d_ij < D).

Twining: the Gauss linking integral of the two centre lines over the loop region (the parts of
both ropes within ``LOOP_HEIGHT`` of their lowest node),
    Lk = 1/(4 pi) sum_ij Omega_ij,
Omega_ij the signed solid angle of segment pair (i, j) (the exact segment-pair form of the
Gauss integral, Klenin and Langowski, Biopolymers 54 (2000) 307, method 1a). For two closed
curves Lk is their integer linking number; for the open loop parts it is a real number that
is about 0 while the ropes hang side by side and grows by about 1 for each full turn of one
around the other. It was chosen over a signed crossing count because it needs no projection
direction (the loop swings in every direction, and a projection along the vertical maps the
branches onto points) and changes continuously with the motion.

The smallest distance is found without forming all segment pairs: the nearest node pair (a
k-d tree) bounds it from above by u, and every segment pair closer than u has its bounding
boxes, grown by u / 2, overlapping (contact.near_segment_pairs: a uniform grid, linear in the
number of segments).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contact import near_segment_pairs, segment_distances

__all__ = ["polyline_distance", "rope_pairs", "set_clearance", "RopeSetClearance",
           "clearance_history", "clearance_summary", "linking_integral", "loop_part",
           "set_linking", "clearance_info", "LOOP_HEIGHT"]

#: height above the lowest node of the region where the ropes' twining is measured [m]
#: (about the fine part V of the paper mesh, which follows the loop: 16 m of rope)
LOOP_HEIGHT = 5.0


def polyline_distance(PA, PB):
    """(d, A, B): the smallest distance between the polylines PA (na, 3) and PB (nb, 3) and
    the closest points A on PA and B on PB (module docstring)."""
    from scipy.spatial import cKDTree
    PA, PB = np.asarray(PA, float), np.asarray(PB, float)
    dn, _ = cKDTree(PB).query(PA)
    u = float(dn.min())
    ma = PA.shape[0] - 1
    P0 = np.concatenate([PA[:-1], PB[:-1]])
    P1 = np.concatenate([PA[1:], PB[1:]])
    reach = 0.5 * u * (1.0 + 1e-9) + 1e-12 * (1.0 + float(np.abs(P0).max()))
    a, b = near_segment_pairs(P0, P1, reach)
    cross = (a < ma) & (b >= ma)
    a, b = a[cross], b[cross] - ma
    d, s, w = segment_distances(PA[a], PA[a + 1], PB[b], PB[b + 1])
    k = int(np.argmin(d))
    A = (1 - s[k]) * PA[a[k]] + s[k] * PA[a[k] + 1]
    B = (1 - w[k]) * PB[b[k]] + w[k] * PB[b[k] + 1]
    return float(d[k]), A, B


def linking_integral(PA, PB):
    """Gauss linking integral of the polylines PA (na, 3) and PB (nb, 3) (module docstring):
    1/(4 pi) times the sum over all segment pairs of the signed solid angle (Klenin and
    Langowski 2000), vectorised over the pairs. Closed curves (first point repeated at the
    end): their linking number."""
    PA, PB = np.asarray(PA, float), np.asarray(PB, float)
    i, j = np.meshgrid(np.arange(PA.shape[0] - 1), np.arange(PB.shape[0] - 1), indexing="ij")
    p1, p2, p3, p4 = PA[i.ravel()], PA[i.ravel() + 1], PB[j.ravel()], PB[j.ravel() + 1]
    r13, r14, r23, r24 = p3 - p1, p4 - p1, p3 - p2, p4 - p2

    def unit(v):
        n = np.linalg.norm(v, axis=-1, keepdims=True)
        return np.where(n > 0, v / np.where(n > 0, n, 1.0), 0.0)

    n1, n2 = unit(np.cross(r13, r14)), unit(np.cross(r14, r24))
    n3, n4 = unit(np.cross(r24, r23)), unit(np.cross(r23, r13))
    a = lambda u, v: np.arcsin(np.clip(np.einsum("ki,ki->k", u, v), -1.0, 1.0))
    omega = a(n1, n2) + a(n2, n3) + a(n3, n4) + a(n4, n1)
    sign = np.sign(np.einsum("ki,ki->k", np.cross(p4 - p3, p2 - p1), r13))
    return float(np.sum(omega * sign) / (4.0 * np.pi))


def loop_part(R, bottom, height=LOOP_HEIGHT):
    """The contiguous part of a rope's node polyline R (n, 3) from its first to its last node
    below bottom + height (the loop region)."""
    idx = np.flatnonzero(R[:, 1] < bottom + height)
    if idx.size < 2:
        return R[:0]
    return R[idx[0]:idx[-1] + 1]


def set_linking(R, height=LOOP_HEIGHT):
    """(m,) linking integral of each pair of rope_pairs(len(R)) over the loop region (the
    parts within ``height`` of the lowest node of the two ropes)."""
    pairs = rope_pairs(len(R))
    out = np.zeros(len(pairs))
    for k, (i, j) in enumerate(pairs):
        bottom = min(float(np.min(R[i][:, 1])), float(np.min(R[j][:, 1])))
        A, B = loop_part(R[i], bottom, height), loop_part(R[j], bottom, height)
        out[k] = linking_integral(A, B) if len(A) > 1 and len(B) > 1 else 0.0
    return out


def rope_pairs(n):
    """(m, 2) all pairs (i, j), i < j, of n ropes."""
    i, j = np.triu_indices(n, k=1)
    return np.stack([i, j], 1)


def set_clearance(R):
    """(d (m,), height (m,)) of one configuration: R a list of the ropes' node positions
    (n_k, 3); for each pair of rope_pairs(len(R)) the smallest distance and the height of its
    closest points' midpoint above the lowest node of the two ropes."""
    pairs = rope_pairs(len(R))
    d, h = np.zeros(len(pairs)), np.zeros(len(pairs))
    for k, (i, j) in enumerate(pairs):
        d[k], A, B = polyline_distance(R[i], R[j])
        bottom = min(float(np.min(R[i][:, 1])), float(np.min(R[j][:, 1])))
        h[k] = 0.5 * (A[1] + B[1]) - bottom
    return d, h


@dataclass
class RopeSetClearance:
    """Clearance of a run's rope set (module docstring): t (nt,), pairs (m, 2), distance and
    height (nt, m) [m], touching (nt,) number of pairs closer than the diameter."""
    t: np.ndarray
    pairs: np.ndarray
    distance: np.ndarray
    height: np.ndarray
    diameter: float
    linking: np.ndarray = None        # (nt, m) linking integral over the loop region

    @property
    def touching(self):
        return np.sum(self.distance < self.diameter, axis=1)

    @property
    def neighbours(self):
        """Column indices of the neighbouring pairs (j = i + 1)."""
        return np.flatnonzero(self.pairs[:, 1] == self.pairs[:, 0] + 1)


def clearance_info(rows):
    """Solution.info entries of a rope set's clearance from per-output rows (distances (m,),
    heights (m,), linking integrals (m,); set_clearance + set_linking): rope_clearance,
    rope_clearance_height (nt, m) [m], rope_linking (nt, m); empty for a single rope (no
    rows)."""
    if not rows:
        return {}
    return dict(rope_clearance=np.array([r[0] for r in rows]),
                rope_clearance_height=np.array([r[1] for r in rows]),
                rope_linking=np.array([r[2] for r in rows]))


def clearance_history(solution):
    """RopeSetClearance of a Solution with several balance ropes (from its stored
    ``info['rope_clearance']`` when the run recorded it, else from the ropes' positions); None
    for a single rope."""
    ropes = solution.balance_ropes
    if len(ropes) < 2:
        return None
    info = solution.info
    pairs = rope_pairs(len(ropes))
    t = np.asarray(solution.t, float)
    if "rope_clearance" in info and np.shape(info["rope_clearance"]) == (t.size, len(pairs)):
        d = np.asarray(info["rope_clearance"], float)
        h = np.asarray(info["rope_clearance_height"], float)
    else:
        rows = [set_clearance([np.asarray(r.r[i], float) for r in ropes]) for i in range(t.size)]
        d = np.array([r[0] for r in rows]).reshape(t.size, len(pairs))
        h = np.array([r[1] for r in rows]).reshape(t.size, len(pairs))
    if "rope_linking" in info and np.shape(info["rope_linking"]) == (t.size, len(pairs)):
        lk = np.asarray(info["rope_linking"], float)
    else:
        lk = np.array([set_linking([np.asarray(r.r[i], float) for r in ropes])
                       for i in range(t.size)]).reshape(t.size, len(pairs))
    return RopeSetClearance(t, pairs, d, h, float(solution.scenario.contact.diameter), lk)


def clearance_summary(solution) -> dict:
    """Summary entries of the rope set's clearance (empty for a single rope):
    ``rope_clearance_min_i_j`` and ``t_rope_clearance_min_i_j`` for each neighbouring pair;
    ``rope_clearance_min`` (the smallest over the neighbouring pairs) and its time;
    ``t_first_rope_contact`` (nan: none), ``y_first_rope_contact`` (height above the loop
    bottom), ``pair_first_rope_contact`` ("i-j"); ``max_touching_rope_pairs``; the largest
    |linking integral| over the loop region (twining), its time and pair
    (``max_abs_rope_linking``, ``t_``, ``pair_``)."""
    cl = clearance_history(solution)
    if cl is None:
        return {}
    out = {}
    for c in cl.neighbours:
        i, j = cl.pairs[c]
        k = int(np.argmin(cl.distance[:, c]))
        out[f"rope_clearance_min_{i}_{j}"] = float(cl.distance[k, c])
        out[f"t_rope_clearance_min_{i}_{j}"] = float(cl.t[k])
    nb = cl.distance[:, cl.neighbours]
    k, c = np.unravel_index(int(np.argmin(nb)), nb.shape)
    out["rope_clearance_min"] = float(nb[k, c])
    out["t_rope_clearance_min"] = float(cl.t[k])
    hit = np.argwhere(cl.distance < cl.diameter)
    if hit.size:
        k, c = hit[0]
        out["t_first_rope_contact"] = float(cl.t[k])
        out["y_first_rope_contact"] = float(cl.height[k, c])
        out["pair_first_rope_contact"] = f"{cl.pairs[c][0]}-{cl.pairs[c][1]}"
    else:
        out.update(t_first_rope_contact=float("nan"), y_first_rope_contact=float("nan"),
                   pair_first_rope_contact="")
    out["max_touching_rope_pairs"] = int(cl.touching.max())
    k, c = np.unravel_index(int(np.argmax(np.abs(cl.linking))), cl.linking.shape)
    out["max_abs_rope_linking"] = float(abs(cl.linking[k, c]))
    out["t_max_abs_rope_linking"] = float(cl.t[k])
    out["pair_max_abs_rope_linking"] = f"{cl.pairs[c][0]}-{cl.pairs[c][1]}"
    return out
