"""The paper's figures, drawn from Solutions only (never from a backend)."""
from __future__ import annotations

import numpy as np


def _mpl():
    import matplotlib
    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            import matplotlib.pyplot as plt  # noqa: F401
        except Exception:  # pragma: no cover
            matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_static(solutions, path=None, labels=None, window=40.0):
    """Fig. 2: X-Y, Z-Y and phi-Y of static configurations, zoomed on the loop.

    ``window``: height range [m] above the lowest point that is shown.
    """
    plt = _mpl()
    fig, axes = plt.subplots(1, 3, figsize=(12, 5), sharey=True)
    y_low = min(float(np.min(s.balance_rope.r[:, 1])) for s in solutions)
    for k, sol in enumerate(solutions):
        br = sol.balance_rope
        sc = sol.scenario
        label = labels[k] if labels else f"{sol.backend}, mu = {sc.rbrsd.mu:g}"
        sel = br.r[:, 1] <= y_low + window
        style = dict(lw=1.5, ls=["-", "--", ":", "-."][k % 4], label=label)
        axes[0].plot(br.r[sel, 0], br.r[sel, 1], **style)
        axes[1].plot(br.r[sel, 2] * 1e3, br.r[sel, 1], **style)
        axes[2].plot(br.phi[sel], br.r[sel, 1], **style)
    axes[0].set_xlabel("X [m]")
    axes[0].set_ylabel("Y [m]")
    axes[1].set_xlabel("Z [mm]")
    axes[2].set_xlabel("twist phi [rad]")
    axes[0].set_aspect("equal", adjustable="datalim")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle("Balance rope static equilibrium near the loop (cf. paper Fig. 2)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
