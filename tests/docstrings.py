"""The numpydoc checks of the public functions' docstrings (tests/plugin/test_plugin_docs.py,
tests/test_public_docs.py): a "Parameters" and a "Returns" section (header over a line of
dashes), every parameter of the signature (but *args / **kwargs) named in Parameters (a
line ``name : type``, or ``a, b : type`` for several), and a "Raises" section when the function's own body raises."""
import ast
import inspect
import re
import textwrap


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


def documented(lines):
    """The names a Parameters section documents: its unindented lines ``name : type``,
    ``name``, or ``a, b : type`` (several of one type)."""
    names = set()
    for ln in lines:
        if ln.strip() and ln == ln.lstrip():
            names.update(n.strip().lstrip("*") for n in ln.split(" :")[0].split(","))
    return names


def raises(func):
    """Whether the function's own body (not a nested function's) has a raise statement."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    except (OSError, TypeError):
        return False
    body = tree.body[0]
    todo = list(ast.iter_child_nodes(body))
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Raise):
            return True
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda,
                                 ast.ClassDef)):
            todo.extend(ast.iter_child_nodes(node))
    return False


def problems(name, func, require_raises=True):
    """What the docstring of ``func`` lacks (an empty list: none)."""
    doc = inspect.getdoc(func)
    if not doc:
        return [f"{name} has no docstring"]
    sec = sections(doc)
    out = [f"{name}: no numpydoc {s} section" for s in ("Parameters", "Returns") if s not in sec]
    if "Returns" in sec and not any(ln.strip() for ln in sec["Returns"]):
        out.append(f"{name}: empty Returns section")
    if require_raises and raises(func) and "Raises" not in sec:
        out.append(f"{name}: raises, but has no Raises section")
    named = documented(sec.get("Parameters", []))
    missing = [p.name for p in inspect.signature(func).parameters.values()
               if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
               and p.name not in ("self", "cls") and p.name not in named]
    if "Parameters" in sec and missing:
        out.append(f"{name}: Parameters does not name {missing}")
    return out
