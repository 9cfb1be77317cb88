"""The parallel layer: the only code that touches MPI (``slabs``) or PETSc (``pressure_solver``).

=====================  =======================================================================
``slabs``              slabs along x, particle migration, ghost halos (ARCHITECTURE.md)
``pressure_solver``    the global PPE as a PETSc AIJ matrix, KSP + BoomerAMG (METHOD.md §5.2)
=====================  =======================================================================
"""
