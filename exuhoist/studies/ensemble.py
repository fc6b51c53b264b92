"""Ensembles: how far the hoist's motion can be predicted. N members of one scenario, each
with its parameters drawn within stated ranges (or with only its time step changed), run as
a sweep (the same case folders, Dask, skip and resume, shared statics: sweeps.py), then
reduced over the members at each output time:

- percentile envelopes of the conveyance displacements, the end twist rates, the loop's swing
  (in and out of the plane) and the hoisting-rope tensions (sheave and conveyance);
- the probability of rope-rope contact before each time: the share of members whose first
  contact (the sweep's ``t_first_contact_s``) is at or before it;
- the distribution of the peak in-plane swing over the members;
- the divergence time: the first output at which some member's loop (the lowest node of the
  balance rope, its X and Z) is further than ``divergence_distance`` from the nominal run's.

Draws: a perturbation ``key=5%`` is relative to the nominal value, ``key=0.01`` absolute;
``uniform`` draws the value in nominal +- that half-width, ``normal`` with it as the
standard deviation. Member 0 is the nominal scenario (drawn in every figure). A member's draw
depends only on the seed and its index (numpy.random.default_rng((seed, index))): growing N
keeps the earlier members and their case folders.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.scenario import ScenarioError

__all__ = ["ensemble", "parse_perturb", "member_updates", "envelopes",
           "contact_probability", "divergence_time", "EnsembleResult", "PERCENTILES",
           "CHANNELS"]

#: the percentiles of the envelopes
PERCENTILES = (5.0, 25.0, 50.0, 75.0, 95.0)

#: the channels reduced over the members, with their units
CHANNELS = {"conveyance_left": "m", "conveyance_right": "m",
            "twist_rate_left": "rad/s", "twist_rate_right": "rad/s",
            "swing_in_plane": "m", "swing_out_of_plane": "m",
            "sheave_tension_left": "N", "sheave_tension_right": "N",
            "conveyance_tension_left": "N", "conveyance_tension_right": "N"}


def parse_perturb(text) -> dict:
    """``"sheave.A0=1%,balance_rope.zeta_B=5%"`` -> {key: (half-width, relative?)}.

    Parameters
    ----------
    text : str, dict or None
        Comma-separated ``key=WIDTH`` items, WIDTH a number (absolute, in the key's unit) or a
        percentage of the nominal value; or a dict ({key: "1%", 0.01 or (width, relative)}).

    Returns
    -------
    dict
        {dotted key: (width, True if relative)}.

    Raises
    ------
    ScenarioError
        An item without ``=``, a width that is no number or negative.
    """
    if not text:
        return {}
    items = text.items() if isinstance(text, dict) else (
        item.partition("=")[::2] for item in str(text).split(",") if item.strip())
    out = {}
    for key, width in items:
        if isinstance(width, tuple):          # already parsed
            out[str(key)] = (float(width[0]), bool(width[1]))
            continue
        key, w = str(key).strip(), str(width).strip()
        rel = w.endswith("%")
        try:
            value = float(w[:-1] if rel else w)
        except ValueError:
            value = math.nan
        if not key or not math.isfinite(value) or value < 0:
            raise ScenarioError(f"--perturb {key}={width}: expected KEY=WIDTH with a "
                                f"non-negative number or percentage (e.g. sheave.A0=1%)")
        out[key] = (value / 100.0 if rel else value, rel)
    return out


def _nominal(scenario, key):
    """The scalar value of a dotted key (ScenarioError for one that is none or not a number)."""
    obj = scenario
    for part in key.split("."):
        if not hasattr(obj, part):
            scenario.with_updates({key: 0.0})       # raises the scenario's own message
        obj = getattr(obj, part)
    if isinstance(obj, bool) or not isinstance(obj, (int, float)):
        raise ScenarioError(f"--perturb {key}: a perturbed key takes a number; it is {obj!r}")
    return float(obj)


def member_updates(scenario, n, perturb=None, seed=0, distribution="uniform",
                   numerical=False) -> list[dict]:
    """The updates of the members 1..n (member 0, the nominal run, has none).

    Parameters
    ----------
    scenario : Scenario
        The nominal scenario.
    n : int
        Members besides the nominal one.
    perturb : dict, default None
        parse_perturb's {key: (width, relative)}.
    seed : int, default 0
        Seed of the draws (member i draws from numpy.random.default_rng((seed, i))).
    distribution : {"uniform", "normal"}, default "uniform"
        Uniform in nominal +- width, or normal with the width as standard deviation.
    numerical : bool, default False
        Instead of parameters, change the time step only: member i runs with
        h = output.interval / (m + i), m = output.interval / h of the nominal scenario (each
        step divides the output interval, as the time grid needs).

    Returns
    -------
    list of dict
        n dicts of dotted updates.

    Raises
    ------
    ScenarioError
        n < 1, an unknown distribution, numerical together with perturb, neither, or a key
        that is not a numeric field.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ScenarioError(f"--n {n!r}: expected a positive number of members")
    if distribution not in ("uniform", "normal"):
        raise ScenarioError(f"distribution = {distribution!r}: 'uniform' or 'normal'")
    perturb = dict(perturb or {})
    if numerical:
        if perturb:
            raise ScenarioError("--numerical changes only the time step: give no --perturb")
        m = int(round(scenario.output.interval / scenario.solver.h))
        return [{"solver.h": scenario.output.interval / (m + i)} for i in range(1, n + 1)]
    if not perturb:
        raise ScenarioError("an ensemble needs --perturb KEY=WIDTH[,...] or --numerical")
    nominal = {k: _nominal(scenario, k) for k in perturb}
    out = []
    for i in range(1, n + 1):
        rng = np.random.default_rng((int(seed), i))
        upd = {}
        for k in sorted(perturb):
            width, rel = perturb[k]
            u = rng.uniform(-1.0, 1.0) if distribution == "uniform" else rng.standard_normal()
            half = width * abs(nominal[k]) if rel else width
            upd[k] = float(nominal[k] + half * u)
        out.append(upd)
    return out


# -- reductions over the members (pure: synthetic members test them) ---------------------------
def envelopes(values, percentiles=PERCENTILES) -> np.ndarray:
    """Percentiles over the members at each time, NaN members left out.

    Parameters
    ----------
    values : array_like, (members, nt)
        One channel of every member.
    percentiles : sequence of float
        In percent.

    Returns
    -------
    numpy.ndarray, (len(percentiles), nt)
        numpy.nanpercentile (linear interpolation between the order statistics).
    """
    v = np.asarray(values, float)
    with np.errstate(all="ignore"):
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanpercentile(v, list(percentiles), axis=0)


def contact_probability(t, first_contact) -> np.ndarray:
    """The share of members in contact at or before each time.

    Parameters
    ----------
    t : array_like, (nt,)
        Times [s].
    first_contact : array_like, (members,)
        Each member's first contact time [s] (NaN: none).

    Returns
    -------
    numpy.ndarray, (nt,)
        P(first contact <= t).
    """
    tc = np.asarray(first_contact, float)
    t = np.asarray(t, float)
    hit = np.where(np.isfinite(tc), tc, np.inf)
    return (hit[:, None] <= t[None, :]).mean(axis=0) if tc.size else np.zeros(t.size)


def divergence_time(t, positions, reference, distance) -> float:
    """The first time at which a member's position is further than ``distance`` from the
    reference's.

    Parameters
    ----------
    t : array_like, (nt,)
        Times [s].
    positions : array_like, (members, nt, k)
        The members' positions (e.g. the loop's X, Z).
    reference : array_like, (nt, k)
        The nominal run's.
    distance : float
        The distance [m].

    Returns
    -------
    float
        The time [s]; NaN when they stay closer.
    """
    p = np.asarray(positions, float)
    d = np.linalg.norm(p - np.asarray(reference, float)[None], axis=2)
    spread = np.nanmax(d, axis=0) if d.size else np.zeros(len(t))
    hit = np.flatnonzero(spread > distance)
    return float(np.asarray(t, float)[hit[0]]) if hit.size else math.nan


# -- the members' channels --------------------------------------------------------------------
def member_channels(solution) -> dict:
    """{channel: (nt,) array} of one member (CHANNELS), and ``loop`` (nt, 2): X, Z of the
    balance rope's lowest node at each output."""
    from ..results.analysis import lateral_extremes
    out = {}
    for j, side in enumerate(("left", "right")):
        out[f"conveyance_{side}"] = np.asarray(solution.conveyance[:, j], float)
        out[f"twist_rate_{side}"] = np.asarray(solution.end_twist_rate[:, j], float)
        for name in ("sheave_tension", "conveyance_tension"):
            arr = getattr(solution, name, None)
            out[f"{name}_{side}"] = (np.full(solution.t.size, np.nan) if arr is None
                                     else np.asarray(arr[:, j], float))
    ext = lateral_extremes(solution)
    out["swing_in_plane"] = np.fmax(np.abs(ext.x_right), np.abs(ext.x_left))
    out["swing_out_of_plane"] = np.fmax(np.abs(ext.z_front), np.abs(ext.z_back))
    r = np.asarray(solution.balance_rope.r, float)
    low = np.argmin(r[:, :, 1], axis=1)
    pts = r[np.arange(r.shape[0]), low]
    out["loop"] = pts[:, [0, 2]]
    return out


@dataclass
class EnsembleResult:
    """An ensemble's reductions (module docstring): ``t`` (nt,); ``envelopes`` {channel:
    (len(PERCENTILES), nt)}; ``nominal`` {channel: (nt,)} of member 0; ``contact_probability``
    (nt,); ``peak_swing`` (members,) [m] the largest in-plane swing of each member;
    ``divergence_time`` [s] (NaN: none) at ``divergence_distance`` [m]; ``table`` the sweep's
    results (one row per member, member 0 first); ``out_dir``; ``members`` {channel:
    (members, nt)} and ``loop`` (members, nt, 2) the loop's X, Z."""
    t: np.ndarray
    envelopes: dict
    nominal: dict
    contact_probability: np.ndarray
    peak_swing: np.ndarray
    divergence_time: float
    divergence_distance: float
    table: object
    out_dir: Path
    members: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)
    percentiles: tuple = PERCENTILES

    def summary(self) -> dict:
        """Plain numbers: members, divergence, the peak swing's percentiles, the contact
        probability at the end."""
        ps = self.peak_swing[np.isfinite(self.peak_swing)]
        q = np.percentile(ps, PERCENTILES).tolist() if ps.size else [math.nan] * 5
        return {"members": int(len(self.peak_swing)), "t_end": float(self.t[-1]),
                "divergence_distance_m": self.divergence_distance,
                "divergence_time_s": self.divergence_time,
                "peak_swing_in_plane_m": dict(zip([f"p{p:g}" for p in PERCENTILES], q)),
                "peak_swing_in_plane_nominal_m": float(self.peak_swing[0]),
                "contact_probability_at_end": float(self.contact_probability[-1]),
                "first_contact_nominal_s": float(self.table["t_first_contact_s"].iloc[0])}


def ensemble(scenario, n=16, perturb=None, t_end=None, out_dir=None, *, seed=0,
             distribution="uniform", numerical=False, divergence_distance=0.5,
             backend="exudyn", client=None, workers=None, scheduler=None, force=False,
             progress=True, figures=True) -> EnsembleResult:
    """Run an ensemble of a scenario on Dask and reduce it over the members (module
    docstring). The members are the cases of a sweep in ``out_dir`` (sweeps.run_spec): a
    killed ensemble started again skips finished members and continues running ones.

    A script that starts a LocalCluster this way must guard its entry point with
    ``if __name__ == "__main__":``.

    Parameters
    ----------
    scenario : Scenario or str
        The nominal scenario, ``"paper"`` or a scenario file.
    n : int, default 16
        Members besides the nominal one.
    perturb : str or dict, default None
        The ranges (parse_perturb), e.g. ``"sheave.A0=1%,balance_rope.zeta_B=5%"``.
    t_end : float, default None
        End time [s] of every member (None: the scenario's).
    out_dir : str or pathlib.Path
        The ensemble's folder (required): ``cases/``, ``statics/``, ``results.csv`` and
        ``ensemble/`` (envelopes.npz, summary.json, the figures).
    seed : int, default 0
        Seed of the draws.
    distribution : {"uniform", "normal"}, default "uniform"
        How a member's value is drawn within its range.
    numerical : bool, default False
        Members differ in their time step only (member_updates).
    divergence_distance : float, default 0.5
        The distance [m] of the loop positions that marks the divergence time.
    backend : str, default "exudyn"
        "exudyn" or "numpy".
    client, workers, scheduler, force, progress
        As in sweeps.sweep.
    figures : bool, default True
        Write the figures (envelopes with the nominal run, contact probability, peak swing).

    Returns
    -------
    EnsembleResult
        The reductions; ``.summary()`` the plain numbers.

    Raises
    ------
    ValueError
        Without out_dir.
    ScenarioError
        Bad perturbations, n, distribution or window (member_updates, make_spec), or no
        member that finished.
    """
    from ..extras import require
    from .sweeps import _scenario_arg, make_spec, run_spec
    require("exuhoist ensemble", "distributed", "pandas")
    if out_dir is None:
        raise ValueError("out_dir: an ensemble keeps every member in a folder under it")
    if not (isinstance(divergence_distance, (int, float)) and divergence_distance > 0):
        raise ScenarioError(f"divergence_distance = {divergence_distance!r}: a positive "
                            f"distance [m]")
    sc = _scenario_arg(scenario)
    members = member_updates(sc, n, parse_perturb(perturb), seed, distribution, numerical)
    spec = make_spec(sc, cases=members, t_end=t_end, backend=backend)
    spec.cases.insert(0, {})                 # member 0: the nominal scenario
    df = run_spec(spec, out_dir, client=client, workers=workers, scheduler=scheduler,
                  force=force, progress=progress, maps=False)
    res = reduce_members(df, Path(out_dir).resolve(), divergence_distance)
    write_ensemble(res, figures=figures,
                   command={"n": n, "perturb": perturb if isinstance(perturb, str) else
                            json.dumps(perturb, default=str), "seed": seed,
                            "distribution": distribution, "numerical": numerical,
                            "t_end": t_end, "backend": backend})
    return res


def reduce_members(df, out_dir, divergence_distance) -> EnsembleResult:
    """The reductions of an ensemble's finished members (row 0: the nominal run, which must
    have finished), on their common outputs."""
    from ..results.solution import load
    if df["status"].iloc[0] != "ok":
        raise ScenarioError(f"the nominal run did not finish: {df['message'].iloc[0]}")
    ok = df[df["status"] == "ok"].reset_index(drop=True)
    chans, cache = [], {}
    for cid in ok["case"]:
        if cid not in cache:
            cache[cid] = (load(Path(out_dir) / "cases" / cid / "solution.npz"))
        sol = cache[cid]
        chans.append((np.asarray(sol.t, float), member_channels(sol)))
    nt = min(t.size for t, _ in chans)
    t = chans[0][0][:nt]
    env, nominal, stacks = {}, {}, {}
    for name in CHANNELS:
        stack = np.array([c[name][:nt] for _, c in chans])
        env[name] = envelopes(stack)
        nominal[name] = stack[0]
        stacks[name] = stack
    loops = np.array([c["loop"][:nt] for _, c in chans])
    return EnsembleResult(
        t=t, envelopes=env, nominal=nominal,
        contact_probability=contact_probability(t, ok["t_first_contact_s"].to_numpy(float)),
        peak_swing=ok["max_swing_in_plane_m"].to_numpy(float),
        divergence_time=divergence_time(t, loops, loops[0], divergence_distance),
        divergence_distance=float(divergence_distance), table=ok, out_dir=Path(out_dir),
        members={**stacks, "loop": loops}, figures=[])


def write_ensemble(res, figures=True, command=None):
    """``out_dir/ensemble/``: envelopes.npz (t, PERCENTILES, each channel's envelope and
    nominal run, the contact probability, the peak swings), summary.json and the figures."""
    from ..files import atomic_write, write_json
    d = res.out_dir / "ensemble"
    d.mkdir(parents=True, exist_ok=True)
    arrays = {"t": res.t, "percentiles": np.array(PERCENTILES),
              "contact_probability": res.contact_probability, "peak_swing": res.peak_swing}
    for k in CHANNELS:
        arrays[f"envelope_{k}"] = res.envelopes[k]
        arrays[f"nominal_{k}"] = res.nominal[k]
    atomic_write(d / "envelopes.npz", lambda f: np.savez_compressed(f, **arrays))
    summ = {**res.summary(), "units": CHANNELS, "command": command or {}}
    write_json(d / "summary.json", summ)
    if figures:
        from .ensemble_plots import plot_ensemble
        res.figures = plot_ensemble(res, d)
    return d
