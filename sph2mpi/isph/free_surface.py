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

from sph2mpi.core.operators import indicators, surface_scan
from sph2mpi.core.particles import padded

#: the Dirichlet value of a free-surface particle (:func:`surface_pressure`)
SURFACE_PRESSURES = ("zero", "half_cell", "half_particle")

def surface_pressure(transform, rho, gravity, dx, x, vol_hat, mode="half_cell"):
    """Dirichlet value of a free-surface particle (METHOD.md §6.2, §6.3), the hydrostatic pressure
    at the depth below the surface where the column-fitted layout puts the top particle:

    * ``half_cell``: ``p_i = rho0 g dx / (2 alpha(x_i))``, half a real lattice cell;
    * ``half_particle``: ``p_i = rho0 g (V_i / dx) / 2`` with ``V_i = V_hat_i / alpha(x_i)`` the
      particle's real volume (METHOD.md §3.4), half its own real height. On a full lattice
      (``V_hat = dx^2``) the two agree; in the one- and two-row columns of a shore only this one is
      the top particle's depth. With constant particle mass ``V_i`` is the particle's own, so a
      surface particle that moved to where alpha differs keeps the value of its original cell.

    With ``p = 0`` (``zero``, the seed's condition) the pressure surface sits that depth below the
    water surface; under an x-dependent alpha (sigma, METHOD.md §8) the depth varies along x, the
    pressure surface tilts and drives a current (0.023 m/s after 1 s in
    cases/sigma_lake_at_rest.yaml)."""
    alpha = np.broadcast_to(transform.alpha(x), np.shape(x))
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
