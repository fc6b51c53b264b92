"""The whole-rope object's Jacobian callback on the axially moving mesh is the derivative of its
own force: fK dF/dq + fD dF/dq_t of ``lhs_total`` (the kernel's energies, damping and f_qv,
gravity, and the moving mesh's inertia blocks C q_dot + K q), checked by central differences
on columns of every kind of element: steady, moving and in the transition.

The small hoist of the reference's tests on the moving mesh, in a trip of 4 m/s^2 to 2 m/s,
at an output of 0.3 s (the mesh moving, its inertia blocks nonzero)."""
from __future__ import annotations

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")

import exuhoist  # noqa: E402
from exuhoist import ExudynBackend  # noqa: E402

from cases import small  # noqa: E402

UPDATES = {"mesh.element_lengths": (1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 1.0),
           "trip.a_max": 4.0, "trip.v_max": 2.0}
T_AT = 0.3


class _Taken(Exception):
    pass


@pytest.fixture(scope="module")
def rope_state():
    """(RopeElement, t, q, q_t) of the whole-rope object at the output of T_AT."""
    import exuhoist.plugin.stepper as stepper
    sc = small(**UPDATES)
    static = exuhoist.solve_static(sc, backend="numpy")
    taken = {}
    adapt = stepper.ExudynStepper._adapt

    def take(self, t, due):
        if t >= T_AT - 1e-9:
            o = int(self.items.balance_rope.torsion_object)
            sd = self.mbs.systemData
            ltg = np.asarray(sd.GetObjectLTGODE2(o), int)
            el = self.mbs.GetObjectParameter(o, "jacobianUserFunction")["function"].__self__
            taken.update(el=el, t=t, q=np.asarray(sd.GetODE2Coordinates(), float)[ltg],
                         q_t=np.asarray(sd.GetODE2Coordinates_t(), float)[ltg])
            raise _Taken
        return adapt(self, t, due)

    stepper.ExudynStepper._adapt = take
    try:
        with pytest.raises(_Taken):
            exuhoist.simulate(sc, T_AT + 0.1, progress=False, static=static,
                              backend=ExudynBackend(moving_mesh=True))
    finally:
        stepper.ExudynStepper._adapt = adapt
    return taken["el"], taken["t"], taken["q"], taken["q_t"]


def _columns(el, t):
    """Coordinates of a steady, a moving and (if any) a transition element, and a few more."""
    el.rates(t)
    mv = el._moving[0]
    assert mv.size, "the mesh should be moving at the check's time"
    steady = np.setdiff1d(np.arange(el.ne), mv)
    picks = [mv[0], mv[-1], mv[mv.size // 2]] + ([steady[0], steady[-1]] if steady.size else [])
    rng = np.random.default_rng(1)
    cols = np.unique(np.concatenate([el.idx[e, rng.choice(16, 4, replace=False)]
                                     for e in picks]))
    return cols


def _jacobian(el, t, q, q_t, fK, fD):
    return el.uf_jacobian(None, t, 0, list(q), list(q_t), fK, fD).toarray()


@pytest.mark.parametrize("which", ["q", "q_t"])
def test_jacobian_is_the_derivative_of_the_force(rope_state, which):
    """Central differences of step 1e-5 on the object-local coordinates: the mismatch falls
    as the step grows from 1e-8 to 1e-5 (round-off, ~1e-16 |f| / step against columns of the
    axial stiffness's size), to about 1e-7 of the column at 1e-5."""
    el, t, q, q_t = rope_state
    fK, fD = (1.0, 0.0) if which == "q" else (0.0, 1.0)   # no mass term (newton_mass_factor 0)
    J = _jacobian(el, t, q, q_t, fK, fD)
    x, eps, worst = (q if which == "q" else q_t), 1e-5, 0.0
    for c in _columns(el, t):
        xp, xm = x.copy(), x.copy()
        xp[c] += eps
        xm[c] -= eps
        if which == "q":
            fp, fm = el.lhs_total(xp, q_t, t), el.lhs_total(xm, q_t, t)
        else:
            fp, fm = el.lhs_total(q, xp, t), el.lhs_total(q, xm, t)
        fd = (fp - fm) / (2 * eps)
        scale = max(np.abs(fd).max(), np.abs(J[:, c]).max())
        worst = max(worst, np.abs(J[:, c] - fd).max() / scale)
    assert worst < 1e-6


def test_moving_mesh_blocks_are_the_derivative_of_their_forces(rope_state):
    """The moving mesh's inertia forces C q_dot + K q are linear: the Jacobian's part beyond the
    kernel's equals their unit-step differences on every coordinate of the moving elements to
    round-off (the kernel's columns are some 1e6 times larger than K's, so the whole-object
    check above cannot see this part in its q columns)."""
    from exuhoist.plugin import rope_kernel as rk
    el, t, q, q_t = rope_state
    r = el.rates(t)
    mv, C, K = el._moving
    x, v = q + el.ref, q_t
    cols = np.unique(el.idx[mv].ravel())
    for fK, fD in ((0.7, 0.0), (0.0, 1.3)):
        kernel, _ = rk.jacobian_csr_data(x, v, el.idx, r.L, el._params(), fK, fD, el._inv,
                                         el.nnz, r.s_a_dot, r.L_dot, el._R)
        J = _jacobian(el, t, q, q_t, fK, fD) - el._csr_data(kernel).toarray()

        def moving(x, v):
            return rk.add_moving_mesh_forces(np.zeros(el.n), C, K, mv, el.idx, x, v)
        f0 = moving(x, v)
        dF = np.empty((el.n, cols.size))
        for k, c in enumerate(cols):
            e = np.zeros(el.n)
            e[c] = 1.0
            dF[:, k] = fK * (moving(x + e, v) - f0) + fD * (moving(x, v + e) - f0)
        scale = np.abs(dF).max()
        assert scale > 0.0
        assert np.abs(J[:, cols] - dF).max() < 1e-9 * scale
        assert not np.any(np.delete(J, cols, axis=1))
