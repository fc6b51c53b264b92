"""Ropes from their construction: Q_a, Q_b, Q_c, Q_d, EI and rho by Costello's theory.

An engineer knows a rope by its construction (core, strands, wires, lay lengths and
directions, steel grade); the balance-rope model (MODEL.md s.4) needs the coefficients of its
strain energy per unit length

    1/2 [Q_a eps^2 + (Q_b + Q_c) eps tau + Q_d tau^2 + EI kappa^2]

and the mass per length rho. :func:`costello` derives them from a :class:`Construction`.

Theory (Costello, *Theory of Wire Rope*, 2nd ed. 1997, ch. 3 "simple straight strand" and its
strand-in-rope extension), linear, written here from Love's equations of a thin rod:

* Every helical element (a wire, or a strand treated as a rod) of a layer has lay angle alpha
  measured from the cross-section plane of the assembly it is laid round (90 deg = straight),
  helix radius r and lay length p = 2 pi r tan(alpha). Its frame follows the helix (Frenet
  frame); curvature kappa' = cos^2(alpha)/r about the binormal, torsion tau_w = sin(alpha)
  cos(alpha)/r. The assembly has axial strain eps and twist tau (rotation of its cross-section
  per unit length, right-handed about its axis).
* Kinematics (exact to first order): element strain xi = sin^2(a) eps + cos^2(a) dr/r
  + r sin(a) cos(a) tau; change of lay angle da = sin(a) cos(a) (eps - dr/r - r tan(a) tau)
  (so eps = xi + da cot(a), Costello's compatibility); changes of curvature and twist per
  deformed length dkappa' = -2 sin(a)cos(a) da/r - cos^2(a) dr/r^2,
  dtau_w = cos(2a) da/r - sin(a) cos(a) dr/r^2.
* Helix radius: the element rests on the layer below, r = R_below + R_element (or on its
  neighbours where they close first: r = R sqrt(1 + cot^2(pi/m)/sin^2(a)), the ellipse
  condition); dr follows the Poisson contraction of what it rests on, dr = dR_below + dR_element
  (a wire: dR = -nu R xi; a strand: the change of its outer radius from its own solution).
* Element loads: tension T and twisting moment H from the element's own axial-torsional law
  (a wire: T = E A xi, H = G J dtau_w; a strand: its own Costello matrix), bending moment
  G' = EI_el dkappa'. Equilibrium of the uniform helix (Love): N' = H kappa' - G' tau_w
  (shear along the binormal), line load from the layer below X = N' tau_w - T kappa'.
* Resultants per element on the assembly axis: F = T sin(a) + N' cos(a),
  M = H sin(a) + G' cos(a) + T r cos(a) - N' r sin(a); summed over the m elements of each
  layer, plus the core (E A eps, G J tau for a core wire; a core strand's own matrix; a fibre
  core carries nothing).

The result is the linear law

    F = Q_a eps + Q_b tau,      M = Q_c eps + Q_d tau

(Q_b "force per twist", Q_c "torque per strain", as in the scenario's BalanceRope). The model
uses only the symmetric part: both backends take Q_bc = (Q_b + Q_c)/2 (the energy above), so
the axial force is N = Q_a eps + Q_bc tau and the twisting moment M_t = Q_bc eps + Q_d tau.
Costello's theory is not the linearisation of an energy, so Q_b != Q_c: the Poisson
contraction of the radii (kinematic: the contact line load does work on it that no energy
holds) and the changes of the wires' curvature and twist taken per deformed length make the
matrix slightly unsymmetric. Taken per length of the unloaded wire (``measure="material"``,
dkappa' + xi kappa', dtau_w + xi tau_w: the energy-consistent linearisation, which gives Love's
helical spring exactly) and with nu = 0, it is symmetric (Maxwell-Betti).
:attr:`RopeStiffness.asymmetry` reports Q_b/Q_c - 1.

Sign convention (docs/CONVENTIONS.md): tau is the right-handed twist rate about the rope's
tangent (tau = n'.b of the model). A right-hand lay (direction = "right", Z) is a right-handed
helix: tension makes it unwind, so its coupling is positive (Q_b, Q_c > 0, as in the paper's
Table 1); a left-hand lay (S) flips the sign of its layer's coupling and leaves Q_a, Q_d and EI
unchanged. In a strand laid in a rope, the strand's own lay direction counts relative to the
rope's axis: regular (ordinary) lay, wires opposite to the strands, partly cancels the rope's
coupling; Lang's lay adds to it.

Assumptions: frictionless wires (no stick between wires in the axial-torsional law), small
strains and rotations (linear theory about the unloaded helices, which are stress-free:
preformed), circular wires, no contact deformation (no flattening at the contact lines),
every layer resting on the one below (or closed on its neighbours); a strand in a rope is a
rod whose frame follows its helix; a fibre core carries no load and keeps its diameter.

Bending stiffness, two bounds:
* wires slipping (lower): every element bends about its own axis. A helical element of
  bending stiffness EI_e and torsional stiffness GJ_e (a strand: with its tension free,
  D - B C / A) contributes m EI_e sin(a) / (1 + (EI_e/GJ_e - 1) cos^2(a)/2) (the
  moment-averaged compliance of the helix; for a wire EI/GJ - 1 = nu: Costello's
  2 sin(a)/(2 + nu cos^2(a)) factor).
* wires stuck (upper): plane sections stay plane and every wire is a fibre of a solid
  section: EI_slip + sum E A_w c_w^3 <y_w^2>, c_w the product of sin(alpha) along the wire's
  hierarchy (its direction cosine with the rope axis), <y_w^2> = sum r^2/2 over its helices.
EI = the slipping bound. The balance rope hangs in a slack loop: near the loop the tension is
a few kN and the radius of the bend about a metre, and inter-wire friction (proportional to the
tension) holds the wires together only up to curvatures far below that, so the wires slip.

Mass per length: density x wire area / (product of sin(alpha) along the wire), plus a fibre
core's density x its area when given.

Construction files (TOML, SI units: metres, pascals, kilograms, degrees for angles)::

    name = "..."                    # optional
    source = "..."                  # optional: where the construction comes from
    [material]
    E = 1.96e11                     # Pa
    nu = 0.3
    density = 7850.0                # kg/m^3
    [core]
    kind = "wire"                   # "wire" | "strand" | "fibre"
    diameter = 3.94e-3              # wire or fibre [m]; a fibre may give density [kg/m^3]
    # kind = "strand": [core.strand] with its own [core.strand.core] and
    # [[core.strand.layer]], or strand = "catalogue name"
    [[layer]]
    count = 6
    wire_diameter = 3.73e-3         # [m], or a list (alternating sizes), or a strand:
    # [layer.strand] ... / strand = "catalogue name"
    lay_angle = 78.0                # deg from the cross-section plane (90 = straight)
    # lay_length = 0.1              # [m], instead of lay_angle
    direction = "right"             # "right" | "left"

The catalogue ``exuhoist/model/data/ropes.toml`` holds named constructions, each with its source;
``costello("name")`` takes a catalogue name, ``costello("file.toml")`` a file.
"""
from __future__ import annotations

import difflib
import functools
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional

import numpy as np
from ..errors import ConstructionError
from ..files import input_file_problem

__all__ = ["Material", "Core", "Layer", "Strand", "Construction", "RopeStiffness",
           "ConstructionError", "costello", "load_construction", "catalogue", "catalogue_path"]

CORE_KINDS = ("wire", "strand", "fibre")
DIRECTIONS = ("right", "left")


# -- the construction -------------------------------------------------------------------------
@dataclass(frozen=True)
class Material:
    """Wire steel: Young's modulus E [Pa], Poisson's ratio nu [-], density [kg/m^3]."""
    E: float
    nu: float
    density: float

    @property
    def G(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))


@dataclass(frozen=True)
class Core:
    """The core: kind "wire" (diameter), "fibre" (diameter, optional density) or "strand"."""
    kind: str
    diameter: float = 0.0
    strand: Optional["Strand"] = None
    density: float = 0.0


@dataclass(frozen=True)
class Layer:
    """One layer: ``count`` elements (wires of ``wire_diameter``, one size or alternating sizes,
    or strands), laid at ``lay_angle`` [deg from the cross-section plane] or with
    ``lay_length`` [m], ``direction`` "right" or "left"."""
    count: int
    direction: str
    wire_diameter: tuple = ()
    strand: Optional["Strand"] = None
    lay_angle: Optional[float] = None
    lay_length: Optional[float] = None


@dataclass(frozen=True)
class Strand:
    """Geometry of a strand (or of a whole rope): a core and layers round it."""
    core: Core
    layers: tuple = ()


@dataclass(frozen=True)
class Construction:
    """A rope: material, core and layers (a strand's geometry), name and source."""
    material: Material
    core: Core
    layers: tuple = ()
    name: str = ""
    source: str = ""

    @property
    def strand(self) -> Strand:
        return Strand(self.core, self.layers)

    def to_toml(self, table: str = "") -> str:
        """The construction file (TOML) of this construction; ``table``: write it under that
        table name (a catalogue entry). :func:`load_construction` reads it back exactly."""
        pre = f"{_key(table)}." if table else ""
        lines = [f"[{_key(table)}]"] if table else []
        for k in ("name", "source"):
            if getattr(self, k):
                lines.append(f"{k} = {_toml_str(getattr(self, k))}")
        m = self.material
        lines += [f"[{pre}material]", f"E = {float(m.E)!r}", f"nu = {float(m.nu)!r}", f"density = {float(m.density)!r}"]
        lines += _strand_toml(self.strand, pre)
        return "\n".join(lines) + "\n"


def _toml_str(v: str) -> str:
    return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _key(name: str) -> str:
    bare = name.replace("-", "").replace("_", "").isalnum() and name.isascii()
    return name if bare else _toml_str(name)


def _strand_toml(st: Strand, pre: str) -> list:
    c = st.core
    lines = [f"[{pre}core]", f"kind = {_toml_str(c.kind)}"]
    if c.kind == "strand":
        lines += _strand_toml(c.strand, f"{pre}core.strand.")
    else:
        lines.append(f"diameter = {float(c.diameter)!r}")
        if c.kind == "fibre" and c.density:
            lines.append(f"density = {float(c.density)!r}")
    for lay in st.layers:
        lines += [f"[[{pre}layer]]", f"count = {lay.count}", f"direction = {_toml_str(lay.direction)}"]
        if lay.lay_angle is not None:
            lines.append(f"lay_angle = {float(lay.lay_angle)!r}")
        else:
            lines.append(f"lay_length = {float(lay.lay_length)!r}")
        if lay.strand is None:
            d = lay.wire_diameter
            lines.append(f"wire_diameter = {float(d[0])!r}" if len(d) == 1 else
                         f"wire_diameter = [{', '.join(repr(float(x)) for x in d)}]")
        else:
            lines += _strand_toml(lay.strand, f"{pre}layer.strand.")
    return lines


# -- the result -------------------------------------------------------------------------------
@dataclass(frozen=True)
class RopeStiffness:
    """Coefficients of the balance-rope model (MODEL.md s.4) from a construction.

    Q_a [N], Q_b, Q_c [N m], Q_d [N m^2], EI [N m^2] (the slipping bound), rho [kg/m],
    diameter [m]; EI_slip, EI_stick the two bending bounds; ``core`` and ``layers`` the
    intermediate quantities (per layer: lay angle, lay length, helix radius, contact, element
    strain per rope strain, line load, contributions to Q_a..Q_d, EI and rho; a strand's
    own layers under ``"strand"``)."""
    Q_a: float
    Q_b: float
    Q_c: float
    Q_d: float
    EI: float
    rho: float
    diameter: float
    EI_slip: float = float("nan")
    EI_stick: float = float("nan")
    name: str = ""
    source: str = ""
    core: dict = field(default_factory=dict, compare=False)
    layers: tuple = field(default=(), compare=False)

    @property
    def Q_bc(self) -> float:
        """The symmetric coupling (Q_b + Q_c)/2 the model uses."""
        return 0.5 * (self.Q_b + self.Q_c)

    @property
    def asymmetry(self) -> float:
        """Q_b / Q_c - 1 (Costello's theory is not reciprocal; the paper's Table 1: +3.0 %)."""
        return self.Q_b / self.Q_c - 1.0 if self.Q_c else float("nan")

    @property
    def torque_per_tension(self) -> float:
        """Torque per tension with both ends held against rotation, Q_c / Q_a [m]."""
        return self.Q_c / self.Q_a

    @property
    def twist_per_strain(self) -> float:
        """Twist rate per strain of a rope free to rotate (M = 0), -Q_c / Q_d [rad/m]."""
        return -self.Q_c / self.Q_d

    def coefficients(self) -> dict:
        """The balance-rope scenario fields {Q_a, Q_b, Q_c, Q_d, EI, rho}."""
        return dict(Q_a=self.Q_a, Q_b=self.Q_b, Q_c=self.Q_c, Q_d=self.Q_d, EI=self.EI,
                    rho=self.rho)

    def report(self) -> str:
        """The coefficients and the intermediate quantities as text (``exuhoist rope``)."""
        return _report(self)


# -- Costello's theory ------------------------------------------------------------------------
@dataclass(frozen=True)
class _Rod:
    """A straight element seen on its own axis: K = [[A, B], [C, D]] maps (strain, twist) to
    (tension, twisting moment); EI its slipping bending stiffness; R its outer radius; dR the
    change of R per (strain, twist); mass per length of its axis; the wires' (E A, direction
    cosine, mean square distance from the axis) for the stuck bound."""
    K: np.ndarray
    EI: float
    R: float
    dR: np.ndarray
    mass: float
    EA_w: np.ndarray
    c_w: np.ndarray
    y2_w: np.ndarray

    def mirrored(self) -> "_Rod":
        """The same rod seen in a mirror (the other lay direction): coupling and the twist
        response of the radius change sign."""
        S = np.diag([1.0, -1.0])
        return replace(self, K=S @ self.K @ S, dR=self.dR * np.array([1.0, -1.0]))


def _wire_rod(d, mat: Material, poisson: bool) -> _Rod:
    R = 0.5 * d
    A, I = math.pi * R**2, math.pi * R**4 / 4.0
    return _Rod(K=np.diag([mat.E * A, mat.G * 2.0 * I]), EI=mat.E * I, R=R,
                dR=np.array([-mat.nu * R if poisson else 0.0, 0.0]), mass=mat.density * A,
                EA_w=np.array([mat.E * A]), c_w=np.ones(1), y2_w=np.zeros(1))


def _lay_geometry(m, R_el, R_below, lay_angle, lay_length):
    """(alpha [rad], helix radius r, contact "below" | "neighbours") of a layer of m elements of
    radius R_el resting on radius R_below, from the lay angle [deg] or the lay length [m]."""
    r_core = R_below + R_el

    def r_nb(alpha):        # ellipse condition: the m elements close on each other
        if m < 2:
            return 0.0
        cot = 1.0 / math.tan(math.pi / m)
        return R_el * math.sqrt(1.0 + cot * cot / math.sin(alpha) ** 2)

    if lay_angle is not None:
        alpha = math.radians(lay_angle)
        r = max(r_core, r_nb(alpha))
    else:
        def alpha_of(r):
            return math.atan2(lay_length, 2.0 * math.pi * r)
        if r_nb(alpha_of(r_core)) <= r_core:
            r = r_core
        else:           # r - r_nb(alpha(r)) increases with r: one root above r_core
            lo, hi = r_core, 2.0 * r_core
            while hi - r_nb(alpha_of(hi)) <= 0.0:
                hi *= 2.0
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if mid - r_nb(alpha_of(mid)) > 0.0:
                    hi = mid
                else:
                    lo = mid
            r = hi
        alpha = alpha_of(r)
    contact = "neighbours" if r > r_core * (1.0 + 1e-12) else "below"
    return alpha, r, contact


def _helical_layer(rod: _Rod, m, alpha, r, hand, dR_below, contact, bending=True,
                   twisting=True, measure="costello"):
    """Costello's linear equations for m helical elements ``rod`` (its own frame) laid at
    (alpha, r) with handedness ``hand`` (+1 right, -1 left) on a support whose radius changes by
    ``dR_below`` per (eps, tau) of the assembly (right-handed tau). ``contact``: "below" (rests on
    the support), "neighbours" (closed ring: r scales with the element radius) or "free" (no
    support: line load X = 0, a helical spring). ``measure``: "costello" (changes of curvature
    and twist of the deformed helix, per deformed length) or "material" (per length of the
    unloaded element: + xi kappa', + xi tau_w; the energy-consistent linearisation).

    Returns the layer's 2x2 contribution [[F_eps, F_tau], [M_eps, M_tau]] to the assembly's
    law (right-handed twist) and the per-unit-(eps, tau) element responses: strain xi, twist
    tau_e, lay angle change, radius change, line load X and the outer-radius change.
    """
    h = float(hand)
    S = np.diag([1.0, h])                       # local (mirrored for a left lay) <-> assembly
    el = rod if h > 0 else rod.mirrored()
    A, B, C, D = el.K[0, 0], el.K[0, 1], el.K[1, 0], el.K[1, 1]
    s, c = math.sin(alpha), math.cos(alpha)
    k0, t0 = c * c / r, s * c / r               # reference curvature (binormal) and torsion
    EI = el.EI if bending else 0.0
    mat_k, mat_t = (k0, t0) if measure == "material" else (0.0, 0.0)
    # unknowns u = (xi, d_alpha, d_r, tau_e) for the loads (eps, tau_local) = columns of N
    M = np.zeros((4, 4))
    N = np.zeros((4, 2))
    M[0] = (1.0, 0.0, -c * c / r, 0.0)
    N[0] = (s * s, r * s * c)
    M[1] = (0.0, 1.0, s * c / r, 0.0)
    N[1] = (s * c, -r * s * s)
    if contact == "below":
        M[2] = (-el.dR[0], 0.0, 1.0, -el.dR[1])
        N[2] = dR_below @ S
    elif contact == "neighbours":
        k = r / el.R
        M[2] = (-k * el.dR[0], 0.0, 1.0, -k * el.dR[1])
    elif contact == "free":                     # X = N' tau_w - T kappa' = 0
        Hx, Ht = (C, D) if twisting else (0.0, 0.0)
        M[2] = (Hx * k0 * t0 - A * k0 - EI * t0 * t0 * mat_k, EI * t0 * t0 * 2 * s * c / r,
                EI * t0 * t0 * c * c / r**2, Ht * k0 * t0 - B * k0)
    else:  # pragma: no cover - internal
        raise ValueError(contact)
    M[3] = (-mat_t, -math.cos(2 * alpha) / r, s * c / r**2, 1.0)
    U = np.linalg.solve(M, N)
    xi, da, dr, te = U
    dk = -2.0 * s * c / r * da - c * c / r**2 * dr + mat_k * xi
    T = A * xi + B * te
    H = (C * xi + D * te) if twisting else 0.0 * xi
    G = EI * dk
    Np = H * k0 - G * t0
    F = T * s + Np * c
    Mt = H * s + G * c + T * r * c - Np * r * s
    X = Np * t0 - T * k0
    K_layer = S @ (m * np.vstack([F, Mt])) @ S
    dR_out = (dr + el.dR[0] * xi + el.dR[1] * te) @ S
    return K_layer, dict(xi=xi @ S, tau_e=te @ S, d_alpha=da @ S, d_r=dr @ S, X=X @ S,
                         dR_out=dR_out)


def _slip_factor(rod: _Rod, alpha) -> float:
    """sin(a) / (1 + (EI/GJ - 1) cos^2(a)/2): a helical element's share of the slipping
    bending stiffness (GJ with the element's tension free)."""
    A, B, C, D = rod.K.ravel()
    GJ = D - B * C / A if A > 0 else D
    if rod.EI <= 0 or GJ <= 0:
        return 0.0
    c2 = math.cos(alpha) ** 2
    return math.sin(alpha) / (1.0 + (rod.EI / GJ - 1.0) * 0.5 * c2)


def _assemble(strand: Strand, mat: Material, poisson: bool, wire_moments: bool, measure: str):
    """The rod equivalent to a strand (core + layers) and the per-layer report."""
    core = strand.core
    if core.kind == "wire":
        rod = _wire_rod(core.diameter, mat, poisson)
        core_report = dict(kind="wire", diameter=core.diameter)
    elif core.kind == "fibre":
        R = 0.5 * core.diameter
        rod = _Rod(K=np.zeros((2, 2)), EI=0.0, R=R, dR=np.zeros(2),
                   mass=core.density * math.pi * R * R, EA_w=np.zeros(0), c_w=np.zeros(0),
                   y2_w=np.zeros(0))
        core_report = dict(kind="fibre", diameter=core.diameter, density=core.density)
    else:
        rod, sub = _assemble(core.strand, mat, poisson, wire_moments, measure)
        core_report = dict(kind="strand", diameter=2.0 * rod.R, strand=sub)
    core_report.update(Q_a=rod.K[0, 0], Q_b=rod.K[0, 1], Q_c=rod.K[1, 0], Q_d=rod.K[1, 1],
                       EI_slip=rod.EI, rho=rod.mass)
    K = rod.K.copy()
    EI, mass = rod.EI, rod.mass
    R_below, dR_below = rod.R, rod.dR.copy()
    EA_w, c_w, y2_w = [rod.EA_w], [rod.c_w], [rod.y2_w]
    layers = []
    for i, layer in enumerate(strand.layers):
        hand = 1.0 if layer.direction == "right" else -1.0
        if layer.strand is not None:
            el_rod, sub = _assemble(layer.strand, mat, poisson, wire_moments, measure)
            groups = [(layer.count, el_rod, "strand", sub)]
        else:
            n = len(layer.wire_diameter)
            groups = [(layer.count // n, _wire_rod(d, mat, poisson), f"wire {d * 1e3:g} mm", None)
                      for d in layer.wire_diameter]
        # alternating sizes share the lay length; a lay angle refers to the first size
        lay_length = layer.lay_length
        outer = (-1.0, None)
        # alternating sizes rest on the layer below (no closing condition between them)
        m_close = layer.count if len(groups) == 1 else 0
        for m, el_rod, what, sub in groups:
            if lay_length is None:
                alpha, r, contact = _lay_geometry(m_close, el_rod.R, R_below, layer.lay_angle,
                                                  None)
                if len(groups) > 1:
                    lay_length = 2.0 * math.pi * r * math.tan(alpha)
            else:
                alpha, r, contact = _lay_geometry(m_close, el_rod.R, R_below, None, lay_length)
            # a strand's own twisting moment comes from its wires' tensions: kept without
            # wire moments; its bending stiffness is the wires' and goes with them
            Kl, resp = _helical_layer(el_rod, m, alpha, r, hand, dR_below, contact,
                                      bending=wire_moments,
                                      twisting=wire_moments or sub is not None, measure=measure)
            EIl = m * el_rod.EI * _slip_factor(el_rod, alpha)
            massl = m * el_rod.mass / math.sin(alpha)
            K += Kl
            EI += EIl
            mass += massl
            EA_w.append(np.repeat(el_rod.EA_w, m))
            c_w.append(np.repeat(el_rod.c_w * math.sin(alpha), m))
            y2_w.append(np.repeat(el_rod.y2_w + 0.5 * r * r, m))
            rep = dict(layer=i + 1, count=m, element=what, direction=layer.direction,
                       lay_angle=math.degrees(alpha),
                       lay_length=2.0 * math.pi * r * math.tan(alpha),
                       helix_radius=r, element_radius=el_rod.R, contact=contact,
                       strain_per_strain=float(resp["xi"][0]),
                       twist_per_strain=float(resp["tau_e"][0]),
                       line_load_per_strain=float(resp["X"][0]),
                       Q_a=Kl[0, 0], Q_b=Kl[0, 1], Q_c=Kl[1, 0], Q_d=Kl[1, 1], EI_slip=EIl,
                       rho=massl)
            if sub is not None:
                rep["strand"] = sub
            layers.append(rep)
            R_out = r + el_rod.R
            if R_out > outer[0]:
                outer = (R_out, resp["dR_out"])
        R_below, dR_below = outer
    rod = _Rod(K=K, EI=EI, R=R_below, dR=np.asarray(dR_below, float), mass=mass,
               EA_w=np.concatenate(EA_w), c_w=np.concatenate(c_w), y2_w=np.concatenate(y2_w))
    return rod, dict(core=core_report, layers=tuple(layers))


def costello(construction, *, poisson: bool = True, wire_moments: bool = True,
             measure: str = "costello") -> RopeStiffness:
    """Q_a, Q_b, Q_c, Q_d, EI, rho and the diameter of a rope by Costello's linear theory.

    ``construction``: a :class:`Construction`, a path to a construction file (TOML), a
    catalogue name (``exuhoist/model/data/ropes.toml``) or a dict of the file's tables.
    ``poisson=False`` leaves out the Poisson contraction of the helix radii,
    ``wire_moments=False`` the elements' bending and twisting moments (tension-only theory):
    both for studies of the theory's parts; ``measure="material"`` takes the changes of
    the wires' curvature and twist per length of the unloaded wire (the energy-consistent
    linearisation, reciprocal when nu = 0) instead of Costello's per deformed length. The
    defaults are Costello's theory.
    Implements the theory of the module docstring; sign convention: tau right-handed about the
    rope's tangent, so a right-hand lay has positive coupling.
    """
    con = load_construction(construction)
    if measure not in ("costello", "material"):
        raise ValueError(f"measure = {measure!r}: allowed values are 'costello', 'material'")
    rod, rep = _assemble(con.strand, con.material, poisson, wire_moments, measure)
    EI_stick = rod.EI + float(np.sum(rod.EA_w * rod.c_w**3 * rod.y2_w))
    return RopeStiffness(Q_a=float(rod.K[0, 0]), Q_b=float(rod.K[0, 1]), Q_c=float(rod.K[1, 0]),
                         Q_d=float(rod.K[1, 1]), EI=float(rod.EI), rho=float(rod.mass),
                         diameter=2.0 * rod.R, EI_slip=float(rod.EI), EI_stick=EI_stick,
                         name=con.name, source=con.source, core=rep["core"],
                         layers=rep["layers"])


# -- reading constructions --------------------------------------------------------------------
def catalogue_path() -> Path:
    """The catalogue of named constructions shipped with exuhoist."""
    return Path(__file__).resolve().parent / "data" / "ropes.toml"


@functools.lru_cache(maxsize=1)
def _catalogue_tables() -> dict:
    from importlib import resources
    text = resources.files("exuhoist.model").joinpath("data/ropes.toml").read_text()
    return tomllib.loads(text)


def catalogue() -> dict:
    """{name: Construction} of the catalogue ``exuhoist/model/data/ropes.toml``."""
    return {name: _parse(tab, f"catalogue {name!r}", name) for name, tab in
            _catalogue_tables().items()}


def load_construction(x) -> Construction:
    """A :class:`Construction` from itself, a construction file, a catalogue name or a dict."""
    if isinstance(x, Construction):
        return x
    if isinstance(x, dict):
        return _parse(x, "construction", x.get("name", ""))
    if isinstance(x, (str, Path)):
        s = str(x)
        tables = _catalogue_tables()
        if isinstance(x, str) and s in tables:
            return _parse(tables[s], f"catalogue {s!r}", s)
        p = Path(s).expanduser()
        why = input_file_problem(p, 10_000_000)
        if why and why != "does not exist":          # a FIFO would block the read
            raise ConstructionError(f"rope construction file {str(p)!r} {why}")
        if why is None:
            try:
                data = tomllib.loads(p.read_bytes().decode("utf-8-sig"))
            except OSError as exc:
                raise ConstructionError(f"rope construction file {str(p)!r}: cannot read it "
                                        f"({exc.strerror or exc})") from None
            except UnicodeDecodeError as exc:
                raise ConstructionError(f"{p}: not a UTF-8 text file (byte {exc.start}); save "
                                        f"it as UTF-8") from None
            except tomllib.TOMLDecodeError as exc:
                raise ConstructionError(f"{p}: not valid TOML: {exc}") from None
            except RecursionError:
                raise ConstructionError(f"{p}: its tables nest too deeply for a rope "
                                        f"construction") from None
            return _parse(data, str(p), data.get("name", p.stem))
        close = difflib.get_close_matches(s, list(tables), n=1, cutoff=0.5)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConstructionError(f"rope construction {s!r}: neither a construction file nor a "
                                f"catalogue name{hint}; catalogue: {', '.join(tables)}")
    raise ConstructionError(f"rope construction: expected a Construction, a file path or a "
                            f"catalogue name, got {type(x).__name__}")


def _unknown(where, key, known):
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.5)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{where}{key}: unknown key{hint}; allowed: {', '.join(known)}"


def _number(tab, key, where, problems, *, required=True, lo=None, hi=None, lo_open=True,
            length=False):
    """A positive/ranged number from a table, or None (problem recorded)."""
    if key not in tab:
        if required:
            problems.append(f"{where}{key}: missing")
        return None
    v = tab[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        problems.append(f"{where}{key} = {v!r}: expected a number")
        return None
    v = float(v)
    if lo is not None and (v <= lo if lo_open else v < lo):
        problems.append(f"{where}{key} = {v!r}: must be {'>' if lo_open else '>='} {lo:g}")
        return None
    if hi is not None and v > hi:
        extra = " (lengths are in metres)" if length else ""
        problems.append(f"{where}{key} = {v!r}: must be <= {hi:g}{extra}")
        return None
    return v


MAX_LENGTH = 0.5            # m: no wire or core of a rope is larger (catches millimetres)


def _parse_strand(tab, where, problems, depth=0) -> Optional[Strand]:
    """core + layers of a strand table (material handled by the caller)."""
    if depth > 4:
        problems.append(f"{where}: strands nested too deep")
        return None
    core_tab = tab.get("core")
    core = None
    if not isinstance(core_tab, dict):
        problems.append(f"{where}core: missing table [core] (kind = \"wire\" | \"strand\" | "
                        f"\"fibre\")")
    else:
        core = _parse_core(core_tab, f"{where}core.", problems, depth)
    layers_tab = tab.get("layer", [])
    if isinstance(layers_tab, dict):
        layers_tab = [layers_tab]
    if not isinstance(layers_tab, list):
        problems.append(f"{where}layer: expected [[layer]] tables")
        layers_tab = []
    layers = []
    for i, lt in enumerate(layers_tab):
        lay = _parse_layer(lt, f"{where}layer[{i + 1}].", problems, depth)
        if lay is not None:
            layers.append(lay)
    if core is None or len(layers) != len(layers_tab):
        return None
    return Strand(core, tuple(layers))


def _strand_ref(v, where, problems, depth):
    if isinstance(v, str):
        tables = _catalogue_tables()
        if v not in tables:
            close = difflib.get_close_matches(v, list(tables), n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            problems.append(f"{where}strand = {v!r}: not a catalogue name{hint}")
            return None
        return _parse_strand(tables[v], f"{where}strand({v}).", problems, depth + 1)
    if not isinstance(v, dict):
        problems.append(f"{where}strand: expected a table or a catalogue name")
        return None
    extra = set(v) - {"core", "layer"}
    for k in sorted(extra):
        problems.append(_unknown(f"{where}strand.", k, ("core", "layer")))
    return _parse_strand(v, f"{where}strand.", problems, depth + 1)


def _parse_core(tab, where, problems, depth) -> Optional[Core]:
    known = ("kind", "diameter", "density", "strand")
    for k in tab:
        if k not in known:
            problems.append(_unknown(where, k, known))
    kind = tab.get("kind")
    if kind not in CORE_KINDS:
        problems.append(f"{where}kind = {kind!r}: allowed values are "
                        f"{', '.join(map(repr, CORE_KINDS))}")
        return None
    if kind == "strand":
        for k in ("diameter", "density"):
            if k in tab:
                problems.append(f"{where}{k}: not used by a strand core (its strand sets it)")
        if "strand" not in tab:
            problems.append(f"{where}strand: missing (a strand core needs [..core.strand] or "
                            f"strand = \"catalogue name\")")
            return None
        st = _strand_ref(tab["strand"], where, problems, depth)
        return None if st is None else Core("strand", strand=st)
    if "strand" in tab:
        problems.append(f"{where}strand: only for kind = \"strand\"")
    d = _number(tab, "diameter", where, problems, hi=MAX_LENGTH, length=True)
    rho = 0.0
    if kind == "fibre":
        rho = _number(tab, "density", where, problems, required=False, lo=0.0, lo_open=False)
        rho = 0.0 if rho is None else rho
    elif "density" in tab:
        problems.append(f"{where}density: a wire core has the material's density")
    return None if d is None else Core(kind, diameter=d, density=rho)


def _parse_layer(tab, where, problems, depth) -> Optional[Layer]:
    if not isinstance(tab, dict):
        problems.append(f"{where[:-1]}: expected a table")
        return None
    known = ("count", "wire_diameter", "strand", "lay_angle", "lay_length", "direction")
    for k in tab:
        if k not in known:
            problems.append(_unknown(where, k, known))
    n0 = len(problems)
    count = tab.get("count")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        problems.append(f"{where}count = {count!r}: expected a positive integer")
        count = None
    direction = tab.get("direction")
    if direction not in DIRECTIONS:
        problems.append(f"{where}direction = {direction!r}: allowed values are "
                        f"{', '.join(map(repr, DIRECTIONS))}")
    has_w, has_s = "wire_diameter" in tab, "strand" in tab
    wires, strand = (), None
    if has_w == has_s:
        problems.append(f"{where}wire_diameter / {where}strand: give exactly one of them")
    elif has_w:
        v = tab["wire_diameter"]
        vals = v if isinstance(v, list) else [v]
        ok = []
        for x in vals:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not x > 0 \
                    or not math.isfinite(x):
                problems.append(f"{where}wire_diameter = {v!r}: expected a positive number or "
                                f"a list of them [m]")
                break
            if x > MAX_LENGTH:
                problems.append(f"{where}wire_diameter = {v!r}: must be <= {MAX_LENGTH:g} "
                                f"(lengths are in metres)")
                break
            ok.append(float(x))
        else:
            if not ok:
                problems.append(f"{where}wire_diameter: empty list")
            elif count is not None and count % len(ok):
                problems.append(f"{where}wire_diameter: {len(ok)} sizes do not divide "
                                f"count = {count}")
            wires = tuple(ok)
    else:
        strand = _strand_ref(tab["strand"], where, problems, depth)
    has_a, has_l = "lay_angle" in tab, "lay_length" in tab
    angle = length = None
    if has_a == has_l:
        problems.append(f"{where}lay_angle / {where}lay_length: give exactly one of them")
    elif has_a:
        angle = _number(tab, "lay_angle", where, problems, lo=0.0, hi=90.0)
    else:
        length = _number(tab, "lay_length", where, problems, lo=0.0)
    if len(problems) > n0:
        return None
    return Layer(count=count, direction=direction, wire_diameter=wires, strand=strand,
                 lay_angle=angle, lay_length=length)


def _parse(data: dict, origin: str, name: str = "") -> Construction:
    """A Construction from the tables of a construction file; ConstructionError lists every
    problem, each naming its key."""
    problems = []
    known = ("name", "source", "description", "material", "core", "layer")
    for k in data:
        if k not in known:
            problems.append(_unknown("", k, known))
    mat = None
    mt = data.get("material")
    if not isinstance(mt, dict):
        problems.append("material: missing table [material] (E, nu, density)")
    else:
        for k in mt:
            if k not in ("E", "nu", "density"):
                problems.append(_unknown("material.", k, ("E", "nu", "density")))
        E = _number(mt, "E", "material.", problems, lo=0.0)
        nu = _number(mt, "nu", "material.", problems, lo=0.0, lo_open=False, hi=0.4999)
        rho = _number(mt, "density", "material.", problems, lo=0.0)
        if None not in (E, nu, rho):
            mat = Material(E, nu, rho)
    for k in ("name", "source", "description"):
        if k in data and not isinstance(data[k], str):
            problems.append(f"{k} = {data[k]!r}: expected a string")
    strand = _parse_strand(data, "", problems)
    if problems:
        msg = problems[0] if len(problems) == 1 else "\n  - " + "\n  - ".join(problems)
        raise ConstructionError(f"{origin}: invalid rope construction: {msg}")
    con = Construction(material=mat, core=strand.core, layers=strand.layers,
                       name=str(data.get("name", name) or name), source=str(data.get("source", "")))
    return con


# -- text output ------------------------------------------------------------------------------
def _fmt_contrib(d):
    return (f"Q_a {d['Q_a']:11.4e} N   Q_b {d['Q_b']:+11.4e} N m   Q_c {d['Q_c']:+11.4e} N m   "
            f"Q_d {d['Q_d']:10.4e} N m^2   EI {d['EI_slip']:9.4g} N m^2   rho {d['rho']:7.4g} kg/m")


def _report_layers(core, layers, indent):
    pad = " " * indent
    lines = [f"{pad}core: {core['kind']}, diameter {core['diameter'] * 1e3:.4g} mm"
             + (f", density {core['density']:g} kg/m^3" if core["kind"] == "fibre" else ""),
             f"{pad}  {_fmt_contrib(core)}"]
    if "strand" in core:
        lines.append(f"{pad}  the core strand:")
        lines += _report_layers(core["strand"]["core"], core["strand"]["layers"], indent + 4)
    on = {"below": "the layer below", "neighbours": "its neighbours"}
    for L in layers:
        lines.append(
            f"{pad}layer {L['layer']}: {L['count']} x {L['element']} ({L['direction']} lay), "
            f"lay angle {L['lay_angle']:.3f} deg, lay length {L['lay_length'] * 1e3:.4g} mm, "
            f"helix radius {L['helix_radius'] * 1e3:.4g} mm (rests on {on[L['contact']]})")
        lines.append(f"{pad}  element strain / rope strain {L['strain_per_strain']:.4f}, "
                     f"line load per strain {L['line_load_per_strain']:.4g} N/m")
        lines.append(f"{pad}  {_fmt_contrib(L)}")
        if "strand" in L:
            lines.append(f"{pad}  each strand:")
            lines += _report_layers(L["strand"]["core"], L["strand"]["layers"], indent + 4)
    return lines


def _report(rs: RopeStiffness) -> str:
    lines = [f"rope: {rs.name or '(unnamed)'}"]
    if rs.source:
        lines.append(f"source: {rs.source}")
    lines += [
        "coefficients (Costello's linear theory; tau right-handed about the tangent)",
        f"  Q_a  {rs.Q_a:12.5e} N        axial stiffness",
        f"  Q_b  {rs.Q_b:+12.5e} N m      force per twist",
        f"  Q_c  {rs.Q_c:+12.5e} N m      torque per strain",
        f"  Q_d  {rs.Q_d:12.5e} N m^2    torsional stiffness",
        f"  EI   {rs.EI:12.5g} N m^2    bending, wires slipping (stuck: {rs.EI_stick:.5g})",
        f"  rho  {rs.rho:12.5g} kg/m",
        f"  diameter {rs.diameter * 1e3:.4g} mm",
        f"  Q_b/Q_c - 1 = {100 * rs.asymmetry:+.2f} %; the model uses Q_bc = (Q_b+Q_c)/2 = "
        f"{rs.Q_bc:.5e} N m",
        f"  torque per tension (ends fixed) {rs.torque_per_tension * 1e3:.4g} N m/kN; "
        f"twist per strain (end free) {rs.twist_per_strain:.4g} rad/m",
        "intermediate quantities (contributions to the rope; strands in their own frame)",
    ]
    lines += _report_layers(rs.core, rs.layers, 2)
    return "\n".join(lines)
