"""The correction (METHOD.md §5 steps 9-10, seed eq. 4): ``v^{N+1}_i = v*_i - dt/rho grad p_i``.

The pressure gradient is the scheme's (:meth:`~sph2mpi.isph.schemes.StepOperators.pressure_gradient`);
only fluid rows move, the returned array has zero dummy and ghost rows.
"""

import numpy as np


def correct(vstar, grad_p, fluid, rho, dt):
    """``(n_total, 2)`` corrected velocity; ``grad_p`` is ``(n_owned, 2)``."""
    n = len(grad_p)
    fo = fluid[:n]
    vnew = np.zeros_like(vstar)
    vnew[:n][fo] = vstar[:n][fo] - dt / rho * grad_p[fo]
    return vnew
