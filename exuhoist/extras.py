"""The optional parts of the install (pyproject.toml's extras) and the one-line message when a
command needs one that is not installed: ``pip install exuhoist`` runs, checkpoints and plots a
trip; ``[studies]`` adds sweeps, identification and the CSV channels (dask, distributed,
pandas), ``[netcdf]`` the netCDF channels (xarray, h5netcdf). Imports nothing of exuhoist but
its errors."""
from __future__ import annotations

from importlib import import_module

from .errors import MissingExtraError

__all__ = ["EXTRA_OF", "require"]

#: import name -> the extra that installs it
EXTRA_OF = {"dask": "studies", "distributed": "studies", "pandas": "studies",
            "xarray": "netcdf", "h5netcdf": "netcdf"}


def require(feature: str, *modules: str):
    """Import ``modules`` (the third-party packages ``feature`` needs), or raise
    MissingExtraError naming the extra to install.

    Parameters
    ----------
    feature : str
        What needs them, for the message ("exuhoist sweep", "the netCDF export").
    *modules : str
        Import names (keys of EXTRA_OF).

    Raises
    ------
    MissingExtraError
        When one of them cannot be imported: "<feature> needs <module>: pip install
        'exuhoist[<extra>]'".
    """
    for name in modules:
        try:
            import_module(name)
        except ImportError:
            extra = EXTRA_OF.get(name, "all")
            raise MissingExtraError(f"{feature} needs {name}, which is not installed: pip "
                                    f"install 'exuhoist[{extra}]'") from None
