"""The free surface (METHOD.md §5 step 2, §6.2): which fluid particles carry the Dirichlet
condition of the PPE, and its value.

A fluid particle is on the surface when its position divergence ``div r_i < threshold`` (1.7 of
2 in 2D), a splash particle when ``div r_i < splash`` or it has fewer than ``min_neighbors``
neighbours; ``scan: true`` adds the cone scan of :func:`sph2mpi.core.operators.surface_scan`,
which may keep a candidate interior only when ``div r_i >= scan_min_div`` (1.5): a shore's
second row, un-flagged by the scan, has 1.64-1.70 (still 1:19.85 beach, dx = 1 cm), the surface
particles it confirms 1.02-1.50; below the floor a fluid particle seen in the cone (a splash
above a thin run-up tongue) hid the tongue's tip, whose interior PPE rows then blew up (breaking
run-up on the 1:19.85 beach, dx = 2 cm, -7.4e5 Pa at t = 3.13 s, measured).
``free_surface.pressure`` takes one of :data:`SURFACE_PRESSURES`.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from sph2mpi.core.operators import indicators, surface_scan
from sph2mpi.core.particles import padded

#: the Dirichlet value of a free-surface particle (:func:`surface_pressure`)
SURFACE_PRESSURES = ("zero", "half_cell", "half_particle", "dynamic")


def surface_pressure(transform, rho, gravity, dx, x, vol_hat, mode="half_cell", dynamic=None):
    """Dirichlet value of a free-surface particle (METHOD.md §6.2, §6.3), the hydrostatic pressure
    at the depth below the surface where the column-fitted layout puts the top particle:

    * ``half_cell``: ``p_i = rho0 g dx / (2 alpha(x_i))``, half a real lattice cell;
    * ``half_particle``: ``p_i = rho0 g (V_i / dx) / 2`` with ``V_i = V_hat_i / alpha(x_i)`` the
      particle's real volume (METHOD.md §3.4), half its own real height. On a full lattice
      (``V_hat = dx^2``) the two agree; in the one- and two-row columns of a shore only this one is
      the top particle's depth. With constant particle mass ``V_i`` is the particle's own, so a
      surface particle that moved to where alpha differs keeps the value of its original cell.
    * ``dynamic``: ``p_i = delta_i |grad p_i|``, the pressure at the particle's depth
      ``delta_i`` below a water surface that carries ``p = 0``, to first order in ``delta``.
      ``grad p`` is the previous step's first-order real gradient at the particle (exact for a
      linear field under either scheme); the surface is an isobar, so its normal is that of
      ``grad p``, and ``|grad p| = rho |g - a|`` with ``a`` the water's acceleration there.
      ``delta_i = V_i / (2 s_i)``: half the particle's real volume spread over ``s_i``, its
      spacing along the surface (:func:`spacing_along`, tangent normal to ``grad p``).
      ``dynamic = (|grad p|, s)``, the gradient's components and ``s`` averaged along the
      surface (:func:`surface_average`, the step's ``_dynamic_surface``). The spacing matters:
      under a wave's crest the water column stretches and the surface particles close up, so
      the top particle lies deeper below the surface than half a cell (a fixed ``delta`` makes
      sloshing slower, docs/waves.md). In still water on a lattice ``p_i`` is
      ``half_particle``'s value; in free fall it is 0.

    With ``p = 0`` (``zero``, the seed's condition) the pressure surface sits that depth below the
    water surface; under an x-dependent alpha (sigma, METHOD.md §8) the depth varies along x, the
    pressure surface tilts and drives a current (0.023 m/s after 1 s in
    cases/sigma_lake_at_rest.yaml)."""
    alpha = np.broadcast_to(transform.alpha(x), np.shape(x))
    if mode == "dynamic":
        grad, spacing = dynamic
        return (vol_hat / alpha) / (2.0 * spacing) * grad
    if mode == "half_particle":
        return rho * gravity * (vol_hat / alpha) / (2.0 * dx)
    return rho * gravity * dx / (2.0 * alpha)


@dataclass(frozen=True)
class Surface:
    """The free-surface flags of the owned rows and the number density of METHOD.md §4.1."""

    surface: np.ndarray          # (n_owned,) bool: Dirichlet rows
    splash: np.ndarray           # (n_owned,) bool: isolated fluid (no OPS, no Taylor terms)
    number_density: np.ndarray   # (n_owned,) sum_j V_j w_ij, self included

    def flags(self, n_total):
        """``(n_total, 2)`` int8 ``[surface, splash]`` with zero ghost rows, for a halo refresh."""
        return padded(np.column_stack((self.surface, self.splash)).astype(np.int8), n_total)


def detect(st, fluid, cfg, real_pos, transform):
    """Flag the owned fluid rows (``cfg`` is the case's ``free_surface`` section)."""
    n = st.nl.n_owned
    fo = fluid[:n]
    div_r, number_density = indicators(st)
    splash = fo & ((div_r < cfg.splash) | (st.nl.counts < cfg.min_neighbors))
    surface = fo & (div_r < cfg.threshold)
    if cfg.scan:
        xo, zo = real_pos[:n, 0], real_pos[:n, 1]
        surface = (splash | (surface & (div_r < cfg.scan_min_div))
                   | surface_scan(st, surface, fluid, real_pos, transform.s(xo, zo),
                                  transform.alpha(xo)))
    return Surface(surface, splash, number_density)


@njit(cache=True)
def _spacing_rows(indptr, indices, rows, x, on_surface, tx, tz, out):
    for k in range(rows.shape[0]):
        i = rows[k]
        right, left = np.inf, -np.inf
        d_right, d_left = np.inf, np.inf
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if j == i or not on_surface[j]:
                continue
            rx = x[j, 0] - x[i, 0]
            rz = x[j, 1] - x[i, 1]
            r = np.sqrt(rx * rx + rz * rz)
            a = rx * tx[k] + rz * tz[k]
            if abs(a) < 0.5 * r:
                continue                  # more than 60 degrees off the tangent
            if a > 0.0 and r < d_right:
                right, d_right = a, r
            elif a < 0.0 and r < d_left:
                left, d_left = a, r
        if np.isfinite(right) and np.isfinite(left):
            out[k] = 0.5 * (right - left)
        elif np.isfinite(right):
            out[k] = right
        elif np.isfinite(left):
            out[k] = -left
        else:
            out[k] = np.nan


def surface_spacing(nl, rows, x, on_surface, tangent, dx):
    """``s_i`` of the surface rows ``rows``: half the distance, along the unit ``tangent`` (one per
    row), between the nearest surface particles (``on_surface``, owned and ghost) on either side
    within 60 degrees of it (one side only: that distance; none: ``dx``), clipped to
    ``[dx/2, 2 dx]`` (real space, positions ``x``)."""
    out = np.empty(len(rows))
    _spacing_rows(nl.indptr, nl.indices, np.asarray(rows, dtype=np.int64), x,
                  np.asarray(on_surface, dtype=np.bool_), np.ascontiguousarray(tangent[:, 0]),
                  np.ascontiguousarray(tangent[:, 1]), out)
    return np.clip(np.where(np.isnan(out), dx, out), 0.5 * dx, 2.0 * dx)


def spacing_along(st, surface, on_surface, x, grad_p, dx):
    """``(n_owned,)`` spacing ``s_i`` of the ``dynamic`` surface pressure: :func:`surface_spacing`
    along the tangent normal to ``grad_p`` at the surface rows of ``surface``
    (:class:`Surface`), ``dx`` elsewhere."""
    n = st.nl.n_owned
    rows = np.flatnonzero(surface.surface & ~surface.splash)
    g = grad_p[rows]
    norm = np.hypot(g[:, 0], g[:, 1])
    flat = norm == 0.0
    tangent = np.column_stack((np.where(flat, 1.0, g[:, 1] / np.where(flat, 1.0, norm)),
                               np.where(flat, 0.0, -g[:, 0] / np.where(flat, 1.0, norm))))
    out = np.full(n, float(dx))
    out[rows] = surface_spacing(st.nl, rows, x, on_surface, tangent, dx)
    return out


def surface_average(st, interp, values, on_surface):
    """``(n_owned, ...)`` Shepard average of ``values`` (``(n_total, ...)``, owned and ghost rows)
    over each row and its neighbours on the surface (``on_surface``):
    ``sum_j V_j w_ij f_j / sum_j V_j w_ij``, self included (``interp``: the step's ``V_j w_ij``
    without self). It smooths the ``dynamic`` gradient and spacing along the surface over the
    kernel's reach (a wave's strain varies over a wavelength, the particles' disorder over a
    spacing)."""
    n = st.nl.n_owned
    values = np.asarray(values, dtype=float)
    shape = (n,) + (1,) * (values.ndim - 1)
    w_self = (st.kernel.w(0.0, st.h) * st.vol[:n]).reshape(shape)
    m = np.asarray(on_surface, dtype=float).reshape((-1,) + (1,) * (values.ndim - 1))
    return (w_self * values[:n] + interp @ (m * values)) / (w_self + interp @ m)
