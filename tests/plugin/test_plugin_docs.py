"""The functions exuhoist.plugin exports document their arguments and results in numpydoc form:
a "Parameters" and a "Returns" section (header over a line of dashes), and every parameter of
the signature (but *args / **kwargs) named in Parameters as ``name : type`` or ``name, ...``."""
import inspect
import re

import pytest

import exuhoist.plugin as plugin
from exuhoist.plugin import linearise as linearise_module

FUNCTIONS = [(n, getattr(plugin, n)) for n in plugin.__all__
             if inspect.isfunction(getattr(plugin, n))]
FUNCTIONS.append(("linearise", linearise_module.linearise))


def sections(doc):
    """{header: body lines} of the numpydoc sections of a cleaned docstring."""
    lines = doc.splitlines()
    heads = [i for i in range(len(lines) - 1)
             if lines[i].strip() and lines[i] == lines[i].lstrip()
             and re.fullmatch(r"-+", lines[i + 1]) and len(lines[i + 1]) >= len(lines[i])]
    out = {}
    for k, i in enumerate(heads):
        end = heads[k + 1] if k + 1 < len(heads) else len(lines)
        out[lines[i].strip()] = lines[i + 2:end]
    return out


def test_the_exports_are_found():
    names = {n for n, _ in FUNCTIONS}
    assert {"add_hoist", "add_balance_rope", "solve_static", "simulate", "solve_dynamic",
            "balance_rope_energy", "linearise"} <= names
    assert len(names) >= 19


@pytest.mark.parametrize("name, func", FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_numpydoc_parameters_and_returns(name, func):
    doc = inspect.getdoc(func)
    assert doc, f"{name} has no docstring"
    sec = sections(doc)
    assert "Parameters" in sec, f"{name}: no numpydoc Parameters section"
    assert "Returns" in sec, f"{name}: no numpydoc Returns section"
    assert any(ln.strip() for ln in sec["Returns"]), f"{name}: empty Returns section"
    params = sec["Parameters"]
    missing = []
    for p in inspect.signature(func).parameters.values():
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        pat = re.compile(rf"{re.escape(p.name)}( :|,)")
        if not any(pat.match(ln) for ln in params):
            missing.append(p.name)
    assert not missing, f"{name}: Parameters does not name {missing}"
