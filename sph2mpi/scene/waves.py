"""Initial waves laid over a fluid region: surface elevation and velocity at t = 0.

A wave adds ``eta(x)`` to the region's still level and gives each fluid particle the wave's
velocity at its real position. Two kinds:

* ``standing``: :class:`StandingWave`, ``eta = H cos(2 pi (x - x0) / lambda)`` at rest, a standing
  wave at its largest elevation: linear sloshing in a tank of length ``lambda / 2`` (first mode,
  ``x0`` at a wall) whose period is ``2 pi / sqrt(g k tanh(k d))``, ``k = 2 pi / lambda``;
* ``solitary``: the solitary wave in its first-order Boussinesq (Rayleigh) form, the usual initial
  condition of run-up studies (Synolakis 1987, J. Fluid Mech. 185:523):

``eta = H sech^2(k (x - x0))``,  ``k = sqrt(3 H / (4 d^3))``,  ``c = sqrt(g (d + H))``

with the depth-uniform horizontal velocity ``u = c eta / (d + eta)`` (the volume flux of a wave of
permanent form, ``u (d + eta) = c eta``) and the vertical velocity from continuity over the bed
``h(x)``: ``w = u h' - (z - h) du/dx``. ``d`` is the still-water depth at ``x0``.
"""

from dataclasses import dataclass

import numpy as np

#: ``fluid[i].wave.kind``: no wave, :class:`SolitaryWave` or :class:`StandingWave`
WAVES = ("none", "solitary", "standing")


@dataclass(frozen=True)
class StandingWave:
    """A standing wave of amplitude ``H`` and wavelength ``wavelength`` at rest, a crest at ``x0``
    (module docstring); ``d`` is the still depth for :attr:`period`. ``direction`` anchors the
    ``displaced`` row layout (sph2mpi.scene.layout) at the region's end it points to."""

    H: float
    wavelength: float
    x0: float
    d: float
    direction: int = 1
    gravity: float = 9.81

    def __post_init__(self):
        if not (self.H > 0 and self.wavelength > 0 and self.d > 0):
            raise ValueError(f"standing wave needs height, wavelength and depth > 0, got H = "
                             f"{self.H!r}, wavelength = {self.wavelength!r}, d = {self.d!r}")

    @property
    def k(self):
        """Wave number ``2 pi / lambda``."""
        return 2.0 * np.pi / self.wavelength

    @property
    def period(self):
        """Linear period ``2 pi / sqrt(g k tanh(k d))``."""
        return float(2.0 * np.pi / np.sqrt(self.gravity * self.k * np.tanh(self.k * self.d)))

    def eta(self, x):
        """Surface elevation ``H cos(k (x - x0))`` above the still level."""
        return self.H * np.cos(self.k * (np.asarray(x, dtype=float) - self.x0))

    def velocity(self, x, z):
        """At rest: ``(0, 0)``."""
        zero = np.zeros(np.broadcast(np.asarray(x), np.asarray(z)).shape)
        return zero, zero.copy()


@dataclass(frozen=True)
class SolitaryWave:
    """First-order solitary wave of height ``H`` on still depth ``d``, crest at ``x0`` at t = 0,
    moving towards ``+x`` (``direction = 1``) or ``-x`` (``-1``) over the bed ``bottom`` (a
    :class:`sph2mpi.core.bottoms.Bottom`); see the module docstring."""

    H: float
    d: float
    x0: float
    bottom: object
    direction: int = 1
    gravity: float = 9.81

    def __post_init__(self):
        if not (self.H > 0 and self.d > 0):
            raise ValueError(f"solitary wave needs height > 0 and depth > 0, got H = {self.H!r}, "
                             f"d = {self.d!r}")
        if self.direction not in (1, -1):
            raise ValueError(f"solitary wave direction must be 1 or -1, got {self.direction!r}")

    @property
    def k(self):
        """Wave number ``k = sqrt(3 H / (4 d^3))``."""
        return float(np.sqrt(3.0 * self.H / (4.0 * self.d ** 3)))

    @property
    def celerity(self):
        """``c = sqrt(g (d + H))``."""
        return float(np.sqrt(self.gravity * (self.d + self.H)))

    def eta(self, x):
        """Surface elevation ``H sech^2(k (x - x0))`` above the still level."""
        return self.H / np.cosh(self.k * (np.asarray(x, dtype=float) - self.x0)) ** 2

    def velocity(self, x, z):
        """``(u, w)`` at real points: ``u = c eta/(d + eta)``, ``w = u h' - (z - h) du/dx``."""
        x = np.asarray(x, dtype=float)
        eta = self.eta(x)
        deta = -2.0 * self.k * eta * np.tanh(self.k * (x - self.x0))
        c = self.direction * self.celerity
        u = c * eta / (self.d + eta)
        du = c * self.d * deta / (self.d + eta) ** 2
        w = u * self.bottom.dh(x) - (np.asarray(z, dtype=float) - self.bottom.h(x)) * du
        return u, w
