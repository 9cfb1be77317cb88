"""The communicator and everything that talks MPI (with ``ppe.py``, the only module importing mpi4py).

This issue's version: one object hands the communicator to whoever needs it. With one rank every
call is trivial; the slab decomposition (ghost exchange, migration, load balance) arrives with
issue 4, and until then a run on more ranks stops with a clear message instead of computing
the same answer N times.
"""


class Communicator:
    """A thin wrapper over an mpi4py communicator: rank, size, reductions."""

    def __init__(self, comm=None):
        if comm is None:
            from mpi4py import MPI
            comm = MPI.COMM_WORLD
        self.comm = comm
        self.rank = comm.Get_rank()
        self.size = comm.Get_size()

    @property
    def is_root(self):
        return self.rank == 0

    def max(self, value):
        """Global maximum of a scalar (collective)."""
        from mpi4py import MPI
        return self.comm.allreduce(value, op=MPI.MAX)

    def sum(self, value):
        """Global sum of a scalar (collective)."""
        from mpi4py import MPI
        return self.comm.allreduce(value, op=MPI.SUM)

    def require_serial(self):
        """Raise ``NotImplementedError`` on more than one rank (slabs: issue 4)."""
        if self.size > 1:
            raise NotImplementedError(
                f"running on {self.size} MPI ranks needs the slab decomposition, which is not "
                f"implemented yet; run with mpirun -n 1 (or without mpirun)")
