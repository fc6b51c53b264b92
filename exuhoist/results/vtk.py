"""A run for ParaView: a ``.pvd`` time series of VTK XML PolyData (``.vtp``) polylines.

Written by ``exuhoist export DIR --format vtk`` (export.py) into ``DIR/vtk/``:
``solution.pvd`` (the collection: one entry per output and part, ``timestep`` the time in
seconds) and per output ``<part>_<k>.vtp``. Parts (each a ParaView block, named):

``balance_rope``, ``balance_rope_1`` ...
    one polyline through the nodes of each balance rope of the set. Point data:
    ``displacement`` [m] the node's displacement since the first output (on the axially moving
    mesh and after a loop-following remesh the nodes are not material points), ``twist``
    [rad] (the paper's chart), ``arc_length`` [m] the node's material coordinate; where the
    run stored them (the first rope of a run's set, every rope of an equivalent set) also
    ``velocity`` [m/s], the velocity of the rope's material at the node (on the moving mesh:
    of the rope, not of the node), and the section forces recovered from the element
    equilibrium (results/sections.py): ``axial_force`` [N] (tension > 0), ``bending_moment``
    [N m] (magnitude), ``twisting_moment`` [N m], ``curvature`` [1/m], ``shear_force`` [N]
    (magnitude).
``hoisting_ropes``
    the left and the right hoisting rope, two vertical polylines from their sheave contact
    point (constant height per side) to their conveyance at the balance-rope attachment (the
    model's conveyance is a point: MODEL.md s.1), X = 0 and X = S_c. Point data:
    ``displacement`` [m], (0, -w, 0) with w the nodal displacement from the rigid hoisting
    motion (positive down).
``conveyances``
    a 1.5 m x 4 m outline above each attachment (a drawing size, as exuhoist render's).
    Point data: ``displacement`` (0, -q_C, 0) [m], ``acceleration`` (0, a, 0) [m/s^2].

Every file carries the time as the field ``TimeValue`` [s]. The XML is written here (VTK's
XML formats are documented and stable, and the package then needs no VTK install); arrays are
base64 "binary" with a UInt64 header, little-endian Float64 / Int64, which the VTK readers
(ParaView, vtkXMLPolyDataReader) read exactly.
"""
from __future__ import annotations

import base64
from pathlib import Path

import numpy as np

__all__ = ["write_vtk", "PVD_NAME", "CONVEYANCE_SIZE", "ROPE_FIELDS"]

PVD_NAME = "solution.pvd"
CONVEYANCE_SIZE = (1.5, 4.0)        # drawn width and height of a conveyance [m]
#: point-data arrays of the first balance rope from the Solution's history, with their units
ROPE_FIELDS = {"velocity": "m/s", "axial_force": "N", "bending_moment": "N m",
               "twisting_moment": "N m", "curvature": "1/m", "shear_force": "N"}


def _b64(a) -> str:
    """The VTK 'binary' encoding of array a: base64 of a UInt64 byte count and the raw bytes."""
    raw = np.ascontiguousarray(a).astype(a.dtype.newbyteorder("<"), copy=False).tobytes()
    return base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")


def _array(name, a, ncomp=1, tuples=False):
    """A DataArray element (``tuples``: with NumberOfTuples, as field data needs)."""
    a = np.asarray(a)
    kind = "Float64" if a.dtype.kind == "f" else "Int64"
    a = a.astype(np.float64 if kind == "Float64" else np.int64)
    nt = f'NumberOfTuples="{a.size // ncomp}" ' if tuples else ""
    return (f'<DataArray type="{kind}" Name="{name}" NumberOfComponents="{ncomp}" {nt}'
            f'format="binary">{_b64(a.ravel())}</DataArray>')


def _polydata(points, lines, point_data, t):
    """The .vtp text of polylines (``lines``: lists of point indices) through ``points``
    (m, 3) with ``point_data`` {name: (m,) or (m, 3)} at time t [s]."""
    conn = np.concatenate([np.asarray(ln, np.int64) for ln in lines])
    offs = np.cumsum([len(ln) for ln in lines]).astype(np.int64)
    pd = "".join(_array(k, v, 1 if np.ndim(v) == 1 else np.shape(v)[1])
                 for k, v in point_data.items())
    return ('<?xml version="1.0"?>\n'
            '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt64">\n<PolyData>\n'
            f'<FieldData>{_array("TimeValue", np.array([t], float), tuples=True)}</FieldData>\n'
            f'<Piece NumberOfPoints="{len(points)}" NumberOfVerts="0" '
            f'NumberOfLines="{len(lines)}" NumberOfStrips="0" NumberOfPolys="0">\n'
            f'<PointData>{pd}</PointData>\n'
            f'<Points>{_array("Points", np.asarray(points, float), 3)}</Points>\n'
            f'<Lines>{_array("connectivity", conn)}{_array("offsets", offs)}</Lines>\n'
            '</Piece>\n</PolyData>\n</VTKFile>\n')


def _rope_parts(sol):
    """[(part name, points (nt, n, 3), point data {name: (nt, n[, 3])})] of the balance ropes."""
    out = []
    for k, rope in enumerate(sol.balance_ropes):
        r = np.asarray(rope.r, float)
        nt, n = r.shape[:2]
        s = np.asarray(rope.s, float)
        data = {"displacement": r - r[:1], "twist": np.asarray(rope.phi, float),
                "arc_length": s if s.ndim == 2 else np.broadcast_to(s, (nt, n))}
        data.update({f: np.asarray(getattr(rope, f), float) for f in ROPE_FIELDS
                     if getattr(rope, f, None) is not None})
        out.append(("balance_rope" if k == 0 else f"balance_rope_{k}", r, data))
    return out


def _hoist_parts(sol):
    """The hoisting ropes' and the conveyances' parts (module docstring)."""
    from .analysis import conveyance_reference
    sc, t = sol.scenario, np.asarray(sol.t, float)
    s = np.asarray(sol.trip.s(t), float)
    q0 = conveyance_reference(sol)
    l = np.stack([sc.trip.l_left_0 - s, sc.trip.l_right_0 + s], 1)              # (nt, 2)
    top = np.array([sc.trip.l_left_0 + q0[0], sc.geometry.H + sc.trip.l_right_0 + q0[1]])
    x = np.array([0.0, sc.geometry.S_c])
    qc = np.asarray(sol.conveyance, float)
    parts = []
    if sol.hoisting_left is not None and sol.hoisting_right is not None:
        w = np.stack([np.asarray(sol.hoisting_left, float),
                      np.asarray(sol.hoisting_right, float)], 1)                 # (nt, 2, m)
        f = np.linspace(0.0, 1.0, w.shape[-1])
        P = np.zeros(w.shape + (3,))
        P[..., 0] = x[None, :, None]
        P[..., 1] = top[None, :, None] - (f[None, None, :] * l[:, :, None] + w)
        D = np.zeros_like(P)
        D[..., 1] = -w
        m = w.shape[-1]
        parts.append(("hoisting_ropes", P.reshape(len(t), 2 * m, 3),
                      {"displacement": D.reshape(len(t), 2 * m, 3)}, [range(m), range(m, 2 * m)]))
    att = np.stack([s - (qc[:, 0] - q0[0]), sc.geometry.H - s - (qc[:, 1] - q0[1])], 1)
    wc, hc = CONVEYANCE_SIZE
    box = np.array([[-wc / 2, 0], [wc / 2, 0], [wc / 2, hc], [-wc / 2, hc], [-wc / 2, 0]])
    P = np.zeros((len(t), 2, 5, 3))
    P[..., 0] = x[None, :, None] + box[None, None, :, 0]
    P[..., 1] = att[:, :, None] + box[None, None, :, 1]
    D = np.zeros_like(P)
    D[..., 1] = -qc[:, :, None]
    data = {"displacement": D.reshape(len(t), 10, 3)}
    if getattr(sol, "conveyance_acceleration", None) is not None:
        A = np.zeros_like(P)
        A[..., 1] = np.asarray(sol.conveyance_acceleration, float)[:, :, None]
        data["acceleration"] = A.reshape(len(t), 10, 3)
    parts.append(("conveyances", P.reshape(len(t), 10, 3), data, [range(5), range(5, 10)]))
    return parts


def write_vtk(sol, out_dir, every=1):
    """Write the run ``sol`` as a ParaView time series into the folder ``out_dir`` (module
    docstring).

    Parameters
    ----------
    sol : Solution
        A dynamic solution.
    out_dir : str or Path
        The folder (made if missing); its ``solution.pvd`` and ``.vtp`` files are replaced.
    every : int, default 1
        Write every ``every``-th output (and the last).

    Returns
    -------
    Path
        The ``.pvd`` file.

    Raises
    ------
    ValueError
        A static solution, or ``every`` < 1.
    """
    if getattr(sol, "kind", "") != "dynamic":
        raise ValueError("write_vtk writes the time series of a run, not a static solution")
    if int(every) != every or every < 1:
        raise ValueError(f"every = {every!r}: a whole number >= 1")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(sol.t, float)
    frames = sorted(set(range(0, t.size, int(every))) | {t.size - 1})
    parts = [(name, P, data, [range(P.shape[1])]) for name, P, data in _rope_parts(sol)]
    parts += _hoist_parts(sol)
    entries = []
    width = len(str(t.size - 1))
    for i in frames:
        for j, (name, P, data, lines) in enumerate(parts):
            fname = f"{name}_{i:0{width}d}.vtp"
            text = _polydata(P[i], [list(ln) for ln in lines],
                             {k: v[i] for k, v in data.items()}, t[i])
            (out / fname).write_text(text)
            entries.append(f'    <DataSet timestep="{float(t[i])!r}" group="" part="{j}" '
                           f'name="{name}" file="{fname}"/>')
    pvd = out / PVD_NAME
    tmp = pvd.with_name(pvd.name + ".tmp")
    tmp.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0" '
                   'byte_order="LittleEndian" header_type="UInt64">\n  <Collection>\n'
                   + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n")
    tmp.replace(pvd)
    return pvd
