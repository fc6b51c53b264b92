"""Scripts of the checkout that are not packages (benchmarks/, examples/), loaded as modules
for the tests that exercise them."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def benchmark_module(name):
    """benchmarks/<name>.py as a module (registered in sys.modules: its dataclasses look their
    module up there)."""
    path = ROOT / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"benchmarks_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module
