"""Loop-following mesh: the pattern shift and the state remap."""
import numpy as np
import pytest

import exuhoist
from exuhoist.model.mesh import fine_part_centre, loop_following_shift, remap, shifted_mesh
from exuhoist.reference.static import balance_rope_elements


@pytest.fixture(scope="module")
def paper_mesh():
    return exuhoist.balance_rope_mesh(exuhoist.Scenario.paper())


def test_shift_keeps_counts_and_lattice(paper_mesh):
    for k in (1, 5, 280):
        m = shifted_mesh(paper_mesh, k)
        assert m.n_elements == 421 and m.n_nodes == 422
        assert m.length == pytest.approx(966.4)
        assert fine_part_centre(m) == pytest.approx(33.6 + 3.2 * k)
        np.testing.assert_allclose(np.sort(np.unique(np.round(m.element_lengths, 9))),
                                   [0.2, 0.4, 0.8, 1.6, 3.2])
        # every new node lies on the 0.2 m lattice of the fine elements
        np.testing.assert_allclose(m.node_s / 0.2, np.round(m.node_s / 0.2), atol=1e-7)
    with pytest.raises(ValueError, match="cannot move"):
        shifted_mesh(paper_mesh, 283)


def test_loop_following_shift(paper_mesh):
    assert loop_following_shift(paper_mesh, 33.6) == 0
    assert loop_following_shift(paper_mesh, 33.6 + 900.0) == 281
    assert loop_following_shift(paper_mesh, 35.0) == 0 and loop_following_shift(paper_mesh, 35.3) == 1


def cubic_state(s):
    """A smooth state whose (r, phi) are cubic in s: exactly representable on any mesh."""
    c = np.array([[0.0, 0.3, -2e-3, 1e-5], [0.0, -0.9, 1e-3, 2e-6],
                  [0.1, 0.05, -1e-4, 3e-7], [0.2, 0.01, 4e-4, -1e-6]])
    val = c[:, 0] + np.outer(s, c[:, 1]) + np.outer(s ** 2, c[:, 2]) + np.outer(s ** 3, c[:, 3])
    der = c[:, 1] + np.outer(2 * s, c[:, 2]) + np.outer(3 * s ** 2, c[:, 3])
    return np.concatenate([val, der], axis=1)


def test_remap_exact_for_representable_fields(paper_mesh):
    new = shifted_mesh(paper_mesh, 3)
    Q = cubic_state(paper_mesh.node_s)
    np.testing.assert_allclose(remap(paper_mesh, Q, new), cubic_state(new.node_s), rtol=1e-12, atol=1e-9)


@pytest.mark.slow
def test_remap_refinement_conserves_energy_and_common_nodes():
    """Remap the paper's static mu = 0.1 state onto the mesh shifted by one coarse element:
    nodes common to both meshes keep their values exactly, and the strain energy (a functional
    of the field) is unchanged where the new mesh refines the old."""
    sc = exuhoist.Scenario.paper()
    sol = exuhoist.solve_static(sc, backend="numpy")
    old = exuhoist.balance_rope_mesh(sc)
    new = shifted_mesh(old, 1)
    Q = sol.balance_rope.q.reshape(-1, 8)
    Qn = remap(old, Q, new)
    common = np.isin(np.round(new.node_s, 9), np.round(old.node_s, 9))
    idx_old = np.searchsorted(np.round(old.node_s, 9), np.round(new.node_s[common], 9))
    np.testing.assert_array_equal(Qn[common], Q[idx_old])
    el_old = balance_rope_elements(sc, old)
    el_new = balance_rope_elements(sc, new)
    U_old, U_new = el_old.strain_energy(Q.ravel()), el_new.strain_energy(Qn.ravel())
    assert abs(U_new - U_old) / U_old < 1e-3
    # the gravity potential (positions) is conserved to the quadrature of the same cubic field
    assert el_new.gravity_potential(Qn.ravel()) == pytest.approx(el_old.gravity_potential(Q.ravel()), rel=1e-9)
