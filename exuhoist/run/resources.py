"""What a run will need, estimated from its scenario before anything is allocated.

Memory of a run = a fixed part (the interpreter with NumPy, SciPy, Exudyn and the numba
kernels) + a part per balance-rope element (the Exudyn objects, the sparse Jacobian and its
LU factors, the torsion kernel's Gauss-point arrays, the static solve) + the stored outputs
(the balance rope's r, phi and s, the hoisting ropes' nodal w and the end values, one row per
output interval, held as lists, as the Solution's arrays and once more while a file is
compressed). The per-element figure is measured: the Exudyn backend's static solve and a short
run took 80, 101 and 141 MB above the imports for 175, 421 and 704 elements (0.085-0.14 MB per
element); PER_ELEMENT_BYTES is 0.2 MB to leave room. The NumPy reference stores the same
outputs and uses sparse matrices of the same pattern.

:func:`check_run` refuses (ResourceError, a ValueError) a run that would need more memory than
the machine has available, with the estimate and what to change.
"""
from __future__ import annotations

import math
from ..errors import ResourceError

__all__ = ["ResourceError", "run_memory", "output_bytes", "checkpoint_bytes", "disk_bytes",
           "available_memory", "check_run", "BASE_BYTES", "PER_ELEMENT_BYTES", "FIGURE_BYTES"]

#: interpreter, NumPy/SciPy, Exudyn, numba kernels (measured 120 MB after the imports)
BASE_BYTES = 200e6
#: per balance-rope element in the static solve and the run (measured 0.085-0.14 MB)
PER_ELEMENT_BYTES = 0.2e6


def _counts(scenario):
    from ..model.mesh import part_element_counts
    n = scenario.balance_rope.count
    n_el = sum(part_element_counts(scenario)) * n
    return n_el, n_el + n, 2 * scenario.hoisting_ropes.n_elements + 1


def output_bytes(scenario, t_end=None, output_interval=None) -> int:
    """Bytes of the stored outputs of a run (float64, uncompressed): per output the balance
    rope's r (3), phi, s, velocity (3) and the five recovered section forces per node, both
    hoisting ropes' nodal w, 8 end values."""
    _, n_nodes, n_rope = _counts(scenario)
    t_end = scenario.t_end if t_end is None else float(t_end)
    dt = scenario.output.interval if output_interval is None else float(output_interval)
    n_out = math.ceil(t_end / dt) + 1
    return int(8 * n_out * (13 * n_nodes + 2 * n_rope + 8))


def checkpoint_bytes(scenario) -> int:
    """Bytes of a checkpoint (float64, uncompressed): per coordinate of the hoist its position,
    velocity, acceleration and algorithmic acceleration; the split-mass bases (the rotary
    mass's CSR data, 192 values per element, and the hoisting ropes' band); the static state
    (15 values per node), the mesh and the moving mesh's gravity (11 per node); 64 kB of meta.
    (The paper hoist's: 1.0 MB, 0.52 MB compressed.)"""
    n_el, n_nodes, n_rope = _counts(scenario)
    n_coord = 8 * n_nodes + 2 * n_rope + 2
    return int(8 * (4 * n_coord + 192 * n_el + 2 * 5 * n_rope + 26 * n_nodes) + 64e3)


#: bytes of one figure of a run (PNG; the paper run's are 80-220 kB)
FIGURE_BYTES = 300e3


def disk_bytes(scenario, t_end=None, output_interval=None) -> int:
    """Bytes a run needs on its folder's disk at its peak: the outputs three times (the partial
    solution, its temporary copy while it is replaced, and the final solution written before
    the partial one goes; output_bytes, uncompressed), the checkpoint twice (it and its
    temporary copy), the figures (FIGURE_BYTES for each of runfolder.RESULT_NAMES) and 1 MB
    for the summary and the lock."""
    from .runfolder import RESULT_NAMES
    n_fig = sum(name.endswith(".png") for name in RESULT_NAMES)
    return int(3 * output_bytes(scenario, t_end, output_interval)
               + 2 * checkpoint_bytes(scenario) + FIGURE_BYTES * n_fig + 1e6)


def run_memory(scenario, t_end=None, output_interval=None, dynamic=True) -> int:
    """Estimated peak memory of a run in bytes (see the module docstring); ``dynamic=False``:
    a static solve (no outputs)."""
    n_el, _, _ = _counts(scenario)
    out = 3 * output_bytes(scenario, t_end, output_interval) if dynamic else 0
    return int(BASE_BYTES + PER_ELEMENT_BYTES * n_el + out)


def available_memory():
    """Bytes of memory available to a new allocation (Linux MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import os
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_run(scenario, t_end=None, output_interval=None, dynamic=True) -> int:
    """Refuse (ResourceError) a run whose estimated memory exceeds what is available; returns
    the estimate in bytes."""
    need = run_memory(scenario, t_end, output_interval, dynamic)
    have = available_memory()
    if have is not None and need > have:
        n_el, _, _ = _counts(scenario)
        what = (f"{n_el} balance-rope elements" + (
            f" and {output_bytes(scenario, t_end, output_interval) / 1e9:.2g} GB of outputs"
            if dynamic else ""))
        raise ResourceError(f"the {'run' if dynamic else 'static solve'} would need about "
                            f"{need / 1e9:.3g} GB of memory ({what}), {have / 1e9:.3g} GB are "
                            f"available: use coarser mesh.element_lengths"
                            + (", a longer output.interval or a shorter t_end" if dynamic else ""))
    return need
