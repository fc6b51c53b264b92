"""Multi-segment non-equal-length division of the balance rope (paper Table 2, MODEL.md s.4).

Nine parts along the rope from the left attachment; part V is the fine part on the loop. The
loop's lowest point of the static U-loop lies at s_loop = (l_B - H) / 2 from the left end (the
half circle of the U adds the same length on both sides of its lowest point), which for the
paper's case is the middle of part V (33.6 m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["BalanceRopeMesh", "balance_rope_mesh", "loop_position_estimate", "part_element_counts",
           "PART_NAMES"]

PART_NAMES = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX")
COORDS_PER_NODE = 8


@dataclass(frozen=True)
class BalanceRopeMesh:
    """Element lengths and node material coordinates of the balance rope."""
    element_lengths: np.ndarray  # (n_elements,)
    node_s: np.ndarray           # (n_nodes,), material coordinate from the left attachment
    element_part: np.ndarray     # (n_elements,), part index 0..8
    part_lengths: tuple          # (9,)
    part_elements: tuple         # (9,)

    @property
    def n_elements(self) -> int:
        return len(self.element_lengths)

    @property
    def n_nodes(self) -> int:
        return len(self.node_s)

    @property
    def n_coordinates(self) -> int:
        return COORDS_PER_NODE * self.n_nodes

    @property
    def length(self) -> float:
        return float(self.node_s[-1])

    def table(self) -> str:
        """Table 2 style summary."""
        rows = [f"{'part':>5} {'length m':>10} {'elements':>9} {'element m':>10} {'DOFs':>7}"]
        for name, L, n in zip(PART_NAMES, self.part_lengths, self.part_elements):
            rows.append(f"{name:>5} {L:10.4g} {n:9d} {L / n:10.4g} {COORDS_PER_NODE * n:7d}")
        rows.append(f"{'total':>5} {sum(self.part_lengths):10.5g} {self.n_elements:9d} {'':>10} "
                    f"{self.n_coordinates:7d}  ({self.n_nodes} nodes)")
        return "\n".join(rows)


def loop_position_estimate(scenario) -> float:
    """Material coordinate of the U-loop's lowest point at t = 0: (l_B - H) / 2."""
    return 0.5 * (scenario.balance_rope.length - scenario.geometry.H)


def _part_lengths(scenario) -> list[float]:
    m = scenario.mesh
    L = list(m.part_lengths)
    if m.mode == "auto":
        s_loop = loop_position_estimate(scenario)
        L[0] = s_loop - 0.5 * L[4] - sum(L[1:4])
        L[8] = scenario.balance_rope.length - L[0] - sum(L[1:8])
    return L


def part_element_counts(scenario) -> list[int]:
    """Elements per part, ceil(length / target), without building the mesh (scenario checks,
    memory estimates)."""
    return [max(1, math.ceil(length / t - 1e-9))
            for length, t in zip(_part_lengths(scenario), scenario.mesh.element_lengths)]


def balance_rope_mesh(scenario) -> BalanceRopeMesh:
    """The balance-rope mesh of a scenario: each part gets ceil(length / target) equal elements.

    Paper case: 421 elements, 422 nodes, 3376 coordinates (Table 2).
    """
    L = _part_lengths(scenario)
    n = part_element_counts(scenario)
    le = np.concatenate([np.full(k, length / k) for length, k in zip(L, n)])
    part = np.repeat(np.arange(9), n)
    # node coordinates from cumulative part lengths (no drift from summing 421 floats)
    starts = np.concatenate([[0.0], np.cumsum(L)])
    s = np.concatenate([starts[i] + np.arange(k) * (L[i] / k) for i, k in enumerate(n)]
                       + [[starts[-1]]])
    return BalanceRopeMesh(element_lengths=le, node_s=s, element_part=part,
                           part_lengths=tuple(float(x) for x in L), part_elements=tuple(n))


# -- the loop-following mesh ------------------------------------------------------------------
def shifted_mesh(mesh: BalanceRopeMesh, k: int) -> BalanceRopeMesh:
    """The same part pattern moved k coarse elements along the rope (k > 0: towards the right).

    Part I gains k elements and part IX loses k (their element lengths must be equal), so the
    element count stays constant and, on the paper's mesh (all on a 3.2 m lattice), every new
    node is a node of the old mesh or of a refinement of an old element: refinement maps the
    state exactly, coarsening keeps the nodal values.
    """
    L, n = list(mesh.part_lengths), list(mesh.part_elements)
    le_first, le_last = L[0] / n[0], L[8] / n[8]
    if not np.isclose(le_first, le_last, rtol=1e-9):
        raise ValueError(f"loop following needs equal element lengths in parts I and IX "
                         f"(have {le_first:g} m and {le_last:g} m)")
    if not (-n[0] < k < n[8]):
        raise ValueError(f"cannot move the fine part by {k} elements: parts I and IX have "
                         f"{n[0]} and {n[8]} elements")
    n[0] += k
    n[8] -= k
    L[0] = n[0] * le_first
    L[8] = mesh.length - sum(L[:8])
    le = np.concatenate([np.full(c, length / c) for length, c in zip(L, n)])
    starts = np.concatenate([[0.0], np.cumsum(L)])
    s = np.concatenate([starts[i] + np.arange(c) * (L[i] / c) for i, c in enumerate(n)]
                       + [[mesh.length]])
    return BalanceRopeMesh(element_lengths=le, node_s=s, element_part=np.repeat(np.arange(9), n),
                           part_lengths=tuple(L), part_elements=tuple(n))


def fine_part_centre(mesh: BalanceRopeMesh) -> float:
    """Material coordinate of the middle of part V."""
    return float(sum(mesh.part_lengths[:4]) + 0.5 * mesh.part_lengths[4])


def loop_following_shift(mesh: BalanceRopeMesh, s_loop: float) -> int:
    """Whole coarse elements by which to move the pattern so part V is centred on ``s_loop``."""
    le_first = mesh.part_lengths[0] / mesh.part_elements[0]
    return int(np.round((s_loop - fine_part_centre(mesh)) / le_first))


def remap(old: BalanceRopeMesh, Q, new: BalanceRopeMesh):
    """Nodal coordinates on ``new`` from those on ``old`` (both (n, 8) per node, or (..., n, 8)).

    Evaluates the old cubic Hermite field of (r, phi) and its slope (r', phi') at the new nodes
    (MODEL.md s.4 interpolation). Linear in Q, so it maps velocities the same way. Exact where
    the new mesh refines the old one.
    """
    Q = np.asarray(Q, float)
    s = new.node_s
    e = np.clip(np.searchsorted(old.node_s, s, side="right") - 1, 0, old.n_elements - 1)
    le = old.element_lengths[e]
    xi = np.clip((s - old.node_s[e]) / le, 0.0, 1.0)
    xi[xi < 1e-9] = 0.0          # nodes common to both meshes are copied exactly
    xi[xi > 1 - 1e-9] = 1.0
    x2, x3 = xi * xi, xi ** 3
    N = np.stack([1 - 3 * x2 + 2 * x3, le * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, le * (x3 - x2)], -1)
    dN = np.stack([6 * (x2 - xi) / le, 1 - 4 * xi + 3 * x2, 6 * (xi - x2) / le, 3 * x2 - 2 * xi], -1)
    a, b = Q[..., e, :], Q[..., e + 1, :]
    val = (N[:, 0, None] * a[..., :4] + N[:, 1, None] * a[..., 4:] + N[:, 2, None] * b[..., :4]
           + N[:, 3, None] * b[..., 4:])
    der = (dN[:, 0, None] * a[..., :4] + dN[:, 1, None] * a[..., 4:] + dN[:, 2, None] * b[..., :4]
           + dN[:, 3, None] * b[..., 4:])
    return np.concatenate([val, der], axis=-1)


def loop_following_available(mesh: BalanceRopeMesh) -> bool:
    """True when the part pattern can be shifted (parts I and IX with equal element length)."""
    L, n = mesh.part_lengths, mesh.part_elements
    return bool(np.isclose(L[0] / n[0], L[8] / n[8], rtol=1e-9))


def loop_coordinate(length, y_left, y_right) -> float:
    """Material coordinate of the U-loop's lowest point from the CURRENT attachment heights:
    s_loop = (l_B - (y_R - y_L)) / 2 (loop_position_estimate with the current height difference).
    Chosen over the lowest node's s because the bottom of the U is a flat arc (radius S_c/2):
    its argmin jumps by metres under small vertical oscillations and swing, while the estimate
    is smooth in t and independent of the mesh."""
    return 0.5 * (float(length) - (float(y_right) - float(y_left)))


def shift_and_remap(mesh: BalanceRopeMesh, fields, k: int):
    """(new mesh, fields on it): the pattern moved by k coarse elements one element at a time
    (shifted_mesh), the nodal fields ((..., n, 8), e.g. stacked q and v) remapped at each step
    (remap: each one-element step is exact where it refines the previous mesh)."""
    m = mesh
    for _ in range(abs(int(k))):
        nxt = shifted_mesh(m, int(np.sign(k)))
        fields = remap(m, fields, nxt)
        m = nxt
    return m, fields


def shift_plan(mesh: BalanceRopeMesh, s_loop: float) -> int:
    """k (whole coarse elements) to centre part V on s_loop, clamped to what parts I / IX allow."""
    k = loop_following_shift(mesh, s_loop)
    n0, n8 = mesh.part_elements[0], mesh.part_elements[8]
    return int(np.clip(k, -(n0 - 1), n8 - 1))
