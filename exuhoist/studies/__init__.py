"""Studies made of many runs of the public API on Dask: parameter sweeps (sweeps.py, with maps
of the results; ``exuhoist sweep``) and the identification of scenario parameters from measured
records (identify.py, measured.py, identification.py; ``exuhoist identify``) and ensembles
of perturbed runs (ensemble.py; ``exuhoist ensemble``)."""
from .ensemble import (CHANNELS, PERCENTILES, EnsembleResult, contact_probability,
                       divergence_time, ensemble, envelopes, member_updates, parse_perturb)
from .identify import identify, run_folder
from .measured import Record, estimate_noise, read_record
from .metrics import UNITS, column_label
from .sweeps import (METRICS, STATUSES, Case, SweepSpec, case_id, case_metrics, expand_cases,
                     limit_lines, load_results, make_spec, map_figure, parse_set, plot_maps,
                     read_sweep, run_case, run_spec, sweep)

__all__ = ["sweep", "ensemble", "identify", "run_folder", "Record", "read_record", "estimate_noise",
           "read_sweep", "make_spec", "run_spec", "SweepSpec",
           "expand_cases", "Case", "run_case", "case_metrics", "load_results", "plot_maps",
           "parse_set", "METRICS", "STATUSES", "case_id", "UNITS", "column_label", "limit_lines",
           "map_figure", "parse_perturb", "member_updates", "envelopes",
           "contact_probability", "divergence_time", "EnsembleResult", "PERCENTILES",
           "CHANNELS"]
