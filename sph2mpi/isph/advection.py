"""Advection (METHOD.md §5 step 13): positions move in real space; analysis volumes follow alpha.

``particle_mass`` takes one of :data:`PARTICLE_MASSES`.
"""

import numpy as np

#: ``constant``: a particle's mass m is fixed, so V_hat = alpha(x) m / rho0 follows it (METHOD.md §8
#: item 2 (b)); ``analysis_volume``: V_hat is fixed
PARTICLE_MASSES = ("constant", "analysis_volume")


def move(P, v_adv, fluid, dt):
    """``x_i += dt v_adv_i`` for the owned fluid rows, in real space (``fluid``: owned rows)."""
    n = P.n_owned
    P.x[:n][fluid] += dt * v_adv[fluid]


def follow_alpha(P, alpha_before, fluid, transform):
    """Constant particle mass: ``V_hat_i *= alpha(x_new) / alpha(x_old)`` (METHOD.md §8 item 2 (b))."""
    n = P.n_owned
    P.vol[:n][fluid] *= (transform.alpha(P.x[:n, 0]) / alpha_before)[fluid]


def reflect(P, fluid, transform, x_min, x_max):
    """Safety net (METHOD.md §5 step 15): mirror owned fluid particles (mask ``fluid``) that
    crossed the analysis bed or a side wall back inside and reverse their normal velocity."""
    T = transform
    idx = np.flatnonzero(fluid)
    x, z = P.x[idx, 0], P.x[idx, 1]
    u, w = P.v[idx, 0], P.v[idx, 1]
    lo, hi = x < x_min, x > x_max
    x = np.where(lo, 2 * x_min - x, np.where(hi, 2 * x_max - x, x))
    u = np.where(lo | hi, -u, u)
    zh = T.to_analysis(x, z)
    uh, wh = T.velocity_to_analysis(x, z, u, w)
    below = zh < 0
    zh = np.where(below, -zh, zh)
    wh = np.where(below, -wh, wh)
    z = T.to_real(x, zh)
    P.x[idx, 0], P.x[idx, 1] = x, z
    P.v[idx, 0], P.v[idx, 1] = T.velocity_to_real(x, z, uh, wh)
