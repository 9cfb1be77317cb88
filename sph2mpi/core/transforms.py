"""The vertical coordinate transforms by name (METHOD.md §3.5, §8): :data:`TRANSFORMS` and
:func:`make_transform`.

The map and its derivatives (Jacobian, gradient and Laplacian mapping, velocities, volumes) are
:class:`~sph2mpi.core.vertical_map.Transform`; the seed's four transforms are the bed-fitted
family ``alpha = a``, ``beta = -a h(x)`` (:class:`~sph2mpi.core.vertical_map.BedFitted`); the
sigma coordinate is :class:`~sph2mpi.core.sigma.Sigma`.
"""

from __future__ import annotations

from typing import Any, Mapping

from sph2mpi.core.bottoms import Bottom, _check_params, _lookup, make_bottom
from sph2mpi.core.sigma import Sigma
from sph2mpi.core.vertical_map import (BedFitted, BottomFitted, BottomFittedEllipsoidal,
                                       Ellipsoidal, Identity, Transform)

__all__ = ["Transform", "BedFitted", "Identity", "Ellipsoidal", "BottomFitted",
           "BottomFittedEllipsoidal", "Sigma", "TRANSFORMS", "make_transform"]

TRANSFORMS = {
    "identity": Identity,
    "ellipsoidal": Ellipsoidal,
    "bottom_fitted": BottomFitted,
    "bottom_fitted_ellipsoidal": BottomFittedEllipsoidal,
    "sigma": Sigma,
}


def make_transform(kind: str, bottom: Bottom | Mapping[str, Any] | None = None, **params) -> Transform:
    """Build a transform by name from :data:`TRANSFORMS` (METHOD.md §3.5 and §8).

    Parameters
    ----------
    kind : str
        ``"identity"``, ``"ellipsoidal"``, ``"bottom_fitted"``, ``"bottom_fitted_ellipsoidal"`` or
        ``"sigma"``.
    bottom : Bottom or mapping, optional
        Bed profile. Required by the bottom-fitted and sigma kinds, refused by the others. A mapping
        ``{"kind": ..., **params}`` is passed to :func:`sph2mpi.core.bottoms.make_bottom`.
    **params
        Constructor parameters: ``alpha`` for the ellipsoidal kinds (or ``H_hat`` and ``H``, giving
        ``alpha = H_hat/H``); ``eta0, H_hat, D_min`` for ``"sigma"``.

    Returns
    -------
    Transform

    Raises
    ------
    ValueError
        For an unknown ``kind`` (lists the known kinds), a missing ``bottom``, unknown or missing parameters
        (named in the message), or impossible values such as ``alpha <= 0``.

    Examples
    --------
    >>> from sph2mpi.core.bottoms import Cosine
    >>> t = make_transform("bottom_fitted_ellipsoidal", bottom=Cosine(R=0.05, Lx=0.5), alpha=2.0)
    """
    cls = _lookup(TRANSFORMS, kind, "transform")
    what = f"transform {kind!r}"
    if cls.needs_bottom:
        if bottom is None:
            raise ValueError(f"{what} needs a bottom: pass bottom=<sph2mpi.core.bottoms.Bottom> or "
                             f"bottom={{'kind': ..., ...}}")
        if isinstance(bottom, Mapping):
            bparams = dict(bottom)
            if "kind" not in bparams:
                raise ValueError(f"bottom mapping for {what} needs a 'kind' entry, got {bottom!r}")
            bottom = make_bottom(bparams.pop("kind"), **bparams)
        params = dict(params, bottom=bottom)
    elif bottom is not None:
        raise ValueError(f"{what} takes no bottom (its bed is flat at z = 0); the kinds built on a "
                         f"bottom are: {', '.join(k for k, c in TRANSFORMS.items() if c.needs_bottom)}")
    if cls in (Ellipsoidal, BottomFittedEllipsoidal) and ("H_hat" in params or "H" in params):
        if "alpha" in params:
            raise ValueError(f"{what}: give either alpha or (H_hat, H), not both")
        for name in ("H_hat", "H"):
            if name not in params:
                raise ValueError(f"{what}: missing required parameter {name!r} (alpha = H_hat/H)")
        heights = {k: params.pop(k) for k in ("H_hat", "H")}
        _check_params(cls, dict(params, alpha=None), what)
        return cls.from_heights(**heights, **params)
    _check_params(cls, params, what)
    return cls(**params)
