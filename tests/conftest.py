"""pytest configuration.

MPI tests carry ``@pytest.mark.mpi(nprocs=(2, 3))``. ``./run test`` runs the serial suite with
``-m "not mpi"`` and then the marked tests under ``mpirun -n 2`` and ``mpirun -n 3``; under mpirun a
test whose ``nprocs`` does not list the current communicator size is deselected (not skipped), so
every collected test asserts something.
"""

import os

import pytest


def _world_size():
    # Open MPI sets these in every rank it launches; avoid importing mpi4py in the serial run.
    for key in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"):
        if key in os.environ:
            return int(os.environ[key])
    return 1


def pytest_collection_modifyitems(config, items):
    size = _world_size()
    keep, drop = [], []
    for item in items:
        mark = item.get_closest_marker("mpi")
        nprocs = (1,) if mark is None else tuple(mark.kwargs.get("nprocs", (2,)))
        (keep if size in nprocs else drop).append(item)
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep


@pytest.fixture
def comm():
    """The MPI world communicator (only MPI tests use it)."""
    from mpi4py import MPI
    return MPI.COMM_WORLD
