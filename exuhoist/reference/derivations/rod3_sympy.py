"""Symbolic derivation of the variable-length 3-node rod element (MODEL.md s.3, paper Eqs. 1-6).

Run ``python rod3_sympy.py`` to print the derivation checks and the element matrices. The test
``tests/reference/test_rod3.py`` imports this file and compares :func:`element_matrices_numeric` with the
Gauss-quadrature matrices of ``exuhoist/reference/rod3.py``.

Setting (x from the sheave contact downward, 0 <= x <= l(t), v = l_dot, a = l_ddot):
  element i (1..n), l_e = l/n, xi = x/l_e - i + 1, s = x/l, beta = 1 - s = b0 - xi/n,
  b0 = 1 - (i-1)/n;  w = N(xi) q_e,  N = [1-3xi+2xi^2, 4(xi-xi^2), 2xi^2-xi].
  Nodes at fixed s, so at fixed x: d/dt N = N_x (-s v)  and  Dw/Dt = w_t + v w_x
      = N q_dot + v beta N_x q                                           (K1)
  D^2w/Dt^2 = N q_ddot + 2 v beta N_x q_dot
              + [(a - 2 v^2/l) beta N_x + v^2 beta^2 N_xx] q             (K2)
Energies: T = 1/2 rho int (Dw/Dt + v)^2 dx + 1/2 M_C (q_C_dot + v)^2, U = 1/2 Q_a int w_x^2 dx,
gravity potential -rho g int w dx - M_C g q_C (w, q_C downward).
(a) Lagrange's equations of T - U - V_g in the nodal coordinates treat the rope as a closed
    system; the rope is open at x = 0 (material crosses the sheave at speed v). The extended
    Hamilton principle for a control volume adds the momentum flux: row k loses
    rho v N_k(x=0) u(0), u = Dw/Dt + v. This only changes the row of the top node.
(b) Equivalently, the Galerkin weak form of the field equation
    rho (D^2w/Dt^2 + a) - Q_a w_xx = rho g   (0 < x < l),
    M_C (q_C_ddot + a) = M_C g - Q_a w_x(l)       (conveyance on the last node),
    with the distributional beta^2 w_xx term integrated by parts over the whole rope.
The script checks (K1), (K2), and (a) == (b) on an assembled 3-element rope, exactly.
Damping: Kelvin-Voigt stress Q_a zeta_v Deps/Dt with the MATERIAL rate
    Deps/Dt = N_x q_dot + v (gamma N_xx - N_x / l) q,  gamma = beta      (K3)
(the paper's Eq. 5 differentiates at fixed x: gamma = beta - 1 = -s). Virtual work
-int zeta_v Q_a Deps/Dt delta eps dx, evaluated element by element.
"""
from __future__ import annotations

import functools

import sympy as sp

xi, s, t = sp.symbols("xi s t", real=True)
n, b0 = sp.symbols("n b0", positive=True)
l, v, a = sp.symbols("l v a", real=True)
rho, Qa, zeta, g = sp.symbols("rho Q_a zeta g", positive=True)

N = sp.Matrix([1 - 3 * xi + 2 * xi**2, 4 * (xi - xi**2), 2 * xi**2 - xi])
Nxi = N.diff(xi)
Nxixi = Nxi.diff(xi)
beta = b0 - xi / n


def _int(expr):
    return sp.integrate(sp.expand(expr), (xi, 0, 1))


def _intM(mat):
    return mat.applyfunc(_int)


@functools.lru_cache(maxsize=None)
def closed_form():
    """Closed-form element matrices (extended Hamilton / weak Galerkin form), as sympy.

    Returns dict with keys M, G (int beta N N_xi^T dxi), H (int beta^2 N_xi N_xi^T dxi),
    K0 (int N_xi N_xi^T dxi), D (int N_xi N_xi_xi^T dxi), E (int xi N_xi N_xi_xi^T dxi),
    f (int N dxi) and the element matrices Me, Ce, Ke, Fe for the material damping rate, and
    the top-element corrections Ktop (add to element 1)."""
    le = l / n
    M0 = _intM(N * N.T)
    G = _intM(beta * N * Nxi.T)
    H = _intM(beta**2 * Nxi * Nxi.T)
    K0 = _intM(Nxi * Nxi.T)
    D = _intM(Nxi * Nxixi.T)
    E = _intM(xi * Nxi * Nxixi.T)
    f = _intM(N)
    Gam = _intM(beta * Nxi * Nxixi.T)  # gamma = beta (material rate)
    Me = rho * le * M0
    Ce = 2 * rho * v * G + zeta * Qa / le * K0
    Ke = (Qa / le * K0 + rho * a * G - rho * v**2 / le * H
          + zeta * Qa * v / le**2 * (Gam - K0 / n))
    Fe = (g - a) * rho * le * f
    e0 = sp.Matrix([1, 0, 0])
    Ktop = -rho * v**2 / le * e0 * Nxi.subs(xi, 0).T  # element 1 only (b0 = 1)
    return dict(M=M0, G=G, H=H, K0=K0, D=D, E=E, f=f, Gam=Gam,
                Me=Me, Ce=Ce, Ke=Ke, Fe=Fe, Ktop=Ktop)


# ------------------------------------------------------------------------------------------
# checks of the kinematics and of the two derivations
# ------------------------------------------------------------------------------------------
def check_kinematics():
    """(K1), (K2) from w(x,t) = N(x/l_e(t) - i + 1) q(t), differentiated at fixed x."""
    x = sp.symbols("x", real=True)
    i = sp.symbols("i", positive=True)
    L = sp.Function("L")(t)
    qf = sp.Matrix([sp.Function(f"q{k}")(t) for k in range(3)])
    xi_x = x / (L / n) - i + 1
    w = (N.T * qf)[0].subs(xi, xi_x)
    Dw = sp.diff(w, t) + L.diff(t) * sp.diff(w, x)
    D2w = sp.diff(Dw, t) + L.diff(t) * sp.diff(Dw, x)
    Lv, La = sp.symbols("Lv La")
    sub = {L.diff(t, 2): La, L.diff(t): Lv}
    bet = 1 - x / L
    Nx = (Nxi * n / L).subs(xi, xi_x)
    Nxx = (Nxixi * (n / L) ** 2).subs(xi, xi_x)
    qd = qf.diff(t)
    K1 = (N.subs(xi, xi_x).T * qd)[0] + Lv * bet * (Nx.T * qf)[0]
    K2 = ((N.subs(xi, xi_x).T * qf.diff(t, 2))[0] + 2 * Lv * bet * (Nx.T * qd)[0]
          + (((La - 2 * Lv**2 / L) * bet * Nx.T + Lv**2 * bet**2 * Nxx.T) * qf)[0])
    ok1 = sp.simplify((Dw.subs(sub) - K1).subs(sub)) == 0
    ok2 = sp.simplify(D2w.subs(sub).subs(sub) - K2.subs(sub)) == 0
    return ok1, ok2


def _element_lagrange(b0v, nv):
    """Lagrange's equations of the element Lagrangian (closed system) -> (M, C, K, F) exact."""
    L = sp.Function("L")(t)
    qf = sp.Matrix([sp.Function(f"q{k}")(t) for k in range(3)])
    le = L / nv
    bet = b0v - xi / nv
    u = (N.T * qf.diff(t))[0] + L.diff(t) * bet * (Nxi.T * qf)[0] / le + L.diff(t)
    T = rho * le / 2 * _int(u**2)
    U = Qa / (2 * le) * _int(((Nxi.T * qf)[0]) ** 2)
    Vg = -rho * g * le * _int((N.T * qf)[0])
    Lag = T - U - Vg
    eqs = [sp.expand(sp.diff(sp.diff(Lag, qf[k].diff(t)), t) - sp.diff(Lag, qf[k]))
           for k in range(3)]
    return _split(eqs, qf, L), u, qf, L


def _split(eqs, qf, L):
    Q = sp.symbols("Q0:3")
    Qd = sp.symbols("Qd0:3")
    Qdd = sp.symbols("Qdd0:3")
    sub = {}
    for k in range(3):
        sub[qf[k].diff(t, 2)] = Qdd[k]
        sub[qf[k].diff(t)] = Qd[k]
    sub2 = {L.diff(t, 2): a, L.diff(t): v}
    M = sp.zeros(3)
    C = sp.zeros(3)
    K = sp.zeros(3)
    F = sp.zeros(3, 1)
    for r, e in enumerate(eqs):
        e = e.subs(sub).subs(sub2)
        e = e.subs({qf[k]: Q[k] for k in range(3)}).subs(L, l)
        e = sp.expand(e)
        for c in range(3):
            M[r, c] = e.coeff(Qdd[c])
            C[r, c] = e.coeff(Qd[c])
            K[r, c] = e.coeff(Q[c])
        F[r] = -e.subs({**{Qdd[c]: 0 for c in range(3)}, **{Qd[c]: 0 for c in range(3)},
                        **{Q[c]: 0 for c in range(3)}})
    return M, C, K, F


def _assemble(blocks, nv):
    ndof = 2 * nv + 1
    M = sp.zeros(ndof)
    C = sp.zeros(ndof)
    K = sp.zeros(ndof)
    F = sp.zeros(ndof, 1)
    for e, (Me, Ce, Ke, Fe) in enumerate(blocks):
        idx = [2 * e, 2 * e + 1, 2 * e + 2]
        for r in range(3):
            F[idx[r]] += Fe[r]
            for c in range(3):
                M[idx[r], idx[c]] += Me[r, c]
                C[idx[r], idx[c]] += Ce[r, c]
                K[idx[r], idx[c]] += Ke[r, c]
    return M, C, K, F


def check_lagrange_vs_galerkin(nv=3):
    """Assembled rope of nv elements (zeta = 0, no end mass): Lagrange minus the momentum
    flux at x = 0 equals the weak Galerkin form of the field equation, exactly; and the plain
    Lagrange form differs from it only in the top-node row."""
    lag = []
    for i in range(1, nv + 1):
        (M, C, K, F), *_ = _element_lagrange(1 - sp.Rational(i - 1, nv), nv)
        lag.append((M, C, K, F))
    ML, CL, KL, FL = _assemble(lag, nv)
    # flux correction: - rho v u(0) e_0,  u(0) = q0_dot + v N_x(0) q_1e + v
    le = l / nv
    ndof = 2 * nv + 1
    CL_ext, KL_ext, FL_ext = CL.copy(), KL.copy(), FL.copy()
    CL_ext[0, 0] -= rho * v
    Nx0 = Nxi.subs(xi, 0) / le
    for c in range(3):
        KL_ext[0, c] -= rho * v * v * Nx0[c]
    FL_ext[0] += rho * v * v
    # weak Galerkin, element by element, from (K2) with the beta^2 N_xx term integrated by
    # parts over the rope: int phi_k beta^2 w_xx = -phi_k(0) w_x(0) - int (phi_k beta^2)_x w_x
    gal = []
    for i in range(1, nv + 1):
        bv = 1 - sp.Rational(i - 1, nv)
        bet = bv - xi / nv
        Nx = Nxi / le
        Me = rho * le * _intM(N * N.T)
        Ce = rho * le * _intM(2 * v * bet * N * Nx.T)
        dbeta2_dx = sp.diff(bet**2, xi) / le
        Ke = (rho * le * _intM((a - 2 * v**2 / l) * bet * N * Nx.T)
              + rho * v**2 * le * _intM(-(Nx * bet**2 + N * dbeta2_dx) * Nx.T)
              + Qa * le * _intM(Nx * Nx.T))
        if i == 1:
            e0 = sp.Matrix([1, 0, 0])
            Ke += -rho * v**2 * e0 * Nx.subs(xi, 0).T
        Fe = (g - a) * rho * le * _intM(N)
        gal.append((Me, Ce, Ke, Fe))
    MG, CG, KG, FG = _assemble(gal, nv)
    same = all(sp.simplify(A - B) == sp.zeros(*A.shape)
               for A, B in ((ML, MG), (CL_ext, CG), (KL_ext, KG), (FL_ext, FG)))
    # the closed form of closed_form() assembled the same way
    cf = closed_form()
    blocks = []
    for i in range(1, nv + 1):
        sub = {b0: 1 - sp.Rational(i - 1, nv), n: nv, zeta: 0}
        Ke = cf["Ke"].subs(sub) + (cf["Ktop"].subs(sub) if i == 1 else sp.zeros(3))
        blocks.append((cf["Me"].subs(sub), cf["Ce"].subs(sub), Ke, cf["Fe"].subs(sub)))
    MC, CC, KC, FC = _assemble(blocks, nv)
    same_cf = all(sp.simplify(A - B) == sp.zeros(*A.shape)
                  for A, B in ((MC, MG), (CC, CG), (KC, KG), (FC, FG)))
    # plain Lagrange differs only in row 0
    rows = set()
    for A, B in ((CL, CG), (KL, KG), (FL, FG)):
        Dm = sp.simplify(A - B)
        rows |= {r for r in range(ndof) for c in range(Dm.shape[1]) if Dm[r, c] != 0}
    return same, same_cf, rows


def check_damping_rate():
    """(K3): the material rate of eps = w_x at fixed x, for the FE field."""
    x = sp.symbols("x", real=True)
    i = sp.symbols("i", positive=True)
    L = sp.Function("L")(t)
    qf = sp.Matrix([sp.Function(f"q{k}")(t) for k in range(3)])
    xi_x = x / (L / n) - i + 1
    eps = sp.diff((N.T * qf)[0].subs(xi, xi_x), x)
    Deps = sp.diff(eps, t) + L.diff(t) * sp.diff(eps, x)
    Lv = sp.symbols("Lv")
    Nx = (Nxi * n / L).subs(xi, xi_x)
    Nxx = (Nxixi * (n / L) ** 2).subs(xi, xi_x)
    K3 = (Nx.T * qf.diff(t))[0] + Lv * (((1 - x / L) * Nxx.T - Nx.T / L) * qf)[0]
    return sp.simplify(Deps.subs(L.diff(t), Lv) - K3) == 0


# ------------------------------------------------------------------------------------------
# numeric access for tests
# ------------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=None)
def _lambdified():
    cf = closed_form()
    args = (b0, n, l, v, a, rho, Qa, zeta, g)
    return {k: sp.lambdify(args, cf[k], "numpy") for k in ("Me", "Ce", "Ke", "Fe", "Ktop")}


def element_matrices_numeric(i, nv, l_, v_, a_, rho_, Qa_, zeta_, g_):
    """Element (Me, Ce, Ke, Fe) of element i (1-based) of nv, from the sympy closed form;
    Ke includes the top-boundary term for i == 1. Material damping rate."""
    import numpy as np
    f = _lambdified()
    args = (1.0 - (i - 1) / nv, nv, l_, v_, a_, rho_, Qa_, zeta_, g_)
    Ke = np.array(f["Ke"](*args), dtype=float)
    if i == 1:
        Ke = Ke + np.array(f["Ktop"](*args), dtype=float)
    return (np.array(f["Me"](*args), dtype=float), np.array(f["Ce"](*args), dtype=float),
            Ke, np.array(f["Fe"](*args), dtype=float).ravel())


def main():
    ok1, ok2 = check_kinematics()
    print("(K1) Dw/Dt = N qd + v beta N_x q           :", ok1)
    print("(K2) D2w/Dt2 expression                     :", ok2)
    print("(K3) Deps/Dt (material rate)                :", check_damping_rate())
    same, same_cf, rows = check_lagrange_vs_galerkin(3)
    print("Lagrange - flux == weak Galerkin (n=3)      :", same)
    print("closed form == weak Galerkin (n=3)          :", same_cf)
    print("rows where plain Lagrange differs           :", sorted(rows))
    cf = closed_form()
    sp.init_printing(wrap_line=False)
    for k in ("M", "K0", "f", "G", "H", "Gam", "Ktop"):
        print(f"\n{k} =")
        sp.pprint(sp.simplify(cf[k]), wrap_line=False)
    print("\nMe = rho l_e M;  Ce = 2 rho v G + zeta Q_a/l_e K0;")
    print("Ke = Q_a/l_e K0 + rho a G - rho v^2/l_e H + zeta Q_a v/l_e^2 (Gam - K0/n) [+ Ktop];")
    print("Fe = (g - a) rho l_e f;  end mass: M[-1,-1] += M_C, F[-1] += M_C (g - a)")


if __name__ == "__main__":
    main()
