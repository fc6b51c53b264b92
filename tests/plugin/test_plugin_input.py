"""Bad input to the plugin's builders and entry points is refused by name, before anything is
added to the user's mbs or any work is done."""
import numpy as np
import pytest

import exudyn as exu
import exudyn.itemInterface as eii

from exuhoist.model.section import RopeSection
from exuhoist.plugin import add_balance_rope, add_hoist_graphics, add_rbrsd, add_rope_contact


def _items(mbs):
    return (mbs.systemData.NumberOfNodes(), mbs.systemData.NumberOfObjects(),
            mbs.systemData.NumberOfMarkers(), mbs.systemData.NumberOfLoads())


def _straight_rope(mbs, **kw):
    X = np.zeros((3, 8))
    X[:, 0], X[:, 4] = [0.0, 1.0, 2.0], 1.0
    return add_balance_rope(mbs, [1.0, 1.0], RopeSection(1e7, 1e3, 1e3, 10.0, 1.0, 1.0, 1e-4, 0.0),
                            X, g=9.81, show=False, **kw)


@pytest.mark.parametrize("kw", [dict(mass="callback"), dict(n_gauss=3),
                                dict(jacobian_format="dense"),
                                dict(strain_relative_to_reference=1.0)])
def test_whole_rope_object_refuses_what_it_does_not_have(kw):
    mbs = exu.SystemContainer().AddSystem()
    with pytest.raises(ValueError, match=f"element='kernel'.* takes no {next(iter(kw))}="):
        _straight_rope(mbs, element="kernel", **kw)
    assert _items(mbs) == (0, 0, 0, 0)


def test_rbrsd_bad_stick_level_adds_nothing():
    mbs = exu.SystemContainer().AddSystem()
    n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                               initialVelocities=[0.0]))
    before = _items(mbs)
    with pytest.raises(ValueError, match="stick_level"):
        add_rbrsd(mbs, (n, 0), 1.0, lambda mbs, t: 0.0, stick_level="sticky")
    assert _items(mbs) == before


def test_contact_params_and_keywords_together_are_refused():
    from exuhoist.model.contact import ContactParameters
    mbs = exu.SystemContainer().AddSystem()
    rope = _straight_rope(mbs)
    with pytest.raises(TypeError, match="params or keywords, not both"):
        add_rope_contact(mbs, rope, ContactParameters(), margin=0.5)


def test_graphics_option_misspelt_is_refused_at_once():
    mbs = exu.SystemContainer().AddSystem()
    with pytest.raises(TypeError, match="unknown option.*conveyance_hight"):
        add_hoist_graphics(mbs, None, conveyance_hight=3.0)
    assert _items(mbs) == (0, 0, 0, 0)


def test_balance_rope_takes_a_section():
    """add_balance_rope takes the section as one RopeSection; the scalar coefficients are
    refused by name, before anything is added."""
    mbs = exu.SystemContainer().AddSystem()
    X = np.zeros((3, 8))
    X[:, 0], X[:, 4] = [0.0, 1.0, 2.0], 1.0
    with pytest.raises(TypeError, match="RopeSection"):
        add_balance_rope(mbs, [1.0, 1.0], 1e7, X)
    with pytest.raises(ValueError, match="initial_coordinates"):
        add_balance_rope(mbs, [1.0, 1.0, 1.0], RopeSection(1e7, 0, 0, 10.0, 1.0, 1.0, None, 0.0),
                         X)
    assert _items(mbs) == (0, 0, 0, 0)


def _u_static(sc, backend="exudyn"):
    """A StaticSolution of ``sc``'s stress-free U on its mesh (no solve: the builder's input
    checks only)."""
    from exuhoist.model.mesh import balance_rope_mesh
    from exuhoist.plugin.static import u_loop_coordinates
    from exuhoist.results.solution import BalanceRopeState, StaticSolution
    mesh = balance_rope_mesh(sc)
    X = u_loop_coordinates(mesh.node_s, sc.geometry.S_c, sc.geometry.H)
    return StaticSolution(sc, BalanceRopeState(s=mesh.node_s, r=X[:, :3], phi=X[:, 3],
                                               q=X.ravel()), backend, {})


def test_hoist_needs_the_static_state_of_its_own_hoist():
    """add_hoist(mbs, sc, static): the static state is required (TypeError for None or
    another type) and must be of a known backend and of this hoist: the same attachments,
    gravity and balance-rope nodes (ValueError); nothing is added to mbs then. The small
    hoist's own U is taken (the check passes it)."""
    from cases import small
    from exuhoist.plugin import add_hoist
    sc = small(**{"contact.enabled": False})
    own = _u_static(sc)
    bad = [(None, TypeError, "StaticSolution"), (own.balance_rope, TypeError, "StaticSolution"),
           (_u_static(sc, "fortran"), ValueError, "'fortran' backend"),
           (_u_static(sc.with_updates({"geometry.H": 41.0})), ValueError, "geometry"),
           (_u_static(sc.with_updates({"g": 9.8})), ValueError, "another hoist"),
           (_u_static(sc.with_updates({"mesh.element_lengths": (1.0, 1.0, 1.0, 1.0, 0.5, 1.0,
                                                                 1.0, 1.0, 2.0)})),
            ValueError, "nodes"),
           (_u_static(sc.with_updates({"balance_rope.length": 49.6, "mesh.part_lengths": (
               1.0, 1.0, 1.0, 1.0, 4.0, 2.0, 2.0, 2.0, 35.6)})), ValueError, "arc lengths")]
    for static, error, words in bad:
        mbs = exu.SystemContainer().AddSystem()
        with pytest.raises(error, match=words):
            add_hoist(mbs, sc, static)
        assert _items(mbs) == (0, 0, 0, 0)
    mbs = exu.SystemContainer().AddSystem()
    items = add_hoist(mbs, sc, own, show=False)
    assert items.static is own and _items(mbs)[1] > 0
