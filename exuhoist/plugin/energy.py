"""Mechanical energy of a balance rope built by add_balance_rope, on a running mbs.

``balance_rope_energy(mbs, items)`` evaluates, from the system's current state (or given
global ODE2 vectors), the parts of the rope's Lagrangian (MODEL.md s.4, Eqs. 12-14):

  * kinetic, translational  1/2 rho int |r_dot|^2 dx                    (Eq. 12)
  * kinetic, rotary         1/2 J_m int |n_dot|^2 + |b_dot|^2 dx
                            = 1/2 q_dot^T M_rot(q) q_dot                (Eq. 12, 22)
  * gravity                 - rho int g . r dx  (g the cables' load vector, -g e_Y)  (Eq. 14)
  * axial                   1/2 EA int (eps - eps_ref)^2 dx, eps = |r'| - 1
  * bending                 1/2 EI int |kappa - kappa_ref|^2 dx, kappa = r' x r'' / |r'|^2
  * coupling and torsion    int Q_bc eps tau + 1/2 Q_d tau^2 dx        (Eq. 13, 25)

each with the measure and quadrature the Exudyn model itself uses, so that the sum is the
energy whose gradient the model's forces are: axial and bending as ObjectANCFCable evaluates
them (Exudyn's engineering strain and its curvature r' x r''/|r'|^2, 5 and 3 Gauss points per
element, CObjectANCFCable.cpp; eps_ref, kappa_ref from referenceAxialStrain and
strainIsRelativeToReference), coupling and torsion as the torsion object
(TorsionCoupling.strain_energy), the rotary mass as TorsionCoupling's M_rot(q) (the physical
M_rot of the current state, whatever mass variant the object integrates with). Translational
mass and gravity are integrated exactly (Hermite cubics). The whole-rope object
(add_balance_rope(element="kernel")) evaluates the same measures with its own section, on the
material element lengths at the configuration's time; on the axially moving mesh the nodal
rates are mesh rates, and the translational kinetic energy is that of the material velocity
field (RopeElement.kinetic_energy), the rotary part 1/2 q_dot^T M_rot(q) q_dot as the object
integrates it. The energy of the rope alone: work
done on it by constraints that move (attachments during a trip) or by dampers and friction
changes it; with fixed ends, zeta_B = 0 and no RBRSD friction the total is a constant of the
motion.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import exudyn as exu

from ..model import kinematics as kin

__all__ = ["BalanceRopeEnergy", "balance_rope_energy"]


@dataclass(frozen=True)
class BalanceRopeEnergy:
    """Parts of the balance rope's mechanical energy [J] (module docstring)."""
    kinetic_translational: float
    kinetic_rotary: float
    gravity: float
    axial: float
    bending: float
    coupling_torsion: float

    @property
    def kinetic(self) -> float:
        return self.kinetic_translational + self.kinetic_rotary

    @property
    def strain(self) -> float:
        return self.axial + self.bending + self.coupling_torsion

    @property
    def potential(self) -> float:
        return self.strain + self.gravity

    @property
    def total(self) -> float:
        return self.kinetic + self.potential

    def as_dict(self) -> dict:
        """The six parts and kinetic, strain, potential, total."""
        return dict(asdict(self), kinetic=self.kinetic, strain=self.strain,
                    potential=self.potential, total=self.total)


def _uniform_parameter(mbs, objects, name):
    """The value of an ObjectANCFCable parameter, checked to be the same on every element
    (the energy below assumes one section along the rope, as add_balance_rope builds it)."""
    vals = np.array([float(mbs.GetObjectParameter(o, name)) for o in objects])
    if np.any(vals != vals[0]):
        raise ValueError(f"balance_rope_energy: the cable elements have different {name!r} "
                         f"({vals.min():g} .. {vals.max():g}); the energy needs one section")
    return float(vals[0])


def balance_rope_energy(mbs, items, q=None, q_t=None, configuration=None) -> BalanceRopeEnergy:
    """Energy parts of a balance rope in an assembled ``mbs`` (module docstring).

    Parameters
    ----------
    mbs : exudyn.MainSystem
        The assembled system holding the rope.
    items : BalanceRopeItems or HoistItems
        The rope (HoistItems: its balance rope).
    q : array_like, default None
        The global ODE2 displacement vector (None: the system's state in ``configuration``).
    q_t : array_like, default None
        The global ODE2 velocities (None: the system's state in ``configuration``).
    configuration : exudyn.ConfigurationType, default None
        The configuration q and q_t are read from when not given (None: Current).

    Returns
    -------
    BalanceRopeEnergy
        The parts [J] (module docstring: the equations, measures and quadrature).

    Raises
    ------
    ValueError
        When the cable elements differ in section parameters or use reduced integration.
    """
    br = getattr(items, "balance_rope", items)
    tc = br.coupling
    sd = mbs.systemData
    cfg = exu.ConfigurationType.Current if configuration is None else configuration
    if q is None:
        q = sd.GetODE2Coordinates(configuration=cfg)
    if q_t is None:
        q_t = sd.GetODE2Coordinates_t(configuration=cfg)
    ltg = br.ltg(mbs)
    qo = np.asarray(q, float)[ltg]                     # object-local displacements
    vo = np.asarray(q_t, float)[ltg]
    X = (qo + tc.ref)[tc.perm].reshape(-1, 8)          # absolute, exuhoist order
    V = vo[tc.perm].reshape(-1, 8)
    objs = br.cable.objects
    whole = not objs                     # the whole-rope object (add_balance_rope(element="kernel"))
    if whole:
        # its own section and the material lengths at the configuration's time (moving mesh)
        t = float(sd.GetTime(cfg))
        le = np.asarray(tc.rates(t).L, float)
        rho, EA, EI, eps0, f_ref = tc.rho, tc.Q_a, tc.EI, 0.0, 0.0
    else:
        le = np.asarray(br.element_lengths, float)
        rho = _uniform_parameter(mbs, objs, "massPerLength")
        EA = _uniform_parameter(mbs, objs, "axialStiffness")
        EI = _uniform_parameter(mbs, objs, "bendingStiffness")
        eps0 = _uniform_parameter(mbs, objs, "referenceAxialStrain")
        f_ref = _uniform_parameter(mbs, objs, "strainIsRelativeToReference")
        if int(mbs.GetObjectParameter(objs[0], "useReducedOrderIntegration")) != 0:
            raise ValueError("balance_rope_energy: the cable elements use reduced integration; "
                             "only useReducedOrderIntegration = 0 (5/3 Gauss points) is "
                             "implemented")

    def nodal(A):                                       # element nodal r-parts (ne, 4, 3)
        return np.stack([A[:-1, 0:3], A[:-1, 4:7], A[1:, 0:3], A[1:, 4:7]], axis=1)

    Xr, Vr = nodal(X), nodal(V)
    if whole and tc.motion is not None:
        # on the moving mesh the nodal rates are mesh rates: the material velocity field's
        T_tr = tc.kinetic_energy(qo, vo, t)
    else:
        # translational kinetic energy: exact (degree 6) with 4 Gauss points
        xi, wg = kin.gauss_legendre(4)
        rd = kin.hermite(le, xi)[0] @ Vr                # (ne, ng, 3)
        T_tr = 0.5 * rho * float(np.sum(le[:, None] * wg[None, :] * np.sum(rd * rd, axis=-1)))
    # rotary kinetic energy 1/2 v^T M_rot(q) v (Eq. 12, 22)
    T_rot = 0.0
    if tc.J_m != 0.0:
        M = tc.rotary_mass_matrix(qo)
        T_rot = 0.5 * float(vo @ (M @ vo))
    # gravity: potential of the cables' LoadMassProportional (consistent: int N rho g dx)
    loads = br.cable.loads
    if whole:
        gvec = np.array([0.0, -tc.g, 0.0])
    else:
        gvec = (np.asarray(mbs.GetLoadParameter(loads[0], "loadVector"), float) if loads
                else np.zeros(3))
    intN = np.stack([0.5 * le, le * le / 12.0, 0.5 * le, -le * le / 12.0], axis=1)   # int N dx
    V_g = -rho * float(np.einsum("ek,ekc,c->", intN, Xr, gvec))
    # axial and bending as ObjectANCFCable (CObjectANCFCable.cpp, ComputeODE2LHS)
    Rr = nodal(tc.ref[tc.perm].reshape(-1, 8)) if f_ref != 0.0 else None

    def field(npts):
        x, w = kin.gauss_legendre(npts)
        _, dN, ddN = kin.hermite(le, x)
        return w, dN @ Xr, ddN @ Xr, dN, ddN

    w5, a5, _, dN5, _ = field(5)
    eps_ref = eps0
    if Rr is not None:
        eps_ref = eps0 + f_ref * (np.linalg.norm(dN5 @ Rr, axis=-1) - 1.0)
    eps = np.linalg.norm(a5, axis=-1) - 1.0 - eps_ref
    U_ax = 0.5 * EA * float(np.sum(le[:, None] * w5[None, :] * eps * eps))
    w3, a3, c3, dN3, ddN3 = field(3)
    kap = np.cross(a3, c3) / np.sum(a3 * a3, axis=-1)[..., None]
    if Rr is not None:
        ar, cr = dN3 @ Rr, ddN3 @ Rr
        kap = kap - f_ref * np.cross(ar, cr) / np.sum(ar * ar, axis=-1)[..., None]
    U_b = 0.5 * EI * float(np.sum(le[:, None] * w3[None, :] * np.sum(kap * kap, axis=-1)))
    U_ct = tc.strain_energy(qo)
    return BalanceRopeEnergy(kinetic_translational=T_tr, kinetic_rotary=T_rot, gravity=V_g,
                             axial=U_ax, bending=U_b, coupling_torsion=U_ct)
