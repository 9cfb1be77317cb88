"""The free surface (METHOD.md §6.2): which fluid particles carry the Dirichlet condition, and its value.

``free_surface.pressure`` takes one of :data:`SURFACE_PRESSURES`.
"""

import numpy as np

#: the Dirichlet value of a free-surface particle (:func:`surface_pressure`)
SURFACE_PRESSURES = ("zero", "half_cell", "half_particle")

def surface_pressure(c, x, vol_hat, mode="half_cell"):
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
    alpha = np.broadcast_to(c.transform.alpha(x), np.shape(x))
    if mode == "half_particle":
        return c.rho * c.gravity * (vol_hat / alpha) / (2.0 * c.dx)
    return c.rho * c.gravity * c.dx / (2.0 * alpha)
