"""DivergenceCut (plugin/newton.py) on scripted residual sequences: it stops a full-Newton
solve whose residual blows up or makes no progress, leaves a converging one (with a rise on
the way) alone, and never touches the modified Newton."""
from types import SimpleNamespace

import exudyn as exu

from exuhoist.plugin.newton import DivergenceCut


def _solve(cut, residuals, modified=False):
    """Feed the PreNewton calls of one solve: before iteration k the residual of iterate
    k - 1 (k = 1: the first residual); returns the iteration at which it was stopped."""
    s = SimpleNamespace(newton=SimpleNamespace(useModifiedNewton=modified),
                        conv=SimpleNamespace(residual=0.0, stopNewton=False,
                                             newtonSolutionDiverged=False))
    cut.attach(s)
    cut(cut.mbs, 0.0, 0, 0)
    for k, r in enumerate(residuals, start=1):
        s.conv.residual = r
        cut(cut.mbs, 0.0, k, 0)
        if s.conv.stopNewton:
            assert s.conv.newtonSolutionDiverged
            return k
    return None


def _cut():
    mbs = exu.SystemContainer().AddSystem()
    return DivergenceCut(mbs)


def test_a_blow_up_is_stopped_at_once():
    cut = _cut()
    assert _solve(cut, [9e5, 3e6, 3.6e6, 2e9, 5e7]) == 4
    assert cut.cuts == 1


def test_no_progress_after_six_iterations_is_stopped():
    cut = _cut()
    assert _solve(cut, [2.8e5, 2.7e6, 4e4, 1.2e6, 4e4, 4.2e5, 1.1e4, 1.3e5]) == 6


def test_a_converging_solve_with_a_rise_is_left_alone():
    cut = _cut()
    assert _solve(cut, [2.2e5, 2.2e5, 6.7e3, 2.4e5, 9.9e2, 1.3e4, 75.0, 5.5, 0.1]) is None
    assert _solve(cut, [2.3e5, 2.9e2, 14.0, 0.2]) is None
    assert cut.cuts == 0


def test_the_modified_newton_is_not_watched():
    cut = _cut()
    assert _solve(cut, [9e5, 3e6, 3.6e6, 2e9, 5e7, 1e12, 1e13], modified=True) is None
