"""The output folder of a run: checked before any work, owned by one scenario, locked, and
written file by file atomically.

A run (``exuhoist run``, ``exuhoist static``, ``simulate(out_dir=...)``) writes its results into
one folder. Four rules keep those results from being lost or mixed up:

* **checked first** (:func:`prepare`): the folder is made if needed and a probe file is written
  and removed there *before* the static solve, so a read-only folder, a path that names a file
  or lies under one, and a full disk are found at once, not after the integration;
* **one owner** (:func:`claim`): a folder holding results of another scenario (the scenario
  stored in ``solution.npz``, ``solution.partial.npz`` or ``static.npz``) is refused; with
  ``force`` those results (the files of :data:`RESULT_NAMES`) are removed first, so a folder
  never holds the results of two scenarios and ``render`` cannot serve a leftover;
* **self-contained** (:func:`keep_table`): a trip table is copied into the folder and the
  stored scenario names it relative to the folder, so the folder can be moved and resumed;
* **one writer** (files.run_lock): ``run.lock`` in the folder, held for the whole run;
* **atomic files** (files.atomic_write): a reader sees the old file or the new one, never half
  of one.
"""
from __future__ import annotations

import os
import uuid
import zipfile
from pathlib import Path

from ..errors import RunFolderError
from ..results.plots import FIGURES, SECTION_FIGURES, SET_FIGURES

__all__ = ["prepare", "claim", "stored_scenario", "RESULT_NAMES"]

#: result files whose scenario decides the folder's owner (each stores ``scenario_toml``)
OWNER_NAMES = ("solution.npz", "solution.partial.npz", "static.npz")
#: everything a run or a static solve writes into its folder (removed by ``claim(force=True)``;
#: the figures are those of results/plots.py plot_all and of the static solve)
RESULT_NAMES = OWNER_NAMES + ("checkpoint.npz", "summary.json", "static_summary.json",
                              "fig2_static.png", "solution.nc", "channels.csv") + tuple(
    f"{name}.png" for name in FIGURES + SET_FIGURES + SECTION_FIGURES)


# ------------------------------------------------------------------------------ checks
def prepare(path, need_bytes: int = 0) -> Path:
    """Make the output folder if needed and prove it writable (a probe file is written and
    removed); ``need_bytes``: refuse when the disk has less free space. Returns the Path."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise RunFolderError(f"output folder {str(p)!r} is a file, not a folder")
    anc = p
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if anc.exists() and not anc.is_dir():
        raise RunFolderError(f"output folder {str(p)!r}: {str(anc)!r} is a file, so no folder "
                             f"can be made under it")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunFolderError(f"cannot make the output folder {str(p)!r}: "
                             f"{exc.strerror or exc}") from None
    probe = p / f".exuhoist-probe-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        try:
            os.write(fd, b"exuhoist")
        finally:
            os.close(fd)
    except OSError as exc:
        raise RunFolderError(f"cannot write to the output folder {str(p)!r}: "
                             f"{exc.strerror or exc}") from None
    finally:
        try:
            probe.unlink()
        except OSError:
            pass
    if need_bytes > 0:
        try:
            free = os.statvfs(p).f_bavail * os.statvfs(p).f_frsize
        except (OSError, AttributeError):
            free = None
        if free is not None and free < need_bytes:
            raise RunFolderError(f"output folder {str(p)!r}: {free / 1e6:.0f} MB free on its "
                                 f"disk, the run's files need about {need_bytes / 1e6:.0f} MB")
    return p


def stored_scenario(path):
    """The Scenario stored in a result file (``scenario_toml`` of an .npz), or raise
    ValueError with the reason (not readable, not an exuhoist result)."""
    import tomllib
    from ..model.scenario import Scenario
    from ..results.format import read_member
    try:
        text = str(read_member(Path(path), "scenario_toml"))
    except KeyError:
        raise ValueError(f"{path}: not an exuhoist result file (no stored scenario)") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path}: not a readable exuhoist result file ({exc})") from None
    try:
        from ..model.scenario.toml_io import resolve_table
        return Scenario.from_dict(resolve_table(tomllib.loads(text), Path(path).parent))
    except (tomllib.TOMLDecodeError, ValueError) as exc:
        raise ValueError(f"{path}: its stored scenario cannot be read ({exc})") from None


def keep_table(path, scenario):
    """The scenario of a run in the folder ``path`` with its trip table kept there: a table
    outside the folder is copied into it (atomically, under its own name) and the scenario
    names the copy, so that the stored scenario (which names it relative to the folder,
    Scenario.to_toml(relative_to=)) and the folder hold the whole run wherever the folder goes.
    Other scenarios are returned as they are.

    Parameters
    ----------
    path : str or Path
        The run folder.
    scenario : Scenario
        The run's scenario.

    Returns
    -------
    Scenario
    """
    table = scenario.trip.table if scenario.trip.profile == "table" else ""
    if not table:
        return scenario
    src, folder = Path(table).resolve(), Path(path).resolve()
    if src.parent == folder:
        return scenario
    from ..files import atomic_write
    dst = folder / src.name
    data = src.read_bytes()
    if not (dst.is_file() and dst.read_bytes() == data):
        atomic_write(dst, lambda f: f.write(data))
    return scenario.with_updates({"trip.table": str(dst)})


def claim(path, scenario, force: bool = False) -> list[str]:
    """Make the folder this scenario's: refuse (RunFolderError) when it holds results of
    another scenario, or unreadable result files; with ``force`` remove all result files
    (RESULT_NAMES) first. Results of the same scenario stay (a rerun replaces them, a resume
    continues them). Returns the names removed."""
    p = Path(path)
    others = []
    for name in OWNER_NAMES:
        f = p / name
        if not f.is_file():
            continue
        try:
            other = stored_scenario(f)
            if other != scenario:
                others.append(f"{name} (scenario {other.name!r})")
        except ValueError as exc:
            others.append(f"{name} ({exc})".replace(f"{f}: ", ""))
    if not others:
        return []
    if not force:
        raise RunFolderError(f"output folder {str(p)!r} holds results of another scenario: "
                             f"{'; '.join(others)}. Choose another folder, or pass --force "
                             f"(API: force=True) to replace them")
    removed = []
    for name in RESULT_NAMES:
        f = p / name
        if f.is_file():
            f.unlink()
            removed.append(name)
    return removed


