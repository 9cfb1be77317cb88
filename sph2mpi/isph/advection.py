"""Advection (METHOD.md §5 step 13): positions move in real space; analysis volumes follow alpha.

``particle_mass`` takes one of :data:`PARTICLE_MASSES`.
"""

#: ``constant``: a particle's mass m is fixed, so V_hat = alpha(x) m / rho0 follows it (METHOD.md §8
#: item 2 (b)); ``analysis_volume``: V_hat is fixed
PARTICLE_MASSES = ("constant", "analysis_volume")
