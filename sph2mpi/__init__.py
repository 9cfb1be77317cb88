"""sph2mpi — MPI-parallel incompressible SPH with SPH(2) operators and vertical coordinate transforms.

The numerical core (``kernels``, ``neighbors``, ``operators``, ``transforms``, ``bottoms``) works on
plain numpy arrays of one rank's owned + ghost particles and never imports MPI or PETSc.
"""

__version__ = "0.1.0"
