"""The plain ANCF cable (Exudyn's ObjectANCFCable, no torsion) hanging in the balance rope's
static U-loop: the baseline the benchmarks start from (bench_cable.py, bench_balance_rope.py)
and the 'plain ANCF' (mu = 0, planar) comparison of MODEL.md s.8 (Fig. 2).

``solve_static_u_loop`` is the recipe the package's static solve follows (plugin/static.py,
docs/design.md "The static start"); ``cable_state``, ``cable_axial_force`` and
``cable_strain_energy`` read the cable's state with Exudyn's strain measures
(plugin/cable.py module docstring: eps = |r'| - 1, kappa = (r' x r'') / |r'|^2).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import exudyn as exu

from exuhoist.model.mesh import balance_rope_mesh
from exuhoist.model.scenario import Scenario
from exuhoist.plugin.cable import add_cable, cable_state, pin_end, u_loop_curve

__all__ = ["paper_element_lengths", "StaticULoop", "solve_static_u_loop", "cable_state",
           "cable_axial_force", "cable_strain_energy"]


def paper_element_lengths():
    """Element lengths of the paper's balance-rope mesh (Table 2), built from the paper
    parameter set: ``mesh.balance_rope_mesh(Scenario.paper()).element_lengths``."""
    return balance_rope_mesh(Scenario.paper()).element_lengths


def _paper_right_attachment():
    """(S_c, H, 0): the right attachment of the paper geometry relative to the left one."""
    geo = Scenario.paper().geometry
    return (float(geo.S_c), float(geo.H), 0.0)


def cable_axial_force(mbs, items, xi=0.5):
    """Axial force N = EA (|r'| - 1 - eps0) at local coordinate xi*L of every element (array)."""
    out = []
    for o, L in zip(items.objects, items.element_lengths):
        f = mbs.GetObjectOutputBody(o, exu.OutputVariableType.ForceLocal, localPosition=[xi * L, 0, 0])
        out.append(float(np.atleast_1d(f)[0]))
    return np.array(out)


def cable_strain_energy(mbs, items, n_gauss=5):
    """Strain energy 1/2 int EA eps^2 + EI |kappa|^2 dx computed from node coordinates (Python).

    Uses Exudyn's own strain measures (eps = |r'|-1, kappa = r' x r''/|r'|^2); eps relative to
    referenceAxialStrain only (strainIsRelativeToReference ignored).
    """
    P, S = cable_state(mbs, items)
    o0 = items.objects[0]
    EA = mbs.GetObjectParameter(o0, "axialStiffness")
    EI = mbs.GetObjectParameter(o0, "bendingStiffness")
    eps0 = mbs.GetObjectParameter(o0, "referenceAxialStrain")
    xg, wg = np.polynomial.legendre.leggauss(n_gauss)
    xi = 0.5 * (xg + 1)
    w = 0.5 * wg
    L = items.element_lengths[:, None]
    # Hermite first / second derivatives w.r.t. x, per element and Gauss point
    one = np.ones_like(L)
    d1 = [(-6 * xi + 6 * xi**2) / L, (1 - 4 * xi + 3 * xi**2) * one,
          (6 * xi - 6 * xi**2) / L, (-2 * xi + 3 * xi**2) * one]
    d2 = [(12 * xi - 6) / L**2, (6 * xi - 4) / L, (6 - 12 * xi) / L**2, (6 * xi - 2) / L]
    nodal = [P[:-1], S[:-1], P[1:], S[1:]]
    rx = sum(d1[k][:, :, None] * nodal[k][:, None, :] for k in range(4))
    rxx = sum(d2[k][:, :, None] * nodal[k][:, None, :] for k in range(4))
    nr2 = np.einsum("egi,egi->eg", rx, rx)
    eps = np.sqrt(nr2) - 1 - eps0
    kap = np.cross(rx, rxx) / nr2[:, :, None]
    dens = 0.5 * (EA * eps**2 + EI * np.einsum("egi,egi->eg", kap, kap))
    return float(np.sum(dens * w[None, :] * L))


@dataclass
class StaticULoop:
    """The static U-loop of ``solve_static_u_loop``: nodal positions and slopes, the node arc
    lengths, the lowest node and its arc coordinate, whether every stage converged, info."""
    positions: np.ndarray         # (n_nodes, 3)
    slopes: np.ndarray            # (n_nodes, 3)
    arc: np.ndarray               # arc coordinate of the nodes (unstretched)
    lowest_point: np.ndarray      # position of the lowest node
    s_lowest: float               # its arc coordinate from the left end
    converged: bool
    info: dict


def solve_static_u_loop(element_lengths=None, left=(0.0, 0.0, 0.0), right=None,
                        mass_per_length=None, axial_stiffness=None, bending_stiffness=None,
                        g=None, release_steps=(1.0, 0.0), load_steps=10, verbose=0):
    """Static equilibrium of the hanging balance-rope U-loop, ends pinned (slopes free).

    Every argument left None comes from the paper parameter set ``Scenario.paper()``:
    element_lengths its balance-rope mesh (Table 2), right its right attachment (S_c, H, 0),
    mass_per_length, axial_stiffness, bending_stiffness the balance rope's rho, Q_a, EI, g its
    gravity.

    Recipe (a direct SolveStatic from the U-shape with strainIsRelativeToReference = 0 fails,
    with 10 or 1 load steps; this one converges):
      1. reference = a stress-free U-shape (vertical branches + half circle, `u_loop_curve`)
         sampled at the mesh's node arc lengths with unit tangents;
      2. strainIsRelativeToReference = 1 (the U-shape is stress free, so the bend at the bottom
         carries no bending moment), gravity applied in `load_steps` static load steps;
      3. continuation: strainIsRelativeToReference lowered step by step (release_steps, last 0 =
         plain cable); each static solve starts from the previous one;
    Newton: relTol 1e-6, absTol 1e-4, maxIterations 50 (the residual scale is the ~6e4 N
    tension); stabilizerODE2term is not needed.
    """
    paper = Scenario.paper()
    br = paper.balance_rope
    le = paper_element_lengths() if element_lengths is None else np.asarray(element_lengths, float)
    right = _paper_right_attachment() if right is None else right
    mass_per_length = br.rho if mass_per_length is None else mass_per_length
    axial_stiffness = br.Q_a if axial_stiffness is None else axial_stiffness
    bending_stiffness = br.EI if bending_stiffness is None else bending_stiffness
    g = paper.g if g is None else g
    l_rope = float(np.sum(le))
    s_nodes = np.concatenate([[0.0], np.cumsum(le)])
    curve, s_bot, y_bot = u_loop_curve(l_rope, left, right)
    P, S = curve(s_nodes)

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_cable(mbs, le, P, S, mass_per_length, axial_stiffness, bending_stiffness,
                      gravity=(0.0, -g, 0.0), strain_relative_to_reference=release_steps[0])
    pin_end(mbs, items.end_markers[0], P[0])
    pin_end(mbs, items.end_markers[1], P[-1])
    mbs.Assemble()

    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    st = ss.staticSolver
    st.verboseMode = verbose
    st.newton.relativeTolerance = 1e-6
    st.newton.absoluteTolerance = 1e-4
    st.newton.maxIterations = 50
    st.adaptiveStep = True
    st.numberOfLoadSteps = load_steps
    st.loadStepGeometric = False

    info = {"steps": []}
    ok = True
    for k, frac in enumerate(release_steps):
        for o in items.objects:
            mbs.SetObjectParameter(o, "strainIsRelativeToReference", float(frac))
        if k > 0:
            st.numberOfLoadSteps = 1   # gravity already on: loads are applied fully
            st.useLoadFactor = False
        ok_k = mbs.SolveStatic(ss)
        info["steps"].append((frac, bool(ok_k)))
        ok = ok and ok_k
        # continue from the converged state
        mbs.systemData.SetODE2Coordinates(mbs.systemData.GetODE2Coordinates(), exu.ConfigurationType.Initial)
    Pc, Sc = cable_state(mbs, items)
    i_low = int(np.argmin(Pc[:, 1]))
    info["y_bottom_reference"] = y_bot
    info["s_bottom_reference"] = s_bot
    info["axial_force_top_right"] = float(cable_axial_force(mbs, items, 1.0)[-1])
    info["strain_energy"] = cable_strain_energy(mbs, items)
    return StaticULoop(Pc, Sc, s_nodes, Pc[i_low].copy(), float(s_nodes[i_low]), bool(ok), info)
