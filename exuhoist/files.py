"""Files a run writes, safely: atomic writes and the run folder's lock; and the one check of
a file a user gives as input.

* **atomic files** (:func:`atomic_write`): every file is written to a temporary file with a
  unique name in the same folder, flushed to disk and moved onto its name with ``os.replace``;
  a reader sees the old file or the new one, never half of one, and two writers never share a
  temporary file;
* **one writer** (:func:`run_lock`): ``run.lock`` in the folder, held with ``flock`` for the
  whole run (the kernel releases it when the process dies, even by SIGKILL; a lock file left
  behind by a killed run is taken over, with the temporary files of a write it was killed in).
  It is re-entrant within one process, so the CLI and the ``simulate`` it calls share it.
* **strict JSON** (:func:`write_json`): every JSON file the project writes goes through one
  writer: NaN and infinities as ``null`` (RFC 8259 has no NaN; jq and browsers reject it),
  NumPy scalars and arrays as numbers and lists, and a ``units`` map beside the values;
* **input files** (:func:`input_file_problem`): a scenario, trip table or rope construction is
  read whole, so it must be a regular file of a bounded size: a FIFO would block the read
  forever, a device (``/dev/zero``) would never end.
"""
from __future__ import annotations

import functools
import inspect
import json
import os
import re
import socket
import stat
import sys
import time
import uuid
from contextlib import contextmanager
from pathlib import Path

from .errors import RunFolderError

__all__ = ["atomic_write", "atomic_write_text", "write_json", "json_text", "strict_json_data",
           "run_lock", "locked", "input_file_problem",
           "LOCK_NAME"]

LOCK_NAME = "run.lock"

# ------------------------------------------------------------------------------ lock


_held: dict[str, list] = {}        # real path of the lock file -> [fd, count]


def _lock_owner(lock_path) -> str:
    try:
        info = json.loads(Path(lock_path).read_text())
        since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(info["since"]))
        return f"pid {info['pid']} on {info['host']}, since {since}: {info['command']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "owner unknown"


@contextmanager
def run_lock(path):
    """Hold ``run.lock`` in the folder ``path`` for the block (RunFolderError when another
    process holds it). Re-entrant within one process; without ``fcntl`` (not a POSIX system)
    no lock is taken."""
    try:
        import fcntl
    except ImportError:                               # pragma: no cover - not POSIX
        yield
        return
    lock_path = Path(path) / LOCK_NAME
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunFolderError(f"cannot make the output folder {str(path)!r}: "
                             f"{exc.strerror or exc}") from None
    key = os.path.realpath(lock_path)
    if key in _held:
        _held[key][1] += 1
        try:
            yield
        finally:
            _held[key][1] -= 1
        return
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise RunFolderError(f"cannot make the lock file {str(lock_path)!r}: "
                                 f"{exc.strerror or exc}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise RunFolderError(f"output folder {str(path)!r} is in use by another exuhoist "
                                 f"run ({_lock_owner(lock_path)}); wait for it, or choose "
                                 f"another folder") from None
        try:                       # the file may have been removed by its last holder
            same = os.stat(lock_path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    for stale in Path(path).glob(".*.tmp"):        # of writers killed mid-write (atomic_write)
        if re.fullmatch(r"\..+\.\d+-[0-9a-f]{12}\.tmp", stale.name):
            try:
                stale.unlink()
            except OSError:
                pass
    info = dict(pid=os.getpid(), host=socket.gethostname(), since=time.time(),
                command=" ".join([Path(sys.argv[0]).name] + sys.argv[1:]) or "python")
    os.ftruncate(fd, 0)
    os.write(fd, json.dumps(info).encode())
    _held[key] = [fd, 1]
    try:
        yield
    finally:
        _held[key][1] -= 1
        if _held[key][1] == 0:
            del _held[key]
            try:
                os.unlink(lock_path)
            except OSError:
                pass
            os.close(fd)                             # releases the flock


def locked(arg: str = "out_dir"):
    """Decorator: hold run_lock(folder) for the call when the argument ``arg`` is a folder
    (not None)."""
    def deco(func):
        sig = inspect.signature(func)

        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            folder = sig.bind_partial(*args, **kwargs).arguments.get(arg)
            if folder is None:
                return func(*args, **kwargs)
            Path(folder).mkdir(parents=True, exist_ok=True)
            with run_lock(folder):
                return func(*args, **kwargs)
        return wrapper
    return deco


# ------------------------------------------------------------------------------ writes
def atomic_write(path, write):
    """Write ``path`` through ``write(fileobj)`` (binary) into a uniquely named temporary file
    in the same folder, flushed to disk, then moved onto ``path`` (os.replace). On any error the
    temporary file is removed and the old ``path`` (if any) is untouched; an OSError (a full
    disk, no permission) is raised again naming ``path``, whatever call raised it."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:12]}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)   # umask applies
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            tmp.unlink()
        except OSError:
            pass
        if isinstance(exc, OSError) and exc.errno is not None:
            raise OSError(exc.errno, exc.strerror or os.strerror(exc.errno), str(path)) from exc
        raise


def atomic_write_text(path, text: str):
    """atomic_write of a UTF-8 text."""
    atomic_write(path, lambda f: f.write(text.encode("utf-8")))


# ------------------------------------------------------------------------------ strict JSON
def strict_json_data(x):
    """``x`` as plain JSON data: NaN and +-inf as None, NumPy scalars and arrays as Python
    numbers and lists, tuples as lists, paths as strings, mapping keys as strings."""
    import math
    if isinstance(x, dict):
        return {str(k): strict_json_data(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [strict_json_data(v) for v in x]
    if isinstance(x, (str, bool)) or x is None:
        return x
    if isinstance(x, Path):
        return str(x)
    item = getattr(x, "tolist", None)            # NumPy scalars and arrays
    if item is not None and type(x).__module__ == "numpy":
        return strict_json_data(x.tolist())
    if isinstance(x, int):
        return int(x)
    if isinstance(x, float):
        return float(x) if math.isfinite(x) else None
    raise TypeError(f"not JSON data: {type(x).__name__}")


def json_text(data, units=None, indent=2) -> str:
    """Strict JSON text of ``data`` (strict_json_data; ``json.dumps(allow_nan=False)``), with
    ``units`` ({key: unit}) as its "units" entry when given.

    Parameters
    ----------
    data : dict or list
        The values.
    units : dict, default None
        {key of data: unit string} ("-" dimensionless); only with a dict ``data``.
    indent : int or None, default 2
        json.dumps's indent.

    Returns
    -------
    str

    Raises
    ------
    TypeError
        A value that is not JSON data, or units with a non-dict ``data``.
    """
    if units is not None:
        if not isinstance(data, dict):
            raise TypeError("units need a dict of values")
        data = {**data, "units": dict(units)}
    return json.dumps(strict_json_data(data), indent=indent, allow_nan=False)


def write_json(path, data, units=None, indent=2):
    """Write ``data`` as strict JSON (json_text) atomically (atomic_write); returns the path.

    Parameters
    ----------
    path : str or Path
        The file.
    data : dict or list
        The values.
    units : dict, default None
        {key: unit} written as the "units" entry.
    indent : int or None, default 2
        json.dumps's indent.

    Returns
    -------
    Path
    """
    atomic_write_text(path, json_text(data, units, indent) + "\n")
    return Path(path)


# ------------------------------------------------------------------------------ input files
_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def input_file_problem(path, max_bytes=None):
    """Why ``path`` cannot be read whole as an input file (None: it can): it does not exist,
    it is not a regular file (a folder, FIFO, device or socket, told by ``os.stat``, which
    never blocks), it is larger than ``max_bytes``, or the OS refuses it (its reason)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return "does not exist"
    except (OSError, ValueError) as exc:            # ValueError: a NUL in the path
        return f"is not a usable path ({getattr(exc, 'strerror', None) or exc})"
    if not stat.S_ISREG(st.st_mode):
        kind = next((name for test, name in _KINDS if test(st.st_mode)), "not a regular file")
        return f"is {kind}, not a regular file"
    if max_bytes is not None and st.st_size > max_bytes:
        return (f"is {st.st_size / 1e6:.4g} MB, more than such a file may have "
                f"({max_bytes / 1e6:g} MB)")
    return None
