"""The result of a fit of scenario parameters to a measured record: estimates, their covariance,
what the data cannot separate, the residual per channel and the figure of the fit.

The fit (studies/identify.py) minimises ``1/2 sum r_i^2`` with the weighted residual ``r_i =
(measured_i - simulated_i) / sigma_c`` (sigma_c the noise of sample i's channel). Its Jacobian
at the optimum, ``J = dr/dp`` (forward differences, one run per parameter), gives the
linearised covariance of the estimates

    C = s^2 (J^T J)^-1,   s^2 = sum r_i^2 / (m - n)

(m samples, n parameters; s^2 is the reduced chi-square: about 1 when the stated noise levels
are right, and it carries a misstated level into C). The identifiability test works on
``J_z = J diag(range)``, the Jacobian with respect to the parameters scaled by their ranges
(hi - lo), with the singular values ``S_k`` and right singular vectors ``v_k``: a combination
``v_k . z`` is flagged when ``S_k < RCOND S_max`` (J^T J near singular: the data see it a
thousand times more weakly than the best-seen one) or when its standard error ``s / S_k`` is
above ``MAX_SPREAD`` of the range (the data leave it uncertain over its whole range at two
standard errors).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Identification", "covariance", "identifiability", "RCOND", "MAX_SPREAD",
           "plot_fit"]

#: smallest singular value of the scaled Jacobian, relative to the largest, not flagged
RCOND = 1e-3
#: largest standard error of a scaled combination (fraction of the range) not flagged
MAX_SPREAD = 0.5
#: singular values below this fraction of the largest count as zero (no information at all)
_ZERO = 1e-12


def covariance(J, s2, ranges):
    """Covariance, standard errors and correlation of the estimates (module docstring).

    Parameters
    ----------
    J : (m, n) ndarray
        Jacobian of the weighted residual with respect to the parameters.
    s2 : float
        Residual variance (reduced chi-square).
    ranges : (n,) array_like
        hi - lo of each parameter.

    Returns
    -------
    cov : (n, n) ndarray
        ``s2 (J^T J)^-1``; rows and columns of a parameter the data do not see at all
        (a zero singular value touches it) are inf on the diagonal and NaN elsewhere.
    se : (n,) ndarray
        Standard errors (inf for those parameters).
    corr : (n, n) ndarray
        Correlation matrix (NaN where the standard error is 0 or inf).
    """
    J = np.asarray(J, float)
    r = np.asarray(ranges, float)
    Jz = J * r
    _, S, Vt = np.linalg.svd(Jz, full_matrices=False)
    smax = S.max() if S.size else 0.0
    zero = S <= _ZERO * smax if smax > 0 else np.ones_like(S, bool)
    inv = np.where(zero, 0.0, 1.0 / np.where(zero, 1.0, S) ** 2)
    cov_z = (Vt.T * inv) @ Vt * s2
    cov = cov_z * np.outer(r, r)
    blind = np.any(np.abs(Vt[zero]) > 1e-9, axis=0) if zero.any() else np.zeros(r.size, bool)
    cov[blind, :] = np.nan
    cov[:, blind] = np.nan
    cov[blind, blind] = np.inf
    se = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr[~np.isfinite(corr)] = np.nan
    fine = np.isfinite(se) & (se > 0)
    corr[np.diag_indices_from(corr)] = np.where(fine, 1.0, np.nan)
    return cov, se, corr


def _combination(v, names):
    """``0.71 sheave.A0 - 0.70 hoisting_ropes.zeta_v`` (components below 5 % of the largest
    left out), sign fixed so that the largest component is positive."""
    v = np.asarray(v, float)
    v = v * np.sign(v[np.argmax(np.abs(v))])
    big = np.abs(v) >= 0.05 * np.abs(v).max()
    terms = [(c, n) for c, n, b in zip(v, names, big) if b]
    text = ""
    for i, (c, n) in enumerate(terms):
        sign = ("-" if c < 0 else "") if i == 0 else (" - " if c < 0 else " + ")
        text += f"{sign}{abs(c):.2f} {n}"
    return text, [n for (_, n) in terms]


def identifiability(J, s2, ranges, names, rcond=RCOND, max_spread=MAX_SPREAD) -> list:
    """The combinations of the scaled parameters that the data cannot separate (module
    docstring), as [{combination, parameters, vector, singular_value, relative, spread,
    message}], the weakest first; empty when every combination is determined."""
    Jz = np.asarray(J, float) * np.asarray(ranges, float)
    _, S, Vt = np.linalg.svd(Jz, full_matrices=False)
    smax = S.max() if S.size else 0.0
    out = []
    for k in np.argsort(S):
        rel = S[k] / smax if smax > 0 else 0.0
        spread = math.sqrt(s2) / S[k] if S[k] > _ZERO * smax and S[k] > 0 else math.inf
        if not (rel < rcond or spread > max_spread):
            continue
        text, involved = _combination(Vt[k], names)
        single = len(involved) == 1
        what = (f"the data do not determine {involved[0]}" if single else
                f"the data cannot separate the combination {text} (each parameter scaled by "
                f"its range)")
        if rel <= _ZERO:
            why = "the chosen channels do not change with it at all"
        elif rel < rcond:
            why = (f"the scaled Jacobian's singular value along it is {rel:.1e} of the largest "
                   f"(J^T J near singular)")
        else:
            why = ""
        if math.isfinite(spread) and spread > max_spread:
            why += ("; " if why else "") + (f"one standard error along it is {spread:.2g} of "
                                            f"the parameter range")
        out.append({"combination": text, "parameters": involved,
                    "vector": [float(x) for x in Vt[k]], "singular_value": float(S[k]),
                    "relative": float(rel), "spread": float(spread),
                    "message": f"{what}: {why}"})
    return out


@dataclass
class Identification:
    """What ``exuhoist.identify`` found. Values are in the scenario's units (``units``).

    ``estimates``, ``start``, ``bounds``, ``standard_errors``: {parameter: value}; ``covariance``
    and ``correlation``: (n, n) arrays in ``params`` order; ``reduced_chi2``: s^2 of the
    covariance; ``channels``: {channel: {samples, noise, noise_source, unit, unit_given,
    rms_residual, rms_weighted}} (residuals in the model's unit and in noise units);
    ``identifiability``: the combinations the data cannot separate (:func:`identifiability`);
    ``notes``: failed runs and other remarks; ``runs``: how many runs the fit made and reused,
    their CPU and the fit's wall time; ``starts``: one row per starting point; ``scenario``: the
    fitted scenario (``fitted_scenario.toml`` in ``out_dir``)."""
    params: list
    units: list
    estimates: dict
    start: dict
    bounds: dict
    standard_errors: dict
    covariance: np.ndarray
    correlation: np.ndarray
    reduced_chi2: float
    chi2: float
    samples: int
    channels: dict
    identifiability: list
    notes: list
    runs: dict
    starts: list
    status: str
    success: bool
    window: tuple
    scenario: object = None
    out_dir: Path | None = None
    jacobian: np.ndarray | None = field(default=None, repr=False)
    row_times: np.ndarray | None = field(default=None, repr=False)
    residual: np.ndarray | None = field(default=None, repr=False)

    @property
    def identifiable(self) -> bool:
        """True when no combination is flagged."""
        return not self.identifiability

    def standard_errors_until(self, t_ends) -> dict:
        """{parameter: [standard error with the record cut at each of ``t_ends``]}: the same
        linearised covariance at the optimum, with the rows of the samples up to each time
        (reduced chi-square of the whole fit): how the record's length narrows the
        confidence, without new runs."""
        ranges = [self.bounds[p][1] - self.bounds[p][0] for p in self.params]
        out = {p: [] for p in self.params}
        for te in t_ends:
            rows = self.row_times <= te
            _, se, _ = covariance(self.jacobian[rows], self.reduced_chi2, ranges)
            for p, s in zip(self.params, se):
                out[p].append(float(s))
        return out

    def table(self) -> str:
        """The estimates, standard errors, correlations, channel residuals and warnings as
        text."""
        lines = [f"fit: {self.status} (reduced chi-square {self.reduced_chi2:.4g}, "
                 f"{self.samples} samples, window {self.window[0]:g}..{self.window[1]:g} s)"]
        lines.append(f"  {'parameter':28s} {'estimate':>12s} {'std error':>11s} {'start':>11s}"
                     f"  bounds")
        for p, u in zip(self.params, self.units):
            lo, hi = self.bounds[p]
            lines.append(f"  {p:28s} {self.estimates[p]:12.6g} {self.standard_errors[p]:11.3g} "
                         f"{self.start[p]:11.4g}  [{lo:g}, {hi:g}] {u}")
        if len(self.params) > 1:
            lines.append("  correlation: " + "; ".join(
                f"{a} / {b} {self.correlation[i, j]:+.3f}" for i, a in enumerate(self.params)
                for j, b in enumerate(self.params) if j > i))
        lines.append("  channel residuals (rms; in noise units):")
        for c, d in self.channels.items():
            lines.append(f"    {c:34s} {d['rms_residual']:.4g} {d['unit']} "
                         f"({d['rms_weighted']:.3g}; noise {d['noise']:.3g} {d['unit']}, "
                         f"{d['noise_source']}; {d['samples']} samples)")
        r = self.runs
        lines.append(f"  runs: {r['evaluations']} evaluations, {r['new']} run here, "
                     f"{r['reused']} reused, {r['failed']} failed; run CPU {r['cpu_s']:.0f} s; "
                     f"wall {r['wall_s']:.0f} s")
        for w in self.identifiability:
            lines.append(f"  warning: {w['message']}")
        for n in self.notes:
            lines.append(f"  note: {n}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """Plain data (result.json)."""
        return {"params": self.params, "units": dict(zip(self.params, self.units)),
                "estimates": self.estimates, "standard_errors": self.standard_errors,
                "start": self.start, "bounds": {k: list(v) for k, v in self.bounds.items()},
                "covariance": _listed(self.covariance), "correlation": _listed(self.correlation),
                "reduced_chi2": self.reduced_chi2, "chi2": self.chi2, "samples": self.samples,
                "window": list(self.window), "channels": self.channels,
                "identifiability": self.identifiability, "notes": self.notes,
                "runs": self.runs, "starts": self.starts, "status": self.status,
                "success": self.success}

    def save(self, path):
        """Write :meth:`to_dict` as JSON (atomically); returns the path."""
        from ..files import write_json
        return write_json(path, self.to_dict())


def _listed(a):
    return [[float(x) for x in row] for row in np.asarray(a, float)]


def plot_fit(record, window, fitted, start, path, title=""):
    """Measured against fitted channels, one panel per channel with the weighted residual
    below it; ``fitted`` and ``start``: (t, {channel: y}) of the runs at the estimates and at
    the first starting point (None: left out). Returns the path."""
    from matplotlib.figure import Figure
    chans = record.channels
    units = record.units()
    fig = Figure(figsize=(9.0, 2.9 * len(chans) + 0.6))
    axes = fig.subplots(2 * len(chans), 1, squeeze=False,
                        gridspec_kw={"height_ratios": [3, 1] * len(chans)})[:, 0]
    for i, c in enumerate(chans):
        ax, axr = axes[2 * i], axes[2 * i + 1]
        t, y = record.samples(c, window)
        ax.plot(t, y, ".", ms=2.5, color="0.45", label="measured")
        for run, style, label in ((start, dict(color="C1", lw=0.9, ls="--"), "start"),
                                  (fitted, dict(color="C0", lw=1.2), "fitted")):
            if run is None:
                continue
            ts, ys = run
            sel = (ts >= window[0]) & (ts <= window[1])
            ax.plot(ts[sel], ys[c][sel], label=label, **style)
        ax.set_ylabel(f"{c}\n[{units[c]}]", fontsize=8)
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(alpha=0.3)
        if fitted is not None:
            from scipy.interpolate import CubicSpline
            ts, ys = fitted
            res = (y - CubicSpline(ts, ys[c])(t)) / record.noise[c]
            axr.plot(t, res, ".", ms=2, color="C0")
            axr.axhline(0.0, color="0.3", lw=0.6)
        axr.set_ylabel("residual /\nnoise", fontsize=8)
        axr.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return Path(path)
