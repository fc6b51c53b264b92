"""Reading back the netCDF file of a run (channels.write_netcdf, ``exuhoist export --format
netcdf``) as the entries of its solution file, so that ``exuhoist.load("solution.nc")`` gives
the same Solution as the ``.npz``.

The root group holds the named channels with units (channels.VARIABLES); those that are a
solution-file entry as they stand (channels.ENTRIES) are read back from there, bit for bit;
the group ``channels.FILE_GROUP`` holds every other entry under its key ('/' written as '.').
A netCDF file without that group (not written by exuhoist, or written by an exuhoist that
kept only the channels) is refused with a message that says so.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SolutionFileError
from .channels import ENTRIES, FILE_GROUP, NETCDF_ENGINE

__all__ = ["read_netcdf"]


def read_netcdf(path) -> dict:
    """{key: array} of the solution-file entries held in the netCDF file ``path``
    (results/format.py keys, as format.read_npz returns them).

    Parameters
    ----------
    path : str or Path
        A ``.nc`` file written by channels.write_netcdf.

    Returns
    -------
    dict

    Raises
    ------
    FileNotFoundError
        No such file.
    SolutionFileError
        The file is a folder, not readable as netCDF-4, or lacks the solution group.
    """
    from ..extras import require
    require("reading a netCDF solution", "xarray", "h5netcdf")
    import xarray as xr
    path = Path(path)
    if path.is_dir():
        raise SolutionFileError(f"{path} is a folder, not a solution file")
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    try:
        root = xr.load_dataset(path, engine=NETCDF_ENGINE)
    except (OSError, ValueError) as exc:
        why = str(exc).split("\n")[0] or type(exc).__name__
        raise SolutionFileError(f"{path}: not a readable netCDF-4 file ({why})") from None
    try:
        group = xr.load_dataset(path, engine=NETCDF_ENGINE, group=FILE_GROUP)
    except (OSError, ValueError, KeyError):
        raise SolutionFileError(
            f"{path}: a netCDF file without exuhoist's solution group '{FILE_GROUP}' (not "
            f"written by 'exuhoist export', or by an exuhoist that wrote only the channels): "
            f"load the run's solution.npz instead") from None
    out = {}
    if "time" in root.coords:
        out["t"] = np.asarray(root["time"].values)
    for name, key in ENTRIES.items():
        if name in root:
            out[key] = np.asarray(root[name].values)
    for name, var in group.data_vars.items():
        v = np.asarray(var.values)
        if v.dtype == object:          # strings come back as Python objects
            v = np.array(v.tolist() if v.ndim else v.item())
        out[name.replace(".", "/")] = v
    return out
