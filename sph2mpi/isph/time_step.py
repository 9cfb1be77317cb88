"""The time step (METHOD.md §5.1).

``dt = min(C dx / max|v_hat|, c_nu dx^2 / (nu max(alpha^2 + s^2)), c_g sqrt(h / (alpha_max g)), dt_max)``
over the owned fluid particles (analysis velocities ``v_hat = J^T v``); ``dt_max`` when
``time.fixed_dt``. ``C, c_nu, c_g`` are ``time.cfl``, ``time.viscous`` and ``time.gravity_wave``.
"""

import numpy as np

from sph2mpi.core.particles import FLUID


def time_step(P, transform, dx, h, physics, time):
    """This rank's time step (the run takes the minimum over ranks)."""
    if time.fixed_dt:
        return time.dt_max
    n = P.n_owned
    f = P.kind[:n] == FLUID
    x, z = P.x[:n][f, 0], P.x[:n][f, 1]
    u, w = P.v[:n][f, 0], P.v[:n][f, 1]
    uh, wh = transform.velocity_to_analysis(x, z, u, w)
    vmax = float(np.sqrt(np.max(uh * uh + wh * wh, initial=0.0)))
    alpha = transform.alpha(x)
    s = transform.s(x, z)
    dt = time.dt_max
    if vmax > 0:
        dt = min(dt, time.cfl * dx / vmax)
    stretch = float(np.max(alpha * alpha + s * s, initial=1.0))
    if physics.nu > 0:
        dt = min(dt, time.viscous * dx * dx / (physics.nu * stretch))
    if physics.gravity > 0:
        dt = min(dt, time.gravity_wave * np.sqrt(h / (float(np.max(alpha, initial=1.0))
                                                      * physics.gravity)))
    return dt
