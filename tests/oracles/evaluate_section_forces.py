"""Evaluation behind docs/section_forces.md: strain-based vs recovered section forces of the
project's static U-loop (both backends) against the heavy-elastica oracle.

    PYTHONPATH=. python tests/oracles/evaluate_section_forces.py [--bends 0.2 0.1 0.05] [--H 0 2]

Prints one block per (backend, H, bend element length): the strain-based nodal N (what the
static solutions stored before the recovery: Q_a eps + Q_bc tau, mean of the element ends) and
Gauss-point N, the recovered nodal and in-element N,
shear, moment and curvature, each against the oracle; then the twisting moment for mu = 0.1.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))       # tests/

import exuhoist                                                        # noqa: E402
from exuhoist.model import kinematics as kin                           # noqa: E402
from exuhoist.model.mesh import balance_rope_mesh                      # noqa: E402
from exuhoist.results.sections import state_section_forces             # noqa: E402
from oracles.heavy_elastica import solve_heavy_elastica                # noqa: E402
from results.test_sections import EA_FREE, P, G, Q_BC, u_loop_scenario  # noqa: E402


def strain_forces_at_gauss_points(X, le, axial, n_gauss=5):
    """(s (ne, ng), N = Q_a eps + Q_bc tau) at the Gauss points, the current definition."""
    xi = kin.gauss_legendre(n_gauss)[0]
    st = kin.strains(np.concatenate([X[:-1], X[1:]], 1), le, xi, axial, order=0)
    N = P["Q_a"] * st.eps + Q_BC * st.tau
    if axial == "green":
        N = N * np.linalg.norm(st.r1, axis=-1)
    s = np.concatenate([[0.0], np.cumsum(le)])
    return s[:-1, None] + xi[None, :] * le[:, None], N


def strain_forces_at_nodes(X, le, axial):
    """(N, M_t) (n,) read from the strain at the element ends, the mean at inner nodes."""
    qe = np.concatenate([X[:-1], X[1:]], 1)
    st = kin.strains(qe, le, np.array([0.0, 1.0]), axial, order=0)
    N = P["Q_a"] * st.eps + Q_BC * st.tau
    if axial == "green":
        N = N * np.linalg.norm(st.r1, axis=-1)
    Mt = Q_BC * st.eps + P["Q_d"] * st.tau

    def nodes(v):
        out = np.empty(le.size + 1)
        out[0], out[-1] = v[0, 0], v[-1, 1]
        out[1:-1] = 0.5 * (v[:-1, 1] + v[1:, 0])
        return out
    return nodes(N), nodes(Mt)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--bends", type=float, nargs="+", default=[0.2, 0.1, 0.05])
    ap.add_argument("--H", type=float, nargs="+", default=[0.0, 2.0])
    ap.add_argument("--backends", nargs="+", default=["numpy", "exudyn"])
    a = ap.parse_args(argv)
    for H in a.H:
        sc0 = u_loop_scenario(H=H)
        oracle = solve_heavy_elastica(sc0.balance_rope.length, (sc0.geometry.S_c, H), EA_FREE,
                                      P["EI"], P["rho"], G, tol=1e-9)
        Sb, b = oracle.bottom()
        print(f"\n=== U-loop L = {sc0.balance_rope.length} m, S_c = {sc0.geometry.S_c} m, H = {H} m; "
              f"oracle: bottom s = {Sb:.3f} m, N = {b['N'][0]:.4f} N, V = {b['V'][0]:.4f} N, "
              f"M = {b['M'][0]:.3f} N m, kappa = {b['kappa'][0]:.4f} 1/m; "
              f"N at the pins {oracle.at(np.array([0.0]))['N'][0]:.3f}, "
              f"{oracle.at(np.array([sc0.balance_rope.length]))['N'][0]:.3f} N")
        for backend in a.backends:
            for bend in a.bends:
                sc = u_loop_scenario(H=H, bend=bend)
                t0 = time.perf_counter()
                try:
                    sol = exuhoist.solve_static(sc, backend=backend)
                except Exception as exc:              # report and go on
                    print(f"-- {backend:6s} bend {bend} m: static solve failed: {exc}")
                    continue
                wall = time.perf_counter() - t0
                br = sol.balance_rope
                axial = sol.info.get("axial_strain", "green")
                le = balance_rope_mesh(sc).element_lengths
                t1 = time.perf_counter()
                sf = state_section_forces(br, sc, backend, axial=axial, xi=np.linspace(0, 1, 9))
                t_rec = time.perf_counter() - t1
                d = oracle.at(sf.s)
                Nmax = d["N"].max()
                ib = int(np.argmin(np.abs(sf.s - Sb)))
                sg, Ng = strain_forces_at_gauss_points(br.q.reshape(-1, 8), le, axial)
                Ns, Mts = strain_forces_at_nodes(br.q.reshape(-1, 8), le, axial)
                eb = int(np.argmin(np.abs(sg.mean(1) - Sb)))
                dg = oracle.at(sg.ravel())["N"].reshape(sg.shape)
                p = sf.points
                dp = oracle.at(p.s.ravel())
                nrm = np.stack([-sf.t[:, 1], sf.t[:, 0], np.zeros(sf.s.size)], 1)
                V = np.einsum("ij,ij->i", sf.F, nrm)
                print(f"-- {backend:6s} bend {bend} m ({le.size} elements; static {wall:.1f} s, "
                      f"recovery {1e3 * t_rec:.1f} ms)")
                print(f"   strain nodal N : bottom {Ns[ib]:9.2f}  min {Ns.min():9.2f}"
                      f"  max|err| {np.abs(Ns - d['N']).max():8.2f} N"
                      f" ({np.abs(Ns - d['N']).max() / Nmax:.2e} of max N {Nmax:.1f})")
                print(f"   strain Gauss N : bottom element {Ng[eb].min():8.2f} .. {Ng[eb].max():8.2f}"
                      f"  max|err| {np.abs(Ng - dg).max():8.2f} N")
                print(f"   recovered N    : bottom {sf.N[ib]:9.4f} (oracle {d['N'][ib]:.4f})"
                      f"  min {sf.N.min():8.4f}  max|err| nodes {np.abs(sf.N - d['N']).max():.4f} N"
                      f" ({np.abs(sf.N - d['N']).max() / Nmax:.1e} of max N), inside "
                      f"{np.abs(p.N.ravel() - dp['N']).max():.4f} N;  mismatch {sf.mismatch.max():.1e} N")
                print(f"   recovered V, M : max|dV| {np.abs(V - d['V']).max():.4f} N,"
                      f"  max|dM| nodes {np.abs(sf.M[:, 2] - d['M']).max():.4f} N m, inside "
                      f"{np.abs(p.M[..., 2].ravel() - dp['M']).max():.4f} N m"
                      f" (max M {np.abs(d['M']).max():.2f});  kappa bottom {sf.kappa[ib]:.4f}"
                      f" (oracle {d['kappa'][ib]:.4f});  max|T| {np.abs(sf.T).max():.1e} N m"
                      f" (strain M_t: {np.abs(Mts).max():.3f}); |stored - recovered| "
                      f"{np.abs(br.axial_force - sf.N).max():.1e} N")
    for backend in a.backends:
        sc = u_loop_scenario(mu=0.1)
        sol = exuhoist.solve_static(sc, backend=backend)
        sf = state_section_forces(sol.balance_rope, sc, backend, axial=sol.info.get("axial_strain"))
        tm = strain_forces_at_nodes(sol.balance_rope.q.reshape(-1, 8),
                                    np.diff(sol.balance_rope.s),
                                    sol.info.get("axial_strain", "green"))[1]
        print(f"\nmu = 0.1 {backend}: RBRSDs {sol.info['rbrsd_left']}, end torque "
              f"{sol.info['end_torque_right']:.6f} N m; recovered T {sf.T.min():.6f} .. "
              f"{sf.T.max():.6f} N m; strain M_t {tm.min():.3f} .. {tm.max():.3f} N m")


if __name__ == "__main__":
    main()
