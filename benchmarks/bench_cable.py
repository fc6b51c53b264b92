"""Speed of the plain 421-element balance-rope cable in Exudyn, alone and with a vectorised
Python ObjectGenericODE2 (torsion coordinates + tension-torsion coupling) with an analytic
sparse jacobian.  Prints wall seconds per simulated second, measured in this run.

    python benchmarks/bench_cable.py [--t-end 5] [--h 0.01]

Setup: the paper's Table 2 mesh hanging in its static U-loop (plain_cable.solve_static_u_loop),
ends pinned, a lateral (Z) force 50 N sin(2 pi 0.4 t) at the lowest node to keep Newton busy;
generalized alpha, rho_inf = 0.8, modified Newton, EigenSparse.
The dummy torsion object: one NodeGenericODE2 with (phi, phi') for all 422 nodes, and ONE
ObjectGenericODE2 over [422 cable nodes, torsion node] (3376 coordinates = the paper's count);
energy per length 1/2 Q_d tau^2 + Q_bc eps tau with eps = (r'.r'-1)/2 minus its value in the
initial (static) state, so that the start is an equilibrium, tau = phi' (the
theta3' sin theta2 term left out: cost stand-in, not physics); exact gradient and Hessian,
Gauss 5 points, jacobian returned as sparse triplets (MatrixContainer).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist.plugin.cable import add_cable, attach_cable_end, dynamic_settings, pin_end
from plain_cable import paper_element_lengths, solve_static_u_loop


def build_plain(static, le, case="trip", rho=6.42, EA=1.097e8, EI=52.12, damping=0.0,
                force=5.0, a_max=0.75):
    """case 'trip': ends follow the trip start (left up, right down, s = a t^2 / 2);
    case 'load': ends pinned, lateral force `force` sin(2 pi 0.4 t) at the lowest node."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items = add_cable(mbs, le, static.positions, static.slopes, rho, EA, EI,
                      axial_damping=damping * EA, bending_damping=damping * EI)
    if case == "trip":
        attach_cable_end(mbs, items, 0, lambda t: [0.0, 0.5 * a_max * t * t, 0.0],
                         lambda t: [0.0, a_max * t, 0.0])
        attach_cable_end(mbs, items, -1, lambda t: [0.0, -0.5 * a_max * t * t, 0.0],
                         lambda t: [0.0, -a_max * t, 0.0])
    else:
        pin_end(mbs, items.end_markers[0], static.positions[0])
        pin_end(mbs, items.end_markers[-1], static.positions[-1])
        i_low = int(np.argmin(static.positions[:, 1]))
        m = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=items.nodes[i_low]))
        mbs.AddLoad(eii.LoadForceVector(markerNumber=m, loadVector=[0, 0, 0],
                                        loadVectorUserFunction=lambda mbs, t, load:
                                        [0.0, 0.0, force * np.sin(2 * np.pi * 0.4 * t)]))
    return SC, mbs, items


class TorsionDummy:
    """Vectorised force / jacobian of the torsion stand-in over the whole cable."""

    def __init__(self, le, ref_cable, Qd=2.751e3, Qbc=2.371e5 + 2.301e5, n_gauss=5):
        self.ne = len(le)
        self.nn = self.ne + 1
        self.nc = 6 * self.nn                     # cable coordinates come first
        self.n = self.nc + 2 * self.nn
        self.ref = np.asarray(ref_cable, float)   # reference coordinates of the cable nodes
        self.Qd, self.Qbc = Qd, Qbc
        xg, wg = np.polynomial.legendre.leggauss(n_gauss)
        xi = 0.5 * (xg + 1.0)
        L = np.asarray(le)[:, None]
        # Hermite d/dx shape functions per element and Gauss point, (ne, ng, 4)
        self.Sx = np.stack([(-6 * xi + 6 * xi**2) / L, 1 - 4 * xi + 3 * xi**2 + 0 * L,
                            (6 * xi - 6 * xi**2) / L, -2 * xi + 3 * xi**2 + 0 * L], axis=2)
        self.w = 0.5 * wg[None, :] * L            # (ne, ng)
        e = np.arange(self.ne)
        # object-local indices of the 12 r-dofs [r_a, r'_a, r_b, r'_b] and 4 phi-dofs per element
        self.ir = np.concatenate([6 * e[:, None] + np.arange(6), 6 * (e[:, None] + 1) + np.arange(6)], axis=1)
        self.ip = np.concatenate([self.nc + 2 * e[:, None] + np.arange(2),
                                  self.nc + 2 * (e[:, None] + 1) + np.arange(2)], axis=1)
        self.idx = np.concatenate([self.ir, self.ip], axis=1)           # (ne, 16)
        self.rows = np.repeat(self.idx, 16, axis=1).ravel()
        self.cols = np.tile(self.idx, (1, 16)).ravel()
        self.eps_ref = 0.0
        self.eps_ref = self._kin(np.zeros(self.n))[2]   # coupling stress free in the initial state
        self.ncalls = {"force": 0, "jac": 0}
        self.tcalls = {"force": 0.0, "jac": 0.0}

    def _kin(self, q):
        q = np.asarray(q)
        x = self.ref + q[:self.nc]
        rk = x[self.ir].reshape(self.ne, 4, 3)                    # r_a, r'_a, r_b, r'_b
        pk = q[self.ip]                                           # phi_a, phi'_a, phi_b, phi'_b
        rx = np.einsum("egk,eki->egi", self.Sx, rk)
        tau = np.einsum("egk,ek->eg", self.Sx, pk)
        eps = 0.5 * (np.einsum("egi,egi->eg", rx, rx) - 1.0) - self.eps_ref
        return rx, tau, eps

    def force(self, mbs, t, itemNumber, q, q_t):
        t0 = time.perf_counter()
        rx, tau, eps = self._kin(q)
        w = self.w
        fphi = np.einsum("eg,egk->ek", w * (self.Qd * tau + self.Qbc * eps), self.Sx)
        fr = np.einsum("eg,egk,egi->eki", w * self.Qbc * tau, self.Sx, rx).reshape(self.ne, 12)
        f = np.zeros(self.n)
        np.add.at(f, self.ir, fr)
        np.add.at(f, self.ip, fphi)
        self.ncalls["force"] += 1
        self.tcalls["force"] += time.perf_counter() - t0
        return -f                                                  # RHS force = -dU/dq

    def hessian_values(self, q):
        rx, tau, eps = self._kin(q)
        w, Sx = self.w, self.Sx
        SS = np.einsum("egk,egl->egkl", Sx, Sx)                   # (ne, ng, 4, 4)
        H = np.zeros((self.ne, 16, 16))
        Hrr = np.einsum("eg,egkl->ekl", w * self.Qbc * tau, SS)   # times I3
        for i in range(3):
            H[:, i:12:3, i:12:3] = Hrr
        Hpp = np.einsum("eg,egkl->ekl", w * self.Qd, SS)
        H[:, 12:, 12:] = Hpp
        Hpr = np.einsum("eg,egkl,egi->ekli", w * self.Qbc, SS, rx).reshape(self.ne, 4, 12)
        H[:, 12:, :12] = Hpr
        H[:, :12, 12:] = Hpr.transpose(0, 2, 1)
        return H

    def jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        t0 = time.perf_counter()
        H = self.hessian_values(q)
        mc = exu.MatrixContainer()
        trip = np.column_stack([self.rows, self.cols, fODE2 * H.ravel()])
        mc.SetWithSparseMatrix(trip, self.n, self.n, useDenseMatrix=False)
        self.ncalls["jac"] += 1
        self.tcalls["jac"] += time.perf_counter() - t0
        return mc


def check_jacobian(dummy, seed=1, h=1e-6):
    """Finite-difference check of the dummy's Hessian (returns the max relative error)."""
    rng = np.random.default_rng(seed)
    q = 1e-3 * rng.standard_normal(dummy.n)
    H = dummy.hessian_values(q)
    dq = rng.standard_normal(dummy.n)
    fd = -(dummy.force(None, 0, 0, q + h * dq, 0) - dummy.force(None, 0, 0, q - h * dq, 0)) / (2 * h)
    Hd = np.zeros(dummy.n)
    np.add.at(Hd, dummy.rows, H.ravel() * dq[dummy.cols])
    return np.max(np.abs(Hd - fd)) / np.max(np.abs(fd))


def add_torsion_dummy(mbs, items, le, J=1e-3, mass_user_function=False, with_jacobian=True):
    """Add the torsion node and the ONE vectorised ObjectGenericODE2 over [cable nodes, torsion
    node]; mass either constant (massMatrix = sparse MatrixContainer) or returned by a
    massMatrixUserFunction (the q-dependent rotary-inertia case; values kept constant here)."""
    nn = len(items.nodes)
    tn = mbs.AddNode(eii.NodeGenericODE2(numberOfODE2Coordinates=2 * nn,
                                         referenceCoordinates=[0.0] * (2 * nn),
                                         initialCoordinates=[0.0] * (2 * nn),
                                         initialCoordinates_t=[0.0] * (2 * nn)))
    ref = np.concatenate([mbs.GetNodeParameter(n, "referenceCoordinates") for n in items.nodes])
    dummy = TorsionDummy(le, ref)
    # rotary inertia on (phi, phi'): lumped J l_e on phi, tiny on phi' (stand-in)
    lump = np.zeros(nn)
    lump[:-1] += 0.5 * le
    lump[1:] += 0.5 * le
    diag = np.zeros(dummy.n)
    diag[dummy.nc::2] = J * lump
    diag[dummy.nc + 1::2] = J * lump * 1e-3
    ii = np.arange(dummy.nc, dummy.n)
    trip = np.column_stack([ii, ii, diag[ii]])
    M = exu.MatrixContainer()
    M.SetWithSparseMatrix(trip, dummy.n, dummy.n, useDenseMatrix=False)
    kw = {}
    if mass_user_function:
        def mass_uf(mbs, t, itemNumber, q, q_t):
            dummy.ncalls["mass"] = dummy.ncalls.get("mass", 0) + 1
            mc = exu.MatrixContainer()
            mc.SetWithSparseMatrix(trip, dummy.n, dummy.n, useDenseMatrix=False)
            return mc
        kw["massMatrixUserFunction"] = mass_uf
    else:
        kw["massMatrix"] = M
    if with_jacobian:
        kw["jacobianUserFunction"] = dummy.jacobian
    obj = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=list(items.nodes) + [tn],
                                              forceUserFunction=dummy.force,
                                              visualization=eii.VObjectGenericODE2(show=False), **kw))
    # fix the rigid spin (zero-stiffness mode): phi = 0 at the left end
    gn = mbs.AddNode(eii.NodePointGround(visualization=eii.VNodePointGround(show=False)))
    gm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=gn, coordinate=0))
    pm = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=tn, coordinate=0))
    mbs.AddObject(eii.CoordinateConstraint(markerNumbers=[gm, pm]))
    return tn, obj, dummy


def run(mbs, h, t_end, threads=1, **kw):
    ss = dynamic_settings(h, t_end, **kw)
    ss.parallel.numberOfThreads = threads
    solver = exu.MainSolverImplicitSecondOrder()
    t0 = time.perf_counter()
    solver.SolveSystem(mbs, ss)
    wall = time.perf_counter() - t0
    it = solver.it
    stats = f"{it.newtonStepsCount / max(it.currentStepIndex, 1):.2f} Newton it/step, " \
            f"{it.newtonJacobiCount} jacobians / {it.currentStepIndex} steps"
    return wall / t_end, stats


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--h", type=float, default=0.01)
    ap.add_argument("--skip-dummy", action="store_true")
    a = ap.parse_args(argv)
    le = paper_element_lengths()
    t0 = time.perf_counter()
    static = solve_static_u_loop(le)
    print(f"static U-loop: {time.perf_counter() - t0:.2f} s wall, lowest point {static.lowest_point}, "
          f"s = {static.s_lowest:.2f} m")
    print(f"h = {a.h} s, t_end = {a.t_end} s, generalized alpha rho_inf = 0.8, modified Newton, EigenSparse")

    variants = [("trip", 1e-6, 1e-4, 1, True), ("trip", 1e-6, 1e-4, 1, False),
                ("trip", 1e-8, 1e-10, 1, True), ("trip", 1e-6, 1e-4, 2, True),
                ("load", 1e-6, 1e-4, 1, True), ("load", 1e-6, 1e-4, 1, False),
                ("load", 1e-8, 1e-10, 1, False)]
    for case, rtol, atol, thr, jes in variants:
        SC, mbs, items = build_plain(static, le, case)
        mbs.Assemble()
        try:
            r, st = run(mbs, a.h, a.t_end, threads=thr, relative_tolerance=rtol, absolute_tolerance=atol,
                        jacobian_each_step=jes)
            print(f"plain cable 421 el, case {case}, rtol={rtol:g} atol={atol:g}, threads={thr}, "
                  f"jacobian each step={jes}: "
                  f"{r:.3f} s wall / s simulated; {st}")
        except Exception as e:  # noqa: BLE001 - report and continue
            print(f"plain cable case {case} rtol={rtol:g}: FAILED ({e})")

    if a.skip_dummy:
        return
    SC, mbs, items = build_plain(static, le, "trip")
    tn, obj, dummy = add_torsion_dummy(mbs, items, le)
    print(f"dummy jacobian vs central differences: max rel. error {check_jacobian(dummy):.1e}")
    for label, kw, t_end, jes in [
            ("constant sparse massMatrix", {}, a.t_end, True),
            ("constant sparse massMatrix, jacobian kept over steps", {}, a.t_end, False),
            ("massMatrixUserFunction (sparse)", {"mass_user_function": True}, a.t_end, True),
            ("NO jacobianUserFunction (numerical)", {"with_jacobian": False}, 0.05, True)]:
        SC, mbs, items = build_plain(static, le, "trip")
        tn, obj, dummy = add_torsion_dummy(mbs, items, le, **kw)
        mbs.Assemble()
        r, st = run(mbs, a.h, t_end, jacobian_each_step=jes)
        nf, nj = dummy.ncalls["force"], dummy.ncalls["jac"]
        print(f"cable + vectorised torsion object, {label}: {r:.3f} s wall / s simulated "
              f"(over {t_end} s); {st}; force calls {nf} "
              f"({1e3 * dummy.tcalls['force'] / max(nf, 1):.2f} ms numpy each), jacobian calls {nj} "
              f"({1e3 * dummy.tcalls['jac'] / max(nj, 1):.2f} ms numpy each), mass calls "
              f"{dummy.ncalls.get('mass', 0)}")


if __name__ == "__main__":
    main()
