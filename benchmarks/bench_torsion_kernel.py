"""Milliseconds per call of the torsion object's callbacks on the paper case (Table 2 mesh,
421 elements, 5 Gauss points) in its static U-loop with a moving state: the compiled path
(plugin/torsion_kernel.py, numba) and the test oracles of tests/oracles/torsion.py (the NumPy
evaluation of the same closed forms; for the Jacobian also complex steps and the analytic
Hessians of kinematics.py).

    python benchmarks/bench_torsion_kernel.py [--repeat 20] [--speed 6] [--no-cold]

State: the hoist's static equilibrium (plugin.run.build_hoist(Scenario.paper()): a static
solve of some seconds), rates of the rope material running along itself at --speed m/s
(r_dot = v r', r'_dot = v dr'/ds, phi_dot = v phi', phi'_dot = v dphi'/ds: every damping and
rotary-inertia term is active) plus a seeded random part (0.05 m/s); the static case q_t = 0
too. Timings: time.perf_counter around each call, one warm-up call, then --repeat calls;
median (and min) in ms; lists in where Exudyn passes lists. Compile time: first call in this
process (loads the on-disk cache if there is one) and, unless --no-cold, a cold compile in a
subprocess with an empty NUMBA_CACHE_DIR.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)            # the working tree, not an installed copy
sys.path.insert(1, os.path.join(ROOT, "tests"))     # the tests' oracles

from exuhoist.plugin import torsion_kernel as tk  # noqa: E402
from oracles import torsion as oracles  # noqa: E402
from exuhoist.plugin.run import build_hoist  # noqa: E402
from exuhoist.model.scenario import Scenario  # noqa: E402

COLD = r"""
import time, numpy as np
t0 = time.perf_counter()
from exuhoist.plugin import torsion_kernel as tk
from exuhoist.plugin.torsion_operators import TorsionOperators
t1 = time.perf_counter()
ops = TorsionOperators.build(np.array([0.5, 0.3, 0.8]), 2e5, 3e3, 1e-3, 0.01)
s = np.concatenate([[0.0], np.cumsum(ops.le)])
X = np.zeros((ops.nn, 8)); X[:, 0], X[:, 1] = np.sin(s), 1 - np.cos(s)
X[:, 4], X[:, 5] = np.cos(s), np.sin(s)
X[:, 3], X[:, 7] = 0.1 * s, 0.1
x = np.empty(ops.n); x[ops.perm] = X.ravel()
v = np.random.default_rng(0).standard_normal(x.size)
out = {}
for name, f in (("jacobian", lambda: tk.coupling_jacobian(ops, x, v, 1.0, 0.5, csr_data=True)),
                ("force", lambda: tk.coupling_force(ops, x, v))):
    t = time.perf_counter(); f(); out[name] = time.perf_counter() - t
print("import %.2f" % (t1 - t0), " ".join("%s %.2f" % kv for kv in out.items()))
"""


def timeit(f, repeat):
    f()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts)), 1e3 * float(np.min(ts))


def relerr(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def moving_rates(br, mbs, speed, rng):
    """Object-local q_t: the material running along the rope at ``speed`` + a random part."""
    tc = br.coupling
    X = br.coordinates(mbs)
    s = br.node_s
    V = np.zeros_like(X)
    V[:, 0:3] = speed * X[:, 4:7]
    V[:, 4:7] = speed * np.gradient(X[:, 4:7], s, axis=0)
    V[:, 3] = speed * X[:, 7]
    V[:, 7] = speed * np.gradient(X[:, 7], s)
    V += 0.05 * rng.standard_normal(V.shape)
    qt = np.empty(tc.n)
    qt[tc.perm] = V.ravel()
    return qt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--speed", type=float, default=6.0)
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-compile subprocess")
    a = ap.parse_args()
    t0 = time.perf_counter()
    SC, mbs, items = build_hoist(Scenario.paper())
    br = items.balance_rope
    tc = br.coupling
    ops = tc.operators
    print(f"paper case built in {time.perf_counter() - t0:.1f} s: {ops.ne} elements x "
          f"{ops.xi.size} Gauss points, n = {ops.n}, nnz = {ops.nnz}; jacobian_format "
          f"{tc.jacobian_format}, chart psi = {ops.psi}")
    q = np.asarray(br.object_coordinates(mbs), float)
    qt = moving_rates(br, mbs, a.speed, np.random.default_rng(0))
    fK, fD = 1.0, 0.37
    x = q + tc.ref

    # ---- compile / cache-load time (first calls in this process)
    first = {}
    for name, f in (("jacobian", lambda: tk.coupling_jacobian(ops, x, qt, fK, fD, True)),
                    ("force", lambda: tk.coupling_force(ops, x, qt)),
                    ("rotary mass", lambda: tk.rotary_mass(ops, x))):
        t = time.perf_counter()
        f()
        first[name] = time.perf_counter() - t
    print("first calls in this process (compile or cache load) [s]: "
          + ", ".join(f"{k} {v:.2f}" for k, v in first.items()))
    if not a.no_cold:
        with tempfile.TemporaryDirectory() as d:
            env = dict(os.environ, NUMBA_CACHE_DIR=d)
            env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
            for label in ("cold compile (empty cache)", "warm (cache written above)"):
                out = subprocess.run([sys.executable, "-c", COLD], env=env, capture_output=True,
                                     text=True, check=True).stdout.strip()
                print(f"  subprocess, {label} [s]: {out}")

    # ---- the compiled path and the NumPy oracle agree (same state as timed)
    ql, qtl = list(q), list(qt)
    for label, va in (("moving", qt), ("static", np.zeros_like(qt))):
        Jk = tk.coupling_jacobian(ops, x, va, fK, fD, csr_data=True)
        Jn = ops.assemble(oracles.numpy_jacobians(ops, x, va, (fK, fD)))
        fk, fn = tk.coupling_force(ops, x, va), oracles.numpy_force(ops, x, va)
        print(f"compiled vs NumPy oracle, {label}: Jacobian rel. err {relerr(Jk, Jn):.1e}, "
              f"force rel. err {relerr(fk, fn):.1e}")

    # ---- timings
    rows = []
    R = a.repeat
    for state, vl, va in (("moving", qtl, qt), ("static", list(np.zeros_like(qt)), 0 * qt)):
        rows.append((state, "uf_jacobian", "compiled",
                     timeit(lambda: tc.uf_jacobian(mbs, 0.0, 0, ql, vl, fK, fD), R)))
        rows.append((state, "uf_force", "compiled",
                     timeit(lambda: tc.uf_force(mbs, 0.0, 0, ql, vl), R)))
        rows.append((state, "force", "oracle: NumPy closed forms",
                     timeit(lambda: oracles.numpy_force(ops, x, va), R)))
        R_or = max(3, R // 5)
        rows.append((state, "Jacobian", "oracle: NumPy closed forms",
                     timeit(lambda: oracles.numpy_jacobians(ops, x, va, (fK, fD)), R_or)))
        rows.append((state, "Jacobian", "oracle: complex steps",
                     timeit(lambda: oracles.jacobians_complex_step(ops, x, va), R_or)))
        rows.append((state, "Jacobian", "oracle: kinematics.py Hessians",
                     timeit(lambda: oracles.jacobians_hessian(ops, x, va), R_or)))
    print(f"\nms per call, median (min); oracles {max(3, R // 5)} calls, the rest {R}")
    for state, grp, label, (med, mn) in rows:
        print(f"  {state:7s} {grp:12s} {label:34s} {med:9.2f} ({mn:8.2f})")


if __name__ == "__main__":
    main()
