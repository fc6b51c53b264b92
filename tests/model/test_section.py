"""The balance rope's section as one value (exuhoist/model/section.py)."""
import math

import numpy as np
import pytest

from exuhoist import Scenario
from exuhoist.model.section import RopeSection, default_J_m


def test_section_of_a_scenario():
    """from_scenario reads the balance_rope table's coefficients (the paper's Table 1 values),
    a construction's derived ones included; Q_bc = (Q_b + Q_c)/2; the paper's J_m is the
    default rho d^2/16 of a 40 mm solid section."""
    sc = Scenario.paper()
    s = RopeSection.from_scenario(sc)
    assert (s.Q_a, s.Q_b, s.Q_c, s.Q_d, s.EI, s.rho) == (1.097e8, 2.371e5, 2.301e5, 2.751e3,
                                                         52.12, 6.42)
    assert s.zeta_B == sc.balance_rope.zeta_B and s.Q_bc == 0.5 * (2.371e5 + 2.301e5)
    assert math.isclose(s.rotary_inertia, 6.42 * 0.04 ** 2 / 16, rel_tol=1e-15)
    assert RopeSection.from_balance_rope(sc.balance_rope) == s
    lay = sc.with_updates({"balance_rope.Q_b": -2.0e5, "balance_rope.Q_c": -1.9e5,
                           "balance_rope.rho": 8.0})
    t = RopeSection.from_scenario(lay)
    assert t.Q_bc == -1.95e5 and t.rho == 8.0 and t != s


def test_default_rotary_inertia():
    s = RopeSection(1e8, 0.0, 0.0, 1e3, 50.0, 6.0, None, 0.0)
    assert s.J_m is None and s.rotary_inertia == default_J_m(6.0)
    assert math.isclose(default_J_m(6.0), 6.0 * 0.04 ** 2 / 16, rel_tol=1e-15)
    assert RopeSection(1e8, 0.0, 0.0, 1e3, 50.0, 6.0, 2e-3, 0.0).rotary_inertia == 2e-3
    assert isinstance(RopeSection(np.float64(1.0), 0, 0, 1, 1, 1, None, 0).Q_a, float)


@pytest.mark.parametrize("field, value, error", [
    ("Q_a", -1.0, ValueError), ("rho", math.nan, ValueError), ("J_m", -1e-3, ValueError),
    ("zeta_B", math.inf, ValueError), ("EI", "52", TypeError), ("Q_d", None, TypeError),
    ("Q_a", True, TypeError)])
def test_bad_section_is_refused_by_name(field, value, error):
    kw = dict(Q_a=1e8, Q_b=1e5, Q_c=1e5, Q_d=1e3, EI=50.0, rho=6.0, J_m=None, zeta_B=0.0)
    kw[field] = value
    with pytest.raises(error, match=f"RopeSection.{field}"):
        RopeSection(**kw)
    kw.update({field: 1.0, "Q_b": -1e5, "Q_c": -1e5})      # the couplings may be negative
    assert RopeSection(**kw).Q_bc == -1e5
