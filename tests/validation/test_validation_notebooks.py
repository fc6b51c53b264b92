"""Every validation notebook runs headless in its fast mode and passes its own checks."""
import pytest

from exuhoist.validation.run import notebooks, run_notebook


@pytest.mark.slow          # 2-5 min each; exuhoist validate runs them in full
@pytest.mark.parametrize("path", notebooks(), ids=lambda p: p.stem)
def test_notebook_fast_mode(path, tmp_path):
    r = run_notebook(path, fast=True, out=tmp_path)
    assert r.error is None, r.error
    assert r.checks, "a validation notebook must check something"
    failed = [c for c in r.checks if not c["passed"]]
    assert not failed, failed
    assert r.figures and all(f.stat().st_size > 10000 for f in r.figures)
    assert r.executed.is_file()
