"""The vertical map ``z_hat = alpha(x) z + beta(x)``, ``x_hat = x`` (METHOD.md §3, eq. 16), and the
bed-fitted family of the seed's transforms (§3.5; sigma, §8, is :mod:`sph2mpi.core.sigma`).

Every SPH sum is evaluated in analysis space ``(x_hat, z_hat)``. A :class:`Transform` converts positions,
velocities, volumes and analysis-space derivatives back to real space:

* Jacobian ``J = [[1, s], [0, alpha]]`` with ``s = alpha'(x) z + beta'(x)`` (eq. 17, corrected (1,2) entry)
* gradient ``grad phi = J grad_hat phi`` (eq. 18)
* Laplacian ``lap phi = c_trans . [phi_Z, phi_XX, phi_ZZ, phi_XZ]`` with
  ``c_trans = [alpha'' z + beta'', 1, alpha^2 + s^2, 2 s]`` (eqs. 19-21)
* velocities ``v_hat = J^T v`` (§3.3) and volumes ``V = V_hat / alpha`` (§3.4).

Here ``z`` is always the particle's REAL vertical coordinate, unless an argument is named ``zhat``. ``s`` and
``c0`` depend on it whenever ``alpha' != 0`` (the sigma transform, §8).

Subclasses provide ``alpha, dalpha, d2alpha, beta, dbeta, d2beta`` as vectorised functions of ``x`` only.
Note on names: ``alpha`` is a method, so transforms with a constant ``alpha`` accept it as the constructor
argument ``alpha`` but store it as the attribute ``alpha0``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from sph2mpi.core.bottoms import Bottom, _real

__all__ = ["Transform", "BedFitted", "Identity", "Ellipsoidal", "BottomFitted",
           "BottomFittedEllipsoidal"]


def _arr(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _check_bottom(bottom: Any) -> Bottom:
    if not isinstance(bottom, Bottom):
        raise ValueError(f"bottom must be a sph2mpi.core.bottoms.Bottom instance, got {bottom!r}")
    return bottom


class Transform(ABC):
    """Base class of the vertical map ``z_hat = alpha(x) z + beta(x)`` (METHOD.md eq. 16).

    Subclasses implement ``alpha, dalpha, d2alpha, beta, dbeta, d2beta`` (functions of ``x`` only,
    vectorised; ``d`` = d/dx). The base class derives everything else from them. All methods broadcast
    over particle arrays. ``x`` and ``z`` are real coordinates unless an argument is named ``zhat``.
    """

    #: whether the transform is built on a bed profile (``make_transform`` then requires ``bottom``)
    needs_bottom: ClassVar[bool] = False

    def validate(self) -> None:
        """Check the parameters; raise ``ValueError`` naming an impossible one (alpha > 0 in eq. 16)."""

    # --- the six functions of x that define the map (METHOD.md eq. 16) ----------------------------
    @abstractmethod
    def alpha(self, x):
        """``alpha(x) > 0``, the vertical stretch ``d z_hat / d z`` (METHOD.md eq. 16)."""

    @abstractmethod
    def dalpha(self, x):
        """``alpha'(x)`` (METHOD.md eq. 17, ``s = alpha' z + beta'``)."""

    @abstractmethod
    def d2alpha(self, x):
        """``alpha''(x)`` (METHOD.md eq. 20, ``c0 = alpha'' z + beta''``)."""

    @abstractmethod
    def beta(self, x):
        """``beta(x)``, the vertical offset (METHOD.md eq. 16)."""

    @abstractmethod
    def dbeta(self, x):
        """``beta'(x)`` (METHOD.md eq. 17)."""

    @abstractmethod
    def d2beta(self, x):
        """``beta''(x)`` (METHOD.md eq. 20)."""

    # --- positions --------------------------------------------------------------------------------
    def to_analysis(self, x, z):
        """Map real heights to analysis space: ``z_hat = alpha(x) z + beta(x)`` (METHOD.md eq. 16).

        Parameters
        ----------
        x, z : array_like
            Real coordinates (broadcast together).

        Returns
        -------
        numpy.ndarray
            ``z_hat`` (``x_hat = x`` is unchanged).
        """
        x = _arr(x)
        return self.alpha(x) * _arr(z) + self.beta(x)

    def to_real(self, x, zhat):
        """Inverse map ``z = (z_hat - beta(x)) / alpha(x)`` (METHOD.md eq. 16).

        Parameters
        ----------
        x, zhat : array_like
            Horizontal position (``x = x_hat``) and analysis height.

        Returns
        -------
        numpy.ndarray
            Real height ``z``.
        """
        x = _arr(x)
        return (_arr(zhat) - self.beta(x)) / self.alpha(x)

    # --- metric terms -----------------------------------------------------------------------------
    def s(self, x, z):
        """``s = d z_hat / d x |_z = alpha'(x) z + beta'(x)`` (METHOD.md eq. 17; z real).

        Returns
        -------
        numpy.ndarray
            ``s`` at the broadcast shape of ``x`` and ``z``.
        """
        x = _arr(x)
        return self.dalpha(x) * _arr(z) + self.dbeta(x)

    def c0(self, x, z):
        """``c0 = (ds/dx)|_z = alpha''(x) z + beta''(x)``, first entry of ``c_trans`` (METHOD.md eq. 20).

        This is the corrected entry. The seed's garbled ``((alpha')^2 + alpha'') z + alpha' beta' + beta''``
        is wrong whenever ``alpha' != 0`` (§3.2).
        """
        x = _arr(x)
        return self.d2alpha(x) * _arr(z) + self.d2beta(x)

    def jacobian(self, x, z):
        """Jacobian ``J = [[dx_hat/dx, dz_hat/dx], [dx_hat/dz, dz_hat/dz]] = [[1, s], [0, alpha]]``
        (METHOD.md eq. 17, with the corrected (1,2) entry ``s``). ``grad = J grad_hat`` (eq. 18).

        Returns
        -------
        numpy.ndarray
            Shape ``broadcast(x, z).shape + (2, 2)``, e.g. ``(N, 2, 2)``.
        """
        x = _arr(x)
        s, a = np.broadcast_arrays(self.s(x, z), self.alpha(x))
        J = np.zeros(s.shape + (2, 2))
        J[..., 0, 0] = 1.0
        J[..., 0, 1] = s
        J[..., 1, 1] = a
        return J

    def c_trans(self, x, z):
        """``c_trans = [c0, 1, alpha^2 + s^2, 2 s]`` (METHOD.md eq. 20), so that
        ``lap phi = c_trans . [phi_Z, phi_XX, phi_ZZ, phi_XZ]`` (eqs. 19, 21).

        Returns
        -------
        numpy.ndarray
            Shape ``broadcast(x, z).shape + (4,)``, e.g. ``(N, 4)``.
        """
        x = _arr(x)
        c0, s, a = np.broadcast_arrays(self.c0(x, z), self.s(x, z), self.alpha(x))
        out = np.empty(c0.shape + (4,))
        out[..., 0] = c0
        out[..., 1] = 1.0
        out[..., 2] = a * a + s * s
        out[..., 3] = 2.0 * s
        return out

    # --- derivatives ------------------------------------------------------------------------------
    def real_gradient(self, x, z, phi_X, phi_Z):
        """Real gradient from analysis derivatives: ``phi_x = phi_X + s phi_Z``, ``phi_z = alpha phi_Z``
        (METHOD.md eq. 18).

        Parameters
        ----------
        x, z : array_like
            Real particle coordinates.
        phi_X, phi_Z : array_like
            ``d phi / d x_hat`` and ``d phi / d z_hat``.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``(phi_x, phi_z)``.
        """
        x = _arr(x)
        phi_X, phi_Z = _arr(phi_X), _arr(phi_Z)
        return phi_X + self.s(x, z) * phi_Z, self.alpha(x) * phi_Z

    def real_laplacian(self, x, z, phi_Z, phi_XX, phi_ZZ, phi_XZ):
        """Real Laplacian ``c0 phi_Z + phi_XX + (alpha^2 + s^2) phi_ZZ + 2 s phi_XZ`` (METHOD.md eqs. 19-21).

        ``phi_XZ`` is the mixed derivative itself. SPH(2)'s ``b`` vector holds ``2 phi_XZ``; pass ``b[2]/2``.

        Parameters
        ----------
        x, z : array_like
            Real particle coordinates.
        phi_Z, phi_XX, phi_ZZ, phi_XZ : array_like
            Analysis-space derivatives ``D_hat phi`` (eq. 21).

        Returns
        -------
        numpy.ndarray
            ``lap phi`` in real space.
        """
        x = _arr(x)
        s = self.s(x, z)
        a = self.alpha(x)
        return (self.c0(x, z) * _arr(phi_Z) + _arr(phi_XX) + (a * a + s * s) * _arr(phi_ZZ)
                + 2.0 * s * _arr(phi_XZ))

    # --- velocities and volumes -------------------------------------------------------------------
    def velocity_to_analysis(self, x, z, u, w):
        """Analysis velocity ``v_hat = dr_hat/dt = J^T v = (u, s u + alpha w)`` (METHOD.md §3.3).

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``(u_hat, w_hat)``; ``u_hat`` is a float copy of ``u``.
        """
        x = _arr(x)
        u = np.array(u, dtype=float)
        return u, self.s(x, z) * u + self.alpha(x) * _arr(w)

    def velocity_to_real(self, x, z, uhat, what):
        """Real velocity ``v = J^{-T} v_hat = (u_hat, (w_hat - s u_hat) / alpha)`` (METHOD.md §3.3).

        ``z`` is the REAL height (needed for ``s``); use :meth:`to_real` first if only ``z_hat`` is known.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``(u, w)``; ``u`` is a float copy of ``u_hat``.
        """
        x = _arr(x)
        uhat = np.array(uhat, dtype=float)
        return uhat, (_arr(what) - self.s(x, z) * uhat) / self.alpha(x)

    def volume_real(self, x, vol_hat):
        """Real particle volume ``V = V_hat / alpha(x)``, since ``det J = alpha`` (METHOD.md §3.4)."""
        x = _arr(x)
        return _arr(vol_hat) / self.alpha(x)


# --------------------------------------------------------------------------------------------------

def _const(x, value):
    return np.full(np.shape(x), value, dtype=float)


@dataclass(frozen=True, init=False, repr=False)
class BedFitted(Transform):
    """The bed-fitted family: ``alpha = a`` constant, ``beta = -a h(x)`` (METHOD.md §3.5, seed
    eqs. 23-25), so ``s = -a h'`` and ``c_trans = [-a h'', 1, a^2 (1 + h'^2), -2 a h']``.

    Four of the five transforms are members: :class:`Identity` (a = 1, flat bed at z = 0),
    :class:`Ellipsoidal` (a = H_hat/H, flat), :class:`BottomFitted` (a = 1, bed h) and
    :class:`BottomFittedEllipsoidal` (a and h; the proposed method of §9.3 uses a = 2). ``a > 1``
    gives a finer real vertical spacing; §9.1 runs a in [0.5, 2.5].

    Parameters
    ----------
    alpha : float
        The constant stretch ``a > 0``, stored as :attr:`alpha0` (``alpha`` is the method ``alpha(x)``).
    bottom : Bottom or None
        Bed profile ``h(x)``; None is the flat bed ``h = 0``.

    Raises
    ------
    ValueError
        If ``alpha <= 0`` / non-finite, or ``bottom`` is not a :class:`~sph2mpi.core.bottoms.Bottom`.
    """

    alpha0: float
    bottom: Bottom | None

    def __init__(self, alpha: float = 1.0, bottom: Bottom | None = None):
        object.__setattr__(self, "alpha0", alpha)
        object.__setattr__(self, "bottom", bottom)
        self.validate()

    def validate(self) -> None:
        """Require ``alpha > 0`` and finite (METHOD.md eq. 16), and a ``Bottom`` if not flat."""
        object.__setattr__(self, "alpha0", _real("alpha", self.alpha0, positive=True))
        if self.bottom is not None or self.needs_bottom:
            _check_bottom(self.bottom)

    def __repr__(self):
        return f"BedFitted(alpha={self.alpha0!r}, bottom={self.bottom!r})"

    @classmethod
    def _from_heights(cls, H_hat: float, H: float, *bottom: Bottom):
        """Build with ``a = H_hat / H`` from the analysis and real reference heights (METHOD.md §3.5).

        Raises
        ------
        ValueError
            If ``H_hat <= 0`` or ``H <= 0``.
        """
        return cls(_real("H_hat", H_hat, positive=True) / _real("H", H, positive=True), *bottom)

    def alpha(self, x):
        """``alpha = a`` (METHOD.md §3.5)."""
        return _const(x, self.alpha0)

    def dalpha(self, x):
        """``alpha' = 0``."""
        return _const(x, 0.0)

    def d2alpha(self, x):
        """``alpha'' = 0``."""
        return _const(x, 0.0)

    def beta(self, x):
        """``beta = -a h`` (METHOD.md §3.5)."""
        return _const(x, 0.0) if self.bottom is None else -self.alpha0 * self.bottom.h(x)

    def dbeta(self, x):
        """``beta' = -a h'`` (METHOD.md §3.5)."""
        return _const(x, 0.0) if self.bottom is None else -self.alpha0 * self.bottom.dh(x)

    def d2beta(self, x):
        """``beta'' = -a h''`` (METHOD.md §3.5)."""
        return _const(x, 0.0) if self.bottom is None else -self.alpha0 * self.bottom.d2h(x)


class Identity(BedFitted):
    """No transformation: ``alpha = 1``, ``beta = 0`` (METHOD.md eq. 16; c_trans = [0, 1, 1, 0])."""

    def __init__(self):
        super().__init__(1.0, None)

    def __repr__(self):
        return "Identity()"


class Ellipsoidal(BedFitted):
    """Ellipsoidal particles: ``alpha = H_hat/H`` constant, ``beta = 0`` (METHOD.md §3.5, seed
    eq. 23; ``c_trans = [0, 1, alpha^2, 0]``)."""

    def __init__(self, alpha: float):
        super().__init__(alpha, None)

    def __repr__(self):
        return f"Ellipsoidal(alpha={self.alpha0!r})"

    @classmethod
    def from_heights(cls, H_hat: float, H: float) -> "Ellipsoidal":
        """``alpha = H_hat / H`` (METHOD.md §3.5)."""
        return cls._from_heights(H_hat, H)


class BottomFitted(BedFitted):
    """Bottom-boundary-fitted: ``alpha = 1``, ``beta = -h(x)`` (METHOD.md §3.5, seed eq. 24): the bed
    maps to ``z_hat = 0``; ``s = -h'``, ``c_trans = [-h'', 1, 1 + h'^2, -2h']``."""

    needs_bottom: ClassVar[bool] = True

    def __init__(self, bottom: Bottom):
        super().__init__(1.0, bottom)

    def __repr__(self):
        return f"BottomFitted(bottom={self.bottom!r})"


class BottomFittedEllipsoidal(BedFitted):
    """Bottom-fitted ellipsoidal: ``alpha = H_hat/H`` constant, ``beta = -alpha h(x)`` (METHOD.md
    §3.5, seed eq. 25)."""

    needs_bottom: ClassVar[bool] = True

    def __init__(self, alpha: float, bottom: Bottom):
        super().__init__(alpha, bottom)

    def __repr__(self):
        return f"BottomFittedEllipsoidal(alpha={self.alpha0!r}, bottom={self.bottom!r})"

    @classmethod
    def from_heights(cls, H_hat: float, H: float, bottom: Bottom) -> "BottomFittedEllipsoidal":
        """``alpha = H_hat / H`` (METHOD.md §3.5)."""
        return cls._from_heights(H_hat, H, bottom)
