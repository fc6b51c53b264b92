"""What the library says goes through the ``exuhoist`` logger (log.py): nothing is printed
to stdout or stderr by the library itself outside the command line (cli.py) and the
validation scripts, whose report is their output; the CLI installs the handler (-v / -q)."""
import ast
import logging
import subprocess
import sys
from pathlib import Path

import exuhoist  # noqa: F401
from exuhoist.log import StderrHandler, configure, get_logger

PKG = Path(exuhoist.__file__).parent
#: modules whose output is their purpose: the command line, the progress/log helpers, the
#: validation scripts and notebooks' harness, the derivation scripts
EXEMPT = ("cli.py", "log.py", "validation/", "reference/derivations/")


def _writes(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name) and f.id == "print":
                yield node.lineno, "print"
            if (isinstance(f, ast.Attribute) and f.attr == "write"
                    and isinstance(f.value, ast.Attribute) and f.value.attr in ("stderr", "stdout")
                    and isinstance(f.value.value, ast.Name) and f.value.value.id == "sys"):
                yield node.lineno, f"sys.{f.value.attr}.write"


def test_the_library_prints_nothing_itself():
    found = []
    for p in PKG.rglob("*.py"):
        rel = p.relative_to(PKG).as_posix()
        if rel.startswith(EXEMPT) or rel in EXEMPT:
            continue
        found += [f"{rel}:{n} {what}" for n, what in _writes(ast.parse(p.read_text()))]
    assert not found, found


def test_the_logger_is_silent_until_configured_and_the_cli_sets_the_level(capsys):
    log = get_logger()
    assert log.name == "exuhoist" and get_logger("run").parent is log
    assert any(isinstance(h, logging.NullHandler) for h in log.handlers)
    try:
        configure(0)
        get_logger("run").info("info line")
        get_logger("run").debug("debug line")
        configure(-1)
        get_logger("run").info("quiet info")
        get_logger("run").warning("quiet warning")
        configure(1)
        get_logger("run").debug("verbose debug")
        assert sum(isinstance(h, StderrHandler) for h in log.handlers) == 1
    finally:
        for h in [h for h in log.handlers if isinstance(h, StderrHandler)]:
            log.removeHandler(h)
        log.setLevel(logging.NOTSET)
    err = capsys.readouterr().err
    assert err.splitlines() == ["info line", "quiet warning", "verbose debug"]


def test_the_cli_takes_verbose_and_quiet():
    for flag in ("-v", "-q"):
        r = subprocess.run([sys.executable, "-m", "exuhoist", flag, "info"], capture_output=True,
                           text=True)
        assert r.returncode == 0, r.stderr
        assert "422 nodes" in r.stdout
