"""sph2mpi — MPI-parallel incompressible SPH with SPH(2) operators and vertical coordinate transforms.

Where the method lives (METHOD.md sections):

==================  ==========================================================================
``core``            kernels, neighbours, SPH operators (§2, §4), transforms (§3, §8), beds
``isph``            the step as named phases (§5), schemes (§2.6), shifting and stabilisation (§7)
``parallel``        slabs along x with MPI ghosts; the global PPE on PETSc (§5.2)
``scene``           initial particles (§6) and waves
``case``            the case file: schema, defaults, validation
``io``              frames, XDMF, gauges, probes, plots (§9.3)
``simulation``      the controller: a case made ready to run and its time loop
``__main__``        the command line ``python -m sph2mpi case.yaml [options] [PETSc options]``
==================  ==========================================================================

``core``, ``isph``, ``scene`` and ``io`` never import MPI or PETSc; only ``parallel`` does.
"""

__version__ = "0.1.0"
