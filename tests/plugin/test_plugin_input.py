"""Bad input to the plugin's builders and entry points is refused by name, before anything is
added to the user's mbs or any work is done."""
import numpy as np
import pytest

exu = pytest.importorskip("exudyn")
import exudyn.itemInterface as eii  # noqa: E402

from exuhoist.plugin import (add_balance_rope, add_hoist_graphics, add_rbrsd,  # noqa: E402
                             add_rope_contact)


def _items(mbs):
    return (mbs.systemData.NumberOfNodes(), mbs.systemData.NumberOfObjects(),
            mbs.systemData.NumberOfMarkers(), mbs.systemData.NumberOfLoads())


def _straight_rope(mbs, **kw):
    X = np.zeros((3, 8))
    X[:, 0], X[:, 4] = [0.0, 1.0, 2.0], 1.0
    return add_balance_rope(mbs, [1.0, 1.0], 1e7, 1e3, 1e3, 10.0, 1.0, 1.0, 1e-4, 0.0, 9.81, X,
                            show=False, **kw)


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
