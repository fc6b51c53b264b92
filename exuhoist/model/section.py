"""The cross-section of a round balance rope as one value: ``RopeSection`` (MODEL.md s.4).

The coefficients of the ANCF16LC energy per length (Eq. 25 with the engineering strain)
1/2 [Q_a eps^2 + 2 Q_bc eps tau + Q_d tau^2] + 1/2 EI |kappa|^2, Q_bc = (Q_b + Q_c)/2, of its
Kelvin-Voigt damping zeta_B (Eq. 13) and of the kinetic energy (Eq. 12: translational rho,
rotary J_m per bending axis). The builders of the Exudyn plugin take the section as one value
(plugin/balance_rope.py ``add_balance_rope``); a scenario's ``balance_rope`` table gives it by
``RopeSection.from_balance_rope`` / ``from_scenario``.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

__all__ = ["RopeSection", "default_J_m", "DEFAULT_DIAMETER"]

#: diameter [m] of the solid round section behind the default rotary inertia
DEFAULT_DIAMETER = 0.04


def default_J_m(rho, d=DEFAULT_DIAMETER):
    """Rotary inertia per length and bending axis of a solid round section of mass per length
    rho [kg/m] and diameter d [m]: rho d^2 / 16 [kg m]."""
    return rho * d * d / 16.0


#: fields that may be negative: the couplings change sign with the lay direction
_SIGNED = ("Q_b", "Q_c")


@dataclass(frozen=True)
class RopeSection:
    """Section coefficients of a round balance rope (module docstring).

    Parameters
    ----------
    Q_a : float
        Axial stiffness [N] (on the engineering strain eps = |r'| - 1).
    Q_b : float
        Axial-torsion coupling, force per twist [N m].
    Q_c : float
        Torsion-axial coupling, torque per strain [N m]; the model uses
        Q_bc = (Q_b + Q_c) / 2.
    Q_d : float
        Torsional stiffness [N m^2].
    EI : float
        Bending stiffness [N m^2].
    rho : float
        Mass per length [kg/m].
    J_m : float or None
        Rotary inertia per length and bending axis [kg m]; None: rho d^2 / 16 of a solid
        section of d = 40 mm (``default_J_m``).
    zeta_B : float
        Kelvin-Voigt damping time [s]: the dampings are zeta_B times the stiffnesses.

    Raises
    ------
    TypeError
        For a coefficient that is not a real number.
    ValueError
        For a coefficient that is not finite, or a negative one other than Q_b, Q_c.
    """
    Q_a: float
    Q_b: float
    Q_c: float
    Q_d: float
    EI: float
    rho: float
    J_m: float | None
    zeta_B: float

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None and f.name == "J_m":
                continue
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise TypeError(f"RopeSection.{f.name} = {value!r}: a number is needed")
            x = float(value)
            if not math.isfinite(x) or (x < 0 and f.name not in _SIGNED):
                raise ValueError(f"RopeSection.{f.name} = {value!r}: a finite "
                                 f"{'' if f.name in _SIGNED else 'non-negative '}number is needed")
            object.__setattr__(self, f.name, x)

    @property
    def Q_bc(self) -> float:
        """The symmetric coupling (Q_b + Q_c) / 2 [N m] of the energy (Eq. 25)."""
        return 0.5 * (self.Q_b + self.Q_c)

    @property
    def rotary_inertia(self) -> float:
        """J_m [kg m], the default rho d^2 / 16 (d = 40 mm) where J_m is None."""
        return default_J_m(self.rho) if self.J_m is None else self.J_m

    @classmethod
    def from_balance_rope(cls, balance_rope) -> "RopeSection":
        """The section of a scenario's ``balance_rope`` table (model/scenario.py BalanceRope:
        its Q_a, Q_b, Q_c, Q_d, EI, rho, J_m and zeta_B, in the units above)."""
        return cls(**{f.name: getattr(balance_rope, f.name) for f in fields(cls)})

    @classmethod
    def from_scenario(cls, scenario) -> "RopeSection":
        """The section of ``scenario.balance_rope`` (for a set of ropes, the single rope's
        scenario of each, model/rope_set.py rope_scenario, gives that rope's section)."""
        return cls.from_balance_rope(scenario.balance_rope)
