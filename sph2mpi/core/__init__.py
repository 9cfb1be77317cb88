"""The numerical core: numpy and numba on one rank's owned + ghost particles, no MPI, no PETSc.

=================  ===========================================================================
``kernels``        smoothing kernels in analysis space (METHOD.md §4.1)
``neighbours``     neighbour lists in analysis space, CSR with the self entry (§4.2)
``operators``      every SPH operator as a sparse matrix on the neighbour pattern (§2, eqs. 5-15)
``particles``      one rank's particles as a struct of arrays (real-space positions, velocities)
``transforms``     ``z_hat = alpha(x) z + beta(x)``: Jacobian, gradient and Laplacian maps (§3, §8)
``bottoms``        bed profiles ``h(x)`` with ``h'`` and ``h''`` (§3.5, §9)
=================  ===========================================================================
"""
