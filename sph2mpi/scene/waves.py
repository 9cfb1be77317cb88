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

``theory: third_order`` (:data:`SOLITARY_THEORIES`) gives the solitary wave to third order in
``eps = H/d`` (Grimshaw 1971, J. Fluid Mech. 46:611; Fenton 1972, J. Fluid Mech. 53:257), with
``S = sech(a (x - x0) / d)``, ``T = tanh(a (x - x0) / d)``:

``eta / d = eps S^2 - 3/4 eps^2 S^2 T^2 + eps^3 (5/8 S^2 T^2 - 101/80 S^4 T^2)``,
``a = sqrt(3 eps / 4) (1 - 5/8 eps + 71/128 eps^2)``,
``c^2 / (g d) = 1 + eps - eps^2 / 20 - 3/70 eps^3``,

and the horizontal velocity's series in ``Z = (z - h) / d`` (:meth:`SolitaryWave._u_series`). At
H/d = 0.3 the first-order wave is 16 % narrower than this one (``a``): released, it sheds a tail
and settles lower. The series' volume flux misses ``c eta`` by O(eps^4) (2.7 % at H/d = 0.3), so
each column's ``u`` is scaled to carry ``c eta`` exactly; then ``w = -dQ/dx`` at fixed ``z``, with
``Q(x, z)`` the flux between the bed and ``z``, satisfies continuity, the bed's and the moving
surface's kinematic conditions (``w = (u - c) eta'`` there). The theory is that of a flat bed;
over a sloping one ``Z`` and the scaling use the local depth, so ``u`` tends to ``c`` in thin
columns where the first-order form's ``c eta / (d + eta)`` divides by the depth at ``x0``.
"""

from dataclasses import dataclass

import numpy as np

#: ``fluid[i].wave.kind``: no wave, :class:`SolitaryWave` or :class:`StandingWave`
WAVES = ("none", "solitary", "standing")
#: ``fluid[i].wave.theory`` of a solitary wave: the first-order (default) or third-order form
SOLITARY_THEORIES = ("first_order", "third_order")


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
    theory: str = "first_order"

    def __post_init__(self):
        if self.theory not in SOLITARY_THEORIES:
            raise ValueError(f"solitary wave theory must be one of {SOLITARY_THEORIES}, got "
                             f"{self.theory!r}")
        if not (self.H > 0 and self.d > 0):
            raise ValueError(f"solitary wave needs height > 0 and depth > 0, got H = {self.H!r}, "
                             f"d = {self.d!r}")
        if self.direction not in (1, -1):
            raise ValueError(f"solitary wave direction must be 1 or -1, got {self.direction!r}")

    @property
    def _third(self):
        return self.theory == "third_order"

    @property
    def k(self):
        """Wave number ``k = sqrt(3 H / (4 d^3))`` (first order), ``a / d`` (third order)."""
        if not self._third:
            return float(np.sqrt(3.0 * self.H / (4.0 * self.d ** 3)))
        eps = self.H / self.d
        return float(np.sqrt(0.75 * eps) * (1.0 - 5.0 / 8.0 * eps + 71.0 / 128.0 * eps ** 2)
                     / self.d)

    @property
    def celerity(self):
        """``c = sqrt(g (d + H))`` (first order), ``sqrt(g d (1 + eps - eps^2/20 - 3 eps^3/70))``
        (third order)."""
        if self._third:
            eps = self.H / self.d
            return float(np.sqrt(self.gravity * self.d
                                 * (1.0 + eps - eps ** 2 / 20.0 - 3.0 / 70.0 * eps ** 3)))
        return float(np.sqrt(self.gravity * (self.d + self.H)))

    def eta(self, x):
        """Surface elevation above the still level (module docstring)."""
        arg = self.k * (np.asarray(x, dtype=float) - self.x0)
        if not self._third:
            return self.H / np.cosh(arg) ** 2
        s2 = 1.0 / np.cosh(arg) ** 2
        eps, t2 = self.H / self.d, np.tanh(arg) ** 2
        return self.d * (eps * s2 - 0.75 * eps ** 2 * s2 * t2
                         + eps ** 3 * (5.0 / 8.0 * s2 * t2 - 101.0 / 80.0 * s2 ** 2 * t2))

    def velocity(self, x, z):
        """``(u, w)`` at real points: ``u = c eta/(d + eta)``, ``w = u h' - (z - h) du/dx`` (first
        order); the flux-scaled third-order ``u`` and ``w = -dQ/dx`` (module docstring)."""
        x = np.asarray(x, dtype=float)
        if self._third:
            z = np.asarray(z, dtype=float)
            step = 1e-6 * self.d
            w = -(self._flux(x + step, z)[0] - self._flux(x - step, z)[0]) / (2.0 * step)
            return self._flux(x, z)[1], w
        eta = self.eta(x)
        deta = -2.0 * self.k * eta * np.tanh(self.k * (x - self.x0))
        c = self.direction * self.celerity
        u = c * eta / (self.d + eta)
        du = c * self.d * deta / (self.d + eta) ** 2
        w = u * self.bottom.dh(x) - (np.asarray(z, dtype=float) - self.bottom.h(x)) * du
        return u, w

    def _u_series(self, x):
        """The third-order ``u / sqrt(g d) = U0 + U2 Z^2 + U4 Z^4`` (Grimshaw 1971; Fenton 1972),
        ``Z = (z - h) / d``: the coefficients ``(U0, U2, U4)`` at ``x``."""
        eps = self.H / self.d
        s2 = 1.0 / np.cosh(self.k * (x - self.x0)) ** 2
        u0 = (eps * s2 - eps ** 2 * (-0.25 * s2 + s2 ** 2)
              - eps ** 3 * (19.0 / 40.0 * s2 + 0.2 * s2 ** 2 - 1.2 * s2 ** 3))
        u2 = (-eps ** 2 * (1.5 * s2 - 2.25 * s2 ** 2)
              - eps ** 3 * (-1.5 * s2 - 3.75 * s2 ** 2 + 7.5 * s2 ** 3))
        u4 = -eps ** 3 * (-3.0 / 8.0 * s2 + 45.0 / 16.0 * s2 ** 2 - 45.0 / 16.0 * s2 ** 3)
        return u0, u2, u4

    def _flux(self, x, z):
        """``(Q, u)``: the third-order flux ``Q(x, z)`` between the bed and ``z`` and the velocity
        ``u``, both scaled so that the column's flux is ``c eta`` (module docstring)."""
        h = self.bottom.h(x)
        u0, u2, u4 = self._u_series(x)

        def integral(Z):                     # int_0^Z (U0 + U2 Z^2 + U4 Z^4) dZ
            return Z * (u0 + Z ** 2 * (u2 / 3.0 + Z ** 2 * u4 / 5.0))

        eta = self.eta(x)
        top = integral((self._level - h + eta) / self.d)
        c = self.direction * self.celerity
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(top > 0.0, c * eta / (np.sqrt(self.gravity * self.d) * self.d * top),
                             0.0)
        root = np.sqrt(self.gravity * self.d)
        Z = (z - h) / self.d
        Q = scale * root * self.d * integral(Z)
        u = scale * root * (u0 + Z ** 2 * (u2 + Z ** 2 * u4))
        return Q, u

    @property
    def _level(self):
        """The still level: the bed at ``x0`` plus ``d``."""
        return float(self.bottom.h(np.array([self.x0]))[0]) + self.d


def initial_wave(region, bed, gravity):
    """A case region's initial wave (``fluid[i].wave``) over the bed, or None for ``none``."""
    w = region.wave
    if w.kind == "none":
        return None
    d = region.level - float(bed.h(np.array([w.x0]))[0])
    if w.kind == "standing":
        return StandingWave(H=w.height, wavelength=w.wavelength, x0=w.x0, d=d,
                            direction=w.direction, gravity=gravity)
    return SolitaryWave(H=w.height, d=d, x0=w.x0, bottom=bed, direction=w.direction,
                        gravity=gravity, theory=w.theory)
