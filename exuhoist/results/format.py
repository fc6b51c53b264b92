"""The solution file: the ``.npz`` layout written by Solution.save and read by solution.load
(the table of keys: results/solution.py), its format version and the package versions it
records. Knows the Solution only by its attributes."""
from __future__ import annotations

import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

from ..errors import SolutionFileError

__all__ = ["FORMAT_VERSION", "ROPE_FIELDS", "versions", "write", "entries", "read_npz",
           "read_member", "member_problem", "run_solution_file", "CHANNELS", "REQUIRED",
           "MAX_DEFLATE_RATIO", "READ_ERRORS"]

FORMAT_VERSION = 3
"""Version of the ``.npz`` layout written by ``save`` (1: before the version key; 3: the
balance rope's velocities and its section forces recovered from the element equilibrium)."""

#: the balance-rope entries of a file (``balance_rope/<name>``, ``static/<name>``,
#: ``balance_ropes/k/<name>``): whichever of them the state or history holds
ROPE_FIELDS = ("s", "r", "phi", "q", "velocity", "axial_force", "bending_moment",
               "twisting_moment", "curvature", "shear_force")


def versions() -> dict:
    """{"exuhoist", "exudyn", "numpy"}: the installed versions (without importing exudyn)."""
    from importlib.metadata import PackageNotFoundError, version
    from .. import __version__      # the package's own, set before its subpackages load
    out = {"exuhoist": __version__, "numpy": np.__version__}
    try:
        out["exudyn"] = version("exudyn")
    except PackageNotFoundError:                    # pragma: no cover
        out["exudyn"] = "not installed"
    return out


def write(path, sol):
    """Write the Solution or StaticSolution ``sol`` to ``path`` atomically (files.atomic_write)."""
    path = Path(path)
    data = entries(sol, folder=path.parent)
    from ..files import atomic_write
    # a uniquely named temporary file, then os.replace: a crash never leaves half a file and
    # two writers never share a temporary file
    atomic_write(path, lambda f: np.savez_compressed(f, **data))


def entries(sol, folder=None) -> dict:
    """{key: array} of the file's entries (the table of keys: results/solution.py); ``folder``:
    the file's, a trip table in it named relative to it (Scenario.to_toml(relative_to=))."""
    data = {"kind": np.array(sol.kind), "backend": np.array(sol.backend),
            "scenario_toml": np.array(sol.scenario.to_toml(relative_to=folder))}
    br = sol.balance_rope
    for name in ROPE_FIELDS:
        v = getattr(br, name, None)
        if v is not None:
            data[f"balance_rope/{name}"] = np.asarray(v)
    for k, rope in enumerate(getattr(sol, "other_balance_ropes", None) or [], start=1):
        for name in ROPE_FIELDS:
            v = getattr(rope, name, None)
            if v is not None:
                data[f"balance_ropes/{k}/{name}"] = np.asarray(v)
    if sol.kind == "dynamic":
        for name in ("t", "conveyance", "end_twist_rate", "rbrsd_slip", "rbrsd_torque",
                     "hoisting_left", "hoisting_right"):
            v = getattr(sol, name)
            if v is not None:
                data[name] = np.asarray(v)
        st = getattr(sol, "static", None)
        if st is not None:
            for name in ROPE_FIELDS:
                v = getattr(st, name, None)
                if v is not None:
                    data[f"static/{name}"] = np.asarray(v)
    for k, v in sol.info.items():
        if isinstance(v, (int, float, str, bool)):
            data[f"info/{k}"] = np.array(v)
        elif isinstance(v, (list, tuple, np.ndarray)):
            a = np.asarray(v)
            if a.dtype.kind in "biuf":             # numeric lists (e.g. remesh times)
                data[f"info/{k}"] = a
    data.update(_format_data(sol))
    return data


REQUIRED = {"static": ("balance_rope/s", "balance_rope/r", "balance_rope/phi"),
             "dynamic": ("t", "conveyance", "end_twist_rate", "rbrsd_slip", "rbrsd_torque",
                         "balance_rope/s", "balance_rope/r", "balance_rope/phi")}


#: the most a deflated zip member expands (deflate's own limit is 1032:1), with room to spare
MAX_DEFLATE_RATIO = 1100

#: what reading a damaged archive can raise (zipfile: BadZipFile, NotImplementedError for an
#: unknown zip version or method, RuntimeError for an encrypted member; zlib and struct on
#: garbled bytes; UnicodeDecodeError on a garbled member name)
READ_ERRORS = (OSError, ValueError, EOFError, KeyError, IndexError, zipfile.BadZipFile,
               zlib.error, NotImplementedError, RuntimeError, struct.error, OverflowError,
               UnicodeDecodeError)


def _npy_header(f):
    """(shape, dtype, header bytes) of the .npy stream f (numpy's header readers); ValueError
    for any header they cannot read (a mangled header's literal raises SyntaxError or a
    tokenizer error inside numpy)."""
    import tokenize
    fmt = np.lib.format
    try:
        version = fmt.read_magic(f)
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, _, dtype = fmt.read_array_header_2_0(f)
        else:
            raise ValueError(f"an .npy header of version {version}")
    except (SyntaxError, tokenize.TokenError, TypeError, OverflowError, MemoryError) as exc:
        raise ValueError(f"an unreadable .npy header ({type(exc).__name__})") from None
    return shape, dtype, f.tell()


def member_problem(path):
    """Why the .npz archive ``path`` cannot hold what its headers claim (None: it can), found
    before any array is allocated: the members' compressed sizes against the file's size,
    each member's size against deflate's largest expansion of its compressed bytes, and each
    array's header (shape x itemsize) against its member's size (zipfile's file_size). A
    damaged file whose header claims 2^31 values is refused here instead of allocating 16 GiB."""
    from ..files import input_file_problem
    why = input_file_problem(path)
    if why:                                      # a FIFO would block the read
        return f"it {why}"
    size = Path(path).stat().st_size
    with zipfile.ZipFile(path) as zf:
        infos = zf.infolist()
        if sum(i.compress_size for i in infos) > size:
            return f"its members claim more bytes than the file's {size}"
        for info in infos:
            name = info.filename
            limit = (info.compress_size if info.compress_type == zipfile.ZIP_STORED
                     else MAX_DEFLATE_RATIO * info.compress_size + 4096)
            if info.file_size > limit:
                return (f"member {name} claims {info.file_size} bytes from "
                        f"{info.compress_size} stored")
            if not name.endswith(".npy"):
                continue
            with zf.open(info) as f:
                shape, dtype, head = _npy_header(f)
            count = 1
            for n in shape:
                count *= int(n)
            need = head + count * dtype.itemsize
            if need != info.file_size:
                return (f"the header of {name[:-4]} claims shape {tuple(shape)} of {dtype} "
                        f"({need} bytes), its member holds {info.file_size}")
    return None


def read_npz(path) -> dict:
    """All arrays of an .npz written by exuhoist; SolutionFileError when it cannot be read
    (also when its headers claim more than it holds: member_problem, checked before any
    array is allocated)."""
    path = Path(path)
    if path.is_dir():
        raise SolutionFileError(f"{path} is a folder, not a solution file")
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    from ..files import input_file_problem
    why = input_file_problem(path)
    if why:                                      # a FIFO would block the read
        raise SolutionFileError(f"{path} {why}")
    try:
        if zipfile.is_zipfile(path):
            why = member_problem(path)
            if why:
                raise SolutionFileError(f"{path}: damaged: {why}")
        else:
            with open(path, "rb") as f:
                if f.read(6) == b"\x93NUMPY":
                    raise ValueError("a single .npy array, not an .npz archive")
        z = np.load(path, allow_pickle=False)
        if not hasattr(z, "files"):
            raise ValueError("a single .npy array, not an .npz archive")
        with z:
            return {k: z[k] for k in z.files}
    except SolutionFileError:
        raise
    except READ_ERRORS as exc:
        if isinstance(exc, OSError) and exc.errno is not None:
            raise SolutionFileError(f"{path}: cannot read it ({exc.strerror})") from None
        if path.stat().st_size == 0:
            raise SolutionFileError(f"{path}: an empty file, not an exuhoist result") from None
        why = str(exc).split(". ")[0].strip() or type(exc).__name__
        raise SolutionFileError(f"{path}: not a readable exuhoist file (truncated, or not written "
                                f"by exuhoist: {why})") from None


def read_member(path, name):
    """One array of the .npz archive ``path`` (read alone, after ``member_problem``: a header
    that claims more than the file holds raises ValueError before any allocation); KeyError
    when the archive has no such member."""
    why = member_problem(path)
    if why:
        raise ValueError(f"{path}: damaged: {why}")
    with np.load(path, allow_pickle=False) as z:
        return z[name]


def run_solution_file(path) -> Path:
    """The solution file of a run folder (solution.npz, else solution.partial.npz, else the
    exported solution.nc), or ``path`` itself when it is a file; FileNotFoundError naming what
    is missing."""
    p = Path(path)
    if p.is_dir():
        for name in ("solution.npz", "solution.partial.npz", "solution.nc"):
            if (p / name).exists():
                return p / name
        raise FileNotFoundError(f"{path}: no solution.npz, solution.partial.npz or solution.nc")
    if not p.exists():
        raise FileNotFoundError(f"{path}: no such run folder or solution file")
    return p


CHANNELS = ("sheave_tension", "conveyance_tension", "conveyance_acceleration", "attachment_force",
             "rope_sheave_tension", "rope_conveyance_tension")


def _format_data(sol) -> dict:
    """The npz entries of format 2: version keys, the engineer's channels, the trip."""
    data = {"format_version": np.array(FORMAT_VERSION)}
    for k, v in (getattr(sol, "versions", None) or versions()).items():
        data[f"versions/{k}"] = np.array(str(v))
    if sol.kind == "dynamic":
        for name in CHANNELS:
            v = getattr(sol, name, None)
            if v is not None:
                data[name] = np.asarray(v, float)
        if getattr(sol, "trip", None) is not None and hasattr(sol.trip, "to_arrays"):
            data.update({f"trip/{k}": v for k, v in sol.trip.to_arrays().items()})
    return data
