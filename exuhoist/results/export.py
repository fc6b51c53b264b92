"""Export a stored run: its channels as netCDF (solution.nc) or CSV (channels.csv), or the
whole rope system as a ParaView time series (vtk/solution.pvd, results/vtk.py)."""
from __future__ import annotations

from pathlib import Path

from .channels import write_csv, write_netcdf
from .format import run_solution_file
from .solution import load

__all__ = ["export", "FORMATS"]

FORMATS = ("netcdf", "csv", "vtk")


def export(run_dir, fmt="netcdf", out=None, every=1):
    """Export the solution stored in ``run_dir``.

    Parameters
    ----------
    run_dir : str or Path
        A run folder (solution.npz, else solution.partial.npz, else solution.nc) or a solution
        file (.npz or .nc).
    fmt : {"netcdf", "csv", "vtk"}, default "netcdf"
        netcdf: the whole run with named channels and units (solution.nc; exuhoist.load reads
        it back); csv: the scalar channels (channels.csv); vtk: a .pvd time series of .vtp
        polylines for ParaView (the folder vtk/).
    out : str or Path, default None
        The file (netcdf, csv) or folder (vtk) to write; default next to the solution.
    every : int, default 1
        vtk: every ``every``-th output (and the last).

    Returns
    -------
    Path
        The written file (vtk: the .pvd).

    Raises
    ------
    ValueError
        An unknown format, or a static solution.
    """
    if fmt not in FORMATS:
        raise ValueError(f"format = {fmt!r}: allowed values are {', '.join(map(repr, FORMATS))}")
    src = run_solution_file(run_dir)
    sol = load(src)
    if getattr(sol, "kind", "") != "dynamic":
        raise ValueError(f"{src}: a static solution; export writes the channels of a run")
    if fmt == "vtk":
        from .vtk import write_vtk
        return write_vtk(sol, Path(out) if out is not None else src.parent / "vtk", every=every)
    default = "solution.nc" if fmt == "netcdf" else "channels.csv"
    dest = Path(out) if out is not None else src.parent / default
    return (write_netcdf if fmt == "netcdf" else write_csv)(sol, dest)
