"""Studies made of many runs of the public API on Dask: parameter sweeps (sweeps.py) and the
identification of scenario parameters from measured records (identify.py, measured.py,
identification.py)."""
from .sweeps import sweep
from .identify import identify

__all__ = ["sweep", "identify"]
