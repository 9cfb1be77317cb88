"""The predictor (METHOD.md §5 steps 4-5, seed eq. 2): viscosity and gravity without pressure.

``v*_i = v_i + dt (nu lap v_i + g)`` on the fluid rows, with ``lap`` the scheme's Laplacian and the
dummies carrying the no-slip velocity (:meth:`~sph2mpi.isph.boundaries.Dummies.no_slip`); the
dummy rows keep ``v`` (their source velocity is set by ``Dummies.source`` after a refresh).
"""

import numpy as np


def predict(v, lap, v_wall, fluid, nu, gravity, dt):
    """``v*`` (n_total, 2); ``v_wall``: ``v`` with no-slip dummies, refreshed on the ghosts."""
    n = lap.shape[0]
    fo = fluid[:n]
    visc = nu * np.column_stack((lap @ v_wall[:, 0], lap @ v_wall[:, 1]))
    vstar = v.copy()
    vstar[:n][fo] = v[:n][fo] + dt * (visc[fo] + np.array([0.0, -gravity]))
    return vstar
