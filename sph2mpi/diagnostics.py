"""Diagnostics: hydrostatic pressure error (seed eq. 27), water levels at gauges, volume, speed."""

import numpy as np
from scipy.spatial import cKDTree

from .particles import FLUID


def hydrostatic_error(P, transform, rho, gravity, level, dx):
    """Relative L2 pressure error over fluid particles (seed eq. 26-27, METHOD.md §6.2).

    Returns ``(e, e_offset_free)`` against ``p = rho g (level - z)`` and against
    ``rho g (level - dx/(2 alpha) - z)`` (p = 0 sits on particles dx/2 below the surface in
    analysis space, dx/(2 alpha) in real space).
    """
    f = P.kind[:P.n_owned] == FLUID
    x, z, p = P.x[:P.n_owned][f, 0], P.x[:P.n_owned][f, 1], P.p[:P.n_owned][f]
    exact = rho * gravity * (level - z)
    offset = rho * gravity * (level - dx / (2.0 * transform.alpha(x)) - z)
    return (float(np.linalg.norm(p - exact) / np.linalg.norm(exact)),
            float(np.linalg.norm(p - offset) / np.linalg.norm(offset)))


def water_levels(P, transform, gauges_x, dx, radius, min_neighbors=5):
    """Water level at each gauge x (METHOD.md §9.3, our choice):
    ``max{z_i : fluid, |x_i - x_G| <= dx, >= min_neighbors fluid neighbours} + dx/(2 alpha)``
    (neighbours counted in analysis space within ``radius``); nan where no particle qualifies."""
    f = P.kind[:P.n_owned] == FLUID
    x, z = P.x[:P.n_owned][f, 0], P.x[:P.n_owned][f, 1]
    out = np.full(len(gauges_x), np.nan)
    if x.size == 0:
        return out
    zh = transform.to_analysis(x, z)
    tree = cKDTree(np.column_stack((x, zh)))
    for k, xg in enumerate(gauges_x):        # a handful of gauges, not particles
        near = np.flatnonzero(np.abs(x - xg) <= dx)
        if near.size == 0:
            continue
        counts = tree.query_ball_point(np.column_stack((x[near], zh[near])), radius,
                                       return_length=True) - 1
        ok = near[counts >= min_neighbors]
        if ok.size:
            i = ok[np.argmax(z[ok])]
            out[k] = z[i] + dx / (2.0 * float(transform.alpha(x[i])))
    return out


def pressure_probes(P, transform, points, kernel, h, min_fill=0.1):
    """Fluid pressure at real points by Shepard kernel interpolation in analysis space:
    ``p(r) = sum_f V_f p_f w(r_hat_f - r_hat) / sum_f V_f w(r_hat_f - r_hat)`` over fluid
    particles (METHOD.md eq. 5, normalised); nan where ``sum_f V_f w < min_fill`` (about 1 inside
    the fluid, 1/2 on a wall or a flat surface), i.e. where the probe is out of the water."""
    f = P.kind[:P.n_owned] == FLUID
    x, z = P.x[:P.n_owned][f, 0], P.x[:P.n_owned][f, 1]
    out = np.full(len(points), np.nan)
    if x.size == 0 or len(points) == 0:
        return out
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    ph = np.column_stack((x, transform.to_analysis(x, z)))
    qh = np.column_stack((pts[:, 0], transform.to_analysis(pts[:, 0], pts[:, 1])))
    tree = cKDTree(ph)
    vol, p = P.vol[:P.n_owned][f], P.p[:P.n_owned][f]
    for k, idx in enumerate(tree.query_ball_point(qh, kernel.support_radius(h))):  # a few probes
        idx = np.asarray(idx, dtype=int)
        if idx.size == 0:
            continue
        w = vol[idx] * kernel.w(np.linalg.norm(ph[idx] - qh[k], axis=1), h)
        if w.sum() >= min_fill:
            out[k] = float(np.dot(w, p[idx]) / w.sum())
    return out


def fluid_volume(P, transform):
    """Real fluid area ``sum V_hat / alpha`` (METHOD.md §3.4)."""
    f = P.kind[:P.n_owned] == FLUID
    return float(np.sum(transform.volume_real(P.x[:P.n_owned][f, 0], P.vol[:P.n_owned][f])))


def max_speed(P):
    """Largest fluid speed |v| (real components)."""
    f = P.kind[:P.n_owned] == FLUID
    return float(np.sqrt(np.max(np.sum(P.v[:P.n_owned][f] ** 2, axis=1), initial=0.0)))
