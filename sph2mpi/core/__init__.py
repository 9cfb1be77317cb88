"""The numerical core: numpy and numba on one rank's owned + ghost particles, no MPI, no PETSc.

=================  ===========================================================================
``kernels``        smoothing kernels in analysis space (METHOD.md §4.1)
``neighbours``     neighbour lists in analysis space, CSR with the self entry (§4.2)
``operators``      every SPH operator as a sparse matrix on the neighbour pattern (§2, eqs. 5-15)
``operator_rows``  the numba loops that write the operators' weights, row by row
``particles``      one rank's particles as a struct of arrays (real-space positions, velocities)
``vertical_map``   ``z_hat = alpha(x) z + beta(x)``: Jacobian, gradient and Laplacian maps (§3);
                   the bed-fitted family ``alpha = a, beta = -a h(x)`` (§3.5, seed eqs. 23-25)
``sigma``          the sigma coordinate with its shoreline blend (§8)
``transforms``     the transforms by name (``make_transform``, the case's ``transform.kind``)
``bottoms``        bed profiles ``h(x)`` with ``h'`` and ``h''`` (§3.5, §9)
=================  ===========================================================================
"""
