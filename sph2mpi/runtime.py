"""Process-level tuning for the application entry points (``python -m sph2mpi``, ``bench/``).

Never called on import: a library must not change its host process behind its back.
"""

import ctypes
import ctypes.util
import os
import sys

_M_TRIM_THRESHOLD = -1
_M_MMAP_MAX = -4


def tune_malloc():
    """Keep large arrays on the heap so that each time step reuses the previous step's memory.

    glibc serves every allocation above its mmap threshold (at most 32 MB) with a fresh ``mmap``,
    so a per-step operator array of 4e5 particles x 27 neighbours (86 MB) is page-faulted anew
    every step. Measured with ``./run bench operators``: the neighbour + gradient1 + SPH(2) build
    costs 1.69 us/particle at 1e5 and 1.86 at 4e5 without this, 1.69 and 1.66 with it (time ratio
    4.45 -> 3.95 for 4x the particles). Sets ``M_MMAP_MAX = 0`` and a 2 GiB trim threshold;
    returns ``False`` (and changes nothing) where glibc's ``mallopt`` is not available.

    Debian's libsuperlu_dist, which PETSc loads, sets ``M_MMAP_MAX = 0`` and
    ``M_TRIM_THRESHOLD = -1`` itself when it is loaded. Mapping the arrays of 64 MiB and more
    again (so that they go back to the system when freed) left the peak of the 945,218-particle
    step bench at 2.60-2.62 kB per particle (2.58-2.70 on the heap) and made the step slower
    (5.43 and 8.16 against 4.79 and 4.63 us per particle-step; docs/performance.md).
    """
    name = ctypes.util.find_library("c")
    if not name:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    ok = mallopt(_M_MMAP_MAX, 0) == 1
    ok &= mallopt(_M_TRIM_THRESHOLD, 2 ** 31 - 1) == 1
    return bool(ok)


BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_threaded_blas():
    """One BLAS thread per process (MPI ranks already use the cores): sets the thread-count
    variables that are not set already, which works only before numpy is first imported; returns
    whether it could. A multithreaded OpenBLAS keeps its worker threads spinning after each small
    dense product and takes the cores from the rank's own work and from hypre (a CADAM step,
    one process: 0.44 s with the default threads, 0.26 s with one, measured while the CPU was shared;
    ``./run`` sets the same variables)."""
    if "numpy" in sys.modules:
        return False
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    return True
