"""Static states shared by the cases of a study: one static solve per distinct set of static
inputs (model/static_inputs.py static_key), stored once as ``DIR/statics/<key>/static.npz``
and given to each case's :func:`exuhoist.simulate` as ``static=``.

A case whose solution is finished or that continues from its checkpoint needs none (the
checkpoint keeps its static state); a failed shared solve fails each of its cases with the
solver's message.
"""
from __future__ import annotations

import time
import tomllib
from pathlib import Path

from ..model.static_inputs import static_inputs, static_key

__all__ = ["STATICS", "static_path", "solve_shared_static", "load_shared_static"]

#: the folder of the shared static states in a study's folder
STATICS = "statics"


def static_path(out_dir, scenario, backend) -> Path:
    """``out_dir/statics/<key>/static.npz`` of a scenario's static state (not created here).

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The study's folder.
    scenario : Scenario
        The hoist.
    backend : str
        "exudyn" or "numpy".

    Returns
    -------
    pathlib.Path
        The file's path.
    """
    return Path(out_dir) / STATICS / static_key(scenario, backend) / "static.npz"


def solve_shared_static(path, scenario_toml, backend) -> dict:
    """Solve and store a shared static state (a Dask task); an existing readable file is
    reused. Never raises: a failed solve is returned with its message.

    Parameters
    ----------
    path : str or pathlib.Path
        Where the state goes (static_path).
    scenario_toml : str
        The TOML of one scenario of those sharing it.
    backend : str
        "exudyn" or "numpy".

    Returns
    -------
    dict
        ``path`` (str; "" on failure), ``message`` ("" or the solver's), ``wall_s``.
    """
    import exuhoist
    from ..model.scenario import Scenario
    path = Path(path)
    t0 = time.perf_counter()
    if load_shared_static(path) is not None:
        return {"path": str(path), "message": "", "wall_s": 0.0}
    try:
        sc = Scenario.from_stored(tomllib.loads(scenario_toml))
        st = exuhoist.solve_static(sc, backend=backend)
        path.parent.mkdir(parents=True, exist_ok=True)
        st.save(path)
        from ..files import write_json
        write_json(path.with_name("inputs.json"), {"backend": backend,
                                                   "inputs": static_inputs(sc)}, indent=1)
        return {"path": str(path), "message": "", "wall_s": time.perf_counter() - t0}
    except Exception as exc:      # noqa: BLE001 - its cases fail with this message
        return {"path": "", "message": f"static solve: {type(exc).__name__}: {exc}",
                "wall_s": time.perf_counter() - t0}


def load_shared_static(path):
    """The StaticSolution stored at ``path``, or None when there is none (or it is damaged).

    Parameters
    ----------
    path : str or pathlib.Path
        A static_path.

    Returns
    -------
    StaticSolution or None
    """
    from ..results.solution import StaticSolution, load
    p = Path(path)
    if not p.is_file():
        return None
    try:
        st = load(p)
    except Exception:      # noqa: BLE001 - a damaged file: solve again
        return None
    return st if isinstance(st, StaticSolution) else None
