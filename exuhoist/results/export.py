"""Export a stored run's channels: netCDF (solution.nc) or CSV (channels.csv)."""
from __future__ import annotations

from pathlib import Path

from .channels import write_csv, write_netcdf
from .format import run_solution_file
from .solution import load

__all__ = ["export"]


def export(run_dir, fmt="netcdf", out=None):
    """Export the solution stored in ``run_dir`` (solution.npz, else solution.partial.npz; or a
    solution file) as ``fmt`` = "netcdf" (solution.nc) or "csv" (channels.csv), next to it or
    to ``out``; returns the written path."""
    src = run_solution_file(run_dir)
    sol = load(src)
    if getattr(sol, "kind", "") != "dynamic":
        raise ValueError(f"{src}: a static solution; export writes the channels of a run")
    if fmt not in ("netcdf", "csv"):
        raise ValueError(f"format = {fmt!r}: allowed values are 'netcdf', 'csv'")
    default = "solution.nc" if fmt == "netcdf" else "channels.csv"
    dest = Path(out) if out is not None else src.parent / default
    return (write_netcdf if fmt == "netcdf" else write_csv)(sol, dest)
