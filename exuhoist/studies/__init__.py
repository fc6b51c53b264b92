"""Parameter studies on Dask (sweeps.py): many runs of the public API, one folder and one
table row each, with maps of the results; ``exuhoist sweep`` on the command line."""
from .sweeps import (METRICS, STATUSES, Case, SweepSpec, case_metrics, expand_cases,
                     load_results, make_spec, parse_set, plot_maps, read_sweep, run_case,
                     run_spec, sweep)

__all__ = ["sweep", "read_sweep", "make_spec", "run_spec", "SweepSpec", "expand_cases", "Case",
           "run_case", "case_metrics", "load_results", "plot_maps", "parse_set", "METRICS",
           "STATUSES"]
