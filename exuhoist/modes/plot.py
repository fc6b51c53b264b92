"""Drawing the Fig. 3 table (table.FrequencyTable): frequencies versus H with the excitation
lines, and every mode found as a dot sized by its energy share of the class."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_frequency_table"]


def plot_frequency_table(table, path=None, f_max=5.0, scatter=True):
    """Fig. 3: (a) hoisting ropes with omega, (b) balance rope with 2 omega, versus H; with
    ``scatter`` every mode found is a dot sized by its share of the class."""
    import matplotlib
    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(12.5, 5.0))
    o = np.argsort(table.H)
    H = table.H[o]
    if scatter and table.spectra:
        for Hk, (f, pot) in zip(table.H, table.spectra):
            sel = f <= f_max
            for a, rows, col in ((ax[0], (0, 1), "0.5"), (ax[1], (2,), "0.5")):
                sh = pot[list(rows)][:, sel].sum(axis=0)
                m = sh > 0.05
                a.scatter(np.full(m.sum(), Hk), f[sel][m], s=25 * sh[m], c=col, alpha=0.5,
                          lw=0)
    for j, ls in ((0, "-"), (1, "--")):
        ax[0].plot(H, table.hoisting_left[o, j], "k" + ls, marker=".",
                   label=f"left rope, mode {j + 1}")
        ax[0].plot(H, table.hoisting_right[o, j], "m" + ls, marker=".",
                   label=f"right rope, mode {j + 1}")
        ax[1].plot(H, table.balance_longitudinal[o, j], "k" + ("-." if j == 0 else ":"),
                   marker=".", label=f"balance rope, longitudinal {j + 1}")
    ax[0].plot(H, table.excitation[o], "b-", lw=2, label="excitation omega = k v / R")
    ax[1].plot(H, table.excitation_2[o], "b-", lw=2, label="2 omega")
    for a, title in zip(ax, ("(a) hoisting ropes", "(b) balance rope")):
        a.set_xlabel("H [m]")
        a.set_ylabel("frequency [Hz]")
        a.set_ylim(0.0, f_max)
        a.invert_xaxis()
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper center")
        a.set_title(f"{title} ({table.backend}, RBRSD {table.ends}; dots: all modes, size = "
                    f"share)", fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
