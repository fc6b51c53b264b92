"""The result of a modal analysis of the frozen hoist: ``Modes`` (frequencies, shapes, energy
classes and families, text table, summary, .npz file)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .classify import CLASSES, FAMILY_GAP, FAMILY_GAP_DEFAULT, SHORT, families
from .freeze import TripState
from .linear import LinearSystem

__all__ = ["Modes"]


@dataclass
class Modes:
    """Natural modes of the frozen hoist (exuhoist.modes), sorted by frequency.

    frequencies (m,) [Hz]; shapes (n, m) mass-normalised full coordinate vectors in the layout
    of ``LinearSystem`` (None if not kept); classes (m,) names from CLASSES; plane (m,) for
    lateral modes 'in-plane' / 'out-of-plane'; potential (5, m) shares in CLASSES order;
    kinetic dict of (m,) shares; state (TripState); ends 'free' / 'stuck'; info (counts, times).
    """
    frequencies: np.ndarray
    shapes: np.ndarray | None
    classes: np.ndarray
    plane: np.ndarray
    potential: np.ndarray
    kinetic: dict
    state: TripState
    scenario: object
    ends: str
    conveyances: str
    backend: str
    system: LinearSystem | None = None
    info: dict = field(default_factory=dict)

    @property
    def omega(self):
        """Circular frequencies [rad/s]."""
        return 2.0 * np.pi * self.frequencies

    def of_class(self, name):
        """Indices of the modes of class ``name`` (in frequency order)."""
        if name not in CLASSES:
            raise ValueError(f"class {name!r}: allowed are {', '.join(CLASSES)}")
        return np.flatnonzero(self.classes == name)

    def first(self, name, k=2, include_rigid=False):
        """Frequencies [Hz] of the first k modes of a class (nan where fewer were found);
        zero-frequency (rigid spin) modes are skipped unless include_rigid."""
        idx = self.of_class(name)
        if not include_rigid:
            idx = idx[self.frequencies[idx] > 1e-6]
        out = np.full(k, np.nan)
        f = self.frequencies[idx[:k]]
        out[:f.size] = f
        return out

    def families(self, name, **options):
        """[(f [Hz], summed share)] of a class: its modes grouped into families (module
        function ``families``; options p_min, s_min, gap), in frequency order."""
        if name not in CLASSES:
            raise ValueError(f"class {name!r}: allowed are {', '.join(CLASSES)}")
        options.setdefault("gap", FAMILY_GAP.get(name, FAMILY_GAP_DEFAULT))
        share = self.potential[CLASSES.index(name)]
        return [(f, S) for f, S, _ in families(self.frequencies, share, **options)]

    def longitudinal(self, name, k=2):
        """(frequencies [Hz] (k,), summed shares (k,)) of the first k families of a class
        (nan-padded): what the Fig. 3 table reports."""
        fam = self.families(name)[:k]
        f, S = np.full(k, np.nan), np.full(k, np.nan)
        for j, (fj, Sj) in enumerate(fam):
            f[j], S[j] = fj, Sj
        return f, S

    def label(self, i):
        c = str(self.classes[i])
        return f"{c} ({self.plane[i]})" if c == "balance_lateral" else c

    def table(self, n=None):
        """Text table: index, f [Hz], omega [rad/s], class, potential shares."""
        hdr = (f"{'#':>4} {'f [Hz]':>10} {'omega':>10}  {'class':34s} "
               + " ".join(f"{SHORT[c]:>8}" for c in CLASSES))
        lines = [hdr]
        m = len(self.frequencies) if n is None else min(n, len(self.frequencies))
        for i in range(m):
            lines.append(f"{i:4d} {self.frequencies[i]:10.5f} {self.omega[i]:10.4f}  "
                         f"{self.label(i):34s} "
                         + " ".join(f"{x:8.3f}" for x in self.potential[:, i]))
        return "\n".join(lines)

    def summary(self):
        """First two families [Hz] of the longitudinal classes (``longitudinal``), the first two
        torsional modes below the completely computed range, the excitation, counts."""
        w, w2 = self.state.excitation(self.scenario)
        out = {"t": self.state.t, "H": self.state.H, "l_left": self.state.l_left,
               "l_right": self.state.l_right, "ends": self.ends, "backend": self.backend,
               "excitation_omega_Hz": w / (2 * np.pi), "excitation_2omega_Hz": w2 / (2 * np.pi)}
        for c in ("hoisting_left", "hoisting_right", "balance_longitudinal"):
            f, S = self.longitudinal(c, 2)
            out[f"{c}_1_Hz"], out[f"{c}_2_Hz"] = float(f[0]), float(f[1])
            out[f"{c}_1_share"], out[f"{c}_2_share"] = float(S[0]), float(S[1])
        f = self.first("balance_torsional", 2)
        top = self.info.get("complete_up_to_Hz", np.inf)
        f[f > top] = np.nan
        out["balance_torsional_1_Hz"], out["balance_torsional_2_Hz"] = float(f[0]), float(f[1])
        out["n_modes"] = int(len(self.frequencies))
        out.update({k: v for k, v in self.info.items() if isinstance(v, (int, float, str))})
        return out

    def save(self, path, shapes=True):
        """Write an .npz (frequencies, classes, shares, state, optionally the shapes)."""
        d = {"frequencies": self.frequencies, "classes": self.classes.astype(str),
             "plane": self.plane.astype(str), "potential": self.potential,
             "potential_order": np.array(CLASSES),
             "scenario_toml": np.array(self.scenario.to_toml()),
             "state": np.array([self.state.t, self.state.s, self.state.H, self.state.l_left,
                                self.state.l_right, self.state.v]),
             "ends": np.array(self.ends), "backend": np.array(self.backend)}
        for k, v in self.kinetic.items():
            d[f"kinetic/{k}"] = v
        if shapes and self.shapes is not None:
            d["shapes"] = self.shapes
        np.savez_compressed(path, **d)

