"""The sigma coordinate (METHOD.md §8): the bed maps to ``z_hat = 0`` and the still-water level to
``z_hat = H_hat`` in every column, with a C2 shoreline blend to a minimum depth."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from sph2mpi.core.bottoms import Bottom, _real
from sph2mpi.core.vertical_map import Transform, _arr, _check_bottom

__all__ = ["Sigma"]


@dataclass(frozen=True)
class Sigma(Transform):
    """sigma coordinate: the bed maps to ``z_hat = 0`` and the still-water level to ``z_hat = H_hat``
    (METHOD.md §8).

    With the still-water depth ``D(x) = eta0 - h(x)``:

    ``alpha = H_hat/D``,  ``alpha' = H_hat h'/D^2``,  ``alpha'' = H_hat (h''/D^2 + 2 h'^2/D^3)``
    ``beta = -H_hat h/D = H_hat - eta0 alpha``,  ``beta' = -eta0 alpha'``,  ``beta'' = -eta0 alpha''``

    so ``s = H_hat h' (z - eta0)/D^2`` and ``c0 = alpha''(z - eta0)``. These vary with the particle's real
    ``z`` (§8 item 1).

    Shoreline blend (§8 item 4, our choice). The map uses the blended depth ``D_e = F(eta0 - h)``
    instead of ``D``, with ``F`` a C2 smooth maximum of ``D`` and ``D_min`` over the band
    ``|D - D_min| < w = D_min/2``: ``F = D`` for ``D >= 1.5 D_min`` (the exact sigma map above),
    ``F = D_min`` for ``D <= D_min/2`` (over dry land and the last centimetres of a shore), and
    ``F = D_min + w (2t^3 - t^4)``, ``t = (D - D_min + w)/(2w)``, between; ``F' = 3t^2 - 2t^3`` and
    ``F'' = 3t(1 - t)/w`` are continuous, so ``alpha`` is C2 and ``c0`` stays bounded. The map is
    bed-fitted everywhere: ``alpha = H_hat/D_e``, ``beta = -alpha h`` (the bed maps to ``z_hat = 0``
    also where blended), with

    ``D_e' = -F' h'``,  ``D_e'' = F'' h'^2 - F' h''``,
    ``alpha' = -H_hat D_e'/D_e^2``,  ``alpha'' = H_hat (2 D_e'^2/D_e^3 - D_e''/D_e^2)``,
    ``beta' = -(alpha' h + alpha h')``,  ``beta'' = -(alpha'' h + 2 alpha' h' + alpha h'')``,

    which are the expressions above where ``F = D``. ``alpha`` is at most ``H_hat/D_min``; beyond
    the still-water shoreline (``h > eta0``) the map is bottom-fitted ellipsoidal with that alpha.

    Parameters
    ----------
    bottom : Bottom
        Bed ``h(x)``.
    eta0 : float
        Still-water level [m] (finite).
    H_hat : float
        Analysis-space height of the still-water surface, > 0.
    D_min : float
        Minimum depth [m] of the map, > 0 (the shoreline blend above; alpha <= H_hat/D_min).

    Raises
    ------
    ValueError
        If ``H_hat <= 0``, ``D_min <= 0``, ``eta0`` is not finite or ``bottom`` is not a ``Bottom``.
    """

    bottom: Bottom
    eta0: float
    H_hat: float
    D_min: float
    needs_bottom: ClassVar[bool] = True

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Require ``H_hat > 0``, ``D_min > 0``, finite ``eta0`` and a ``Bottom`` (METHOD.md §8)."""
        _check_bottom(self.bottom)
        object.__setattr__(self, "eta0", _real("eta0", self.eta0))
        object.__setattr__(self, "H_hat", _real("H_hat", self.H_hat, positive=True))
        object.__setattr__(self, "D_min", _real("D_min", self.D_min, positive=True))

    def _depth(self, x):
        """Blended depth ``D_e``, its x-derivatives ``D_e', D_e''``, ``h, h'`` and where ``D_e = D``
        (METHOD.md §8 item 4)."""
        x = _arr(x)
        b = self.bottom
        h, hp, hpp = b.h(x), b.dh(x), b.d2h(x)
        D = self.eta0 - h
        w = 0.5 * self.D_min
        t = np.clip((D - self.D_min + w) / (2.0 * w), 0.0, 1.0)
        F = np.where(t >= 1.0, D, self.D_min + w * t ** 3 * (2.0 - t))
        F1 = t * t * (3.0 - 2.0 * t)
        F2 = 3.0 * t * (1.0 - t) / w
        return F, -F1 * hp, F2 * hp * hp - F1 * hpp, h, hp, t >= 1.0

    def depth(self, x):
        """The map's depth ``D_e = F(eta0 - h(x)) >= D_min`` (METHOD.md §8 item 4; ``eta0 - h`` where
        that is at least ``1.5 D_min``)."""
        return self._depth(x)[0]

    def alpha(self, x):
        """``alpha = H_hat/D_e`` (METHOD.md §8), at most ``H_hat/D_min``."""
        return self.H_hat / self.depth(x)

    def _alphas(self, x):
        """``alpha, alpha', alpha''`` from the blended depth, with ``h, h'`` and where ``D_e = D``."""
        D, D1, D2, h, hp, exact = self._depth(x)
        a1 = -self.H_hat * D1 / (D * D)
        a2 = self.H_hat * (2.0 * D1 * D1 / D - D2) / (D * D)
        return self.H_hat / D, a1, a2, h, hp, exact

    def dalpha(self, x):
        """``alpha' = -H_hat D_e'/D_e^2`` (= ``H_hat h'/D^2`` unblended, METHOD.md §8)."""
        return self._alphas(x)[1]

    def d2alpha(self, x):
        """``alpha'' = H_hat (2 D_e'^2/D_e^3 - D_e''/D_e^2)`` (= ``H_hat (h''/D^2 + 2 h'^2/D^3)``
        unblended, METHOD.md §8)."""
        return self._alphas(x)[2]

    # beta and its derivatives: -alpha h in general, the sigma map's H_hat - eta0 alpha form where
    # unblended (the same numbers, the latter to round-off exactly as before the blend existed)
    def beta(self, x):
        """``beta = -alpha h`` (= ``H_hat - eta0 alpha`` unblended, METHOD.md §8)."""
        a, _, _, h, _, exact = self._alphas(x)
        return np.where(exact, self.H_hat - self.eta0 * a, -a * h)

    def dbeta(self, x):
        """``beta' = -(alpha' h + alpha h')`` (= ``-eta0 alpha'`` unblended, METHOD.md §8)."""
        a, a1, _, h, hp, exact = self._alphas(x)
        return np.where(exact, -self.eta0 * a1, -(a1 * h + a * hp))

    def d2beta(self, x):
        """``beta'' = -(alpha'' h + 2 alpha' h' + alpha h'')`` (= ``-eta0 alpha''`` unblended, §8)."""
        a, a1, a2, h, hp, exact = self._alphas(x)
        return np.where(exact, -self.eta0 * a2, -(a2 * h + 2.0 * a1 * hp + a * self.bottom.d2h(x)))
