"""The two backends never import each other, so the cross-checks compare independent code."""
import subprocess
import sys

CODE = """
import sys, importlib, pkgutil
import exuhoist.{a} as pkg
for m in pkgutil.iter_modules(pkg.__path__):
    importlib.import_module("exuhoist.{a}." + m.name)
print(sorted(k for k in sys.modules if k.startswith("exuhoist.{b}")))
"""


def test_plugin_does_not_import_reference():
    out = subprocess.run([sys.executable, "-c", CODE.format(a="plugin", b="reference")],
                         capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out


def test_reference_does_not_import_plugin_or_exudyn():
    code = CODE.format(a="reference", b="plugin") + "\nprint('exudyn' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["[]", "False"], out
