"""The parallel layer: the only code that touches MPI (``slabs``) or PETSc (``pressure_solver``).

=====================  =======================================================================
``slabs``              slabs along x, particle migration, ghost halos (one rank: no MPI at all)
``pressure_solver``    the global PPE as a PETSc AIJ matrix, KSP + BoomerAMG (METHOD.md §5.2);
                       it numbers the step's local rows globally
``profiling``          ``phase(name)``: each phase's own time, a PETSc log event under -log_view
=====================  =======================================================================
"""
