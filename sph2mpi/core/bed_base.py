"""The base of the bed profiles ``h(x)`` (:class:`Bottom`) and the small validation helpers the beds
and the transforms share (:mod:`sph2mpi.core.bottoms` lists the profiles)."""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from typing import Any, Mapping

import numpy as np


# --------------------------------------------------------------------------------------------------
# small validation helpers (also used by sph2mpi.core.transforms)

def _real(name: str, value: Any, *, positive: bool = False) -> float:
    """Return ``float(value)`` or raise ``ValueError`` naming the parameter ``name``."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v!r}")
    if positive and not v > 0.0:
        raise ValueError(f"{name} must be > 0, got {v!r}")
    return v


def _lookup(registry: Mapping[str, type], kind: Any, what: str) -> type:
    """Return ``registry[kind]`` or raise ``ValueError`` listing the known names."""
    known = ", ".join(repr(k) for k in registry)
    if not isinstance(kind, str) or kind not in registry:
        raise ValueError(f"unknown {what} kind {kind!r}; known kinds: {known}")
    return registry[kind]


def _check_params(cls: type, params: Mapping[str, Any], what: str) -> None:
    """Raise ``ValueError`` naming any unknown or missing constructor parameter of ``cls``."""
    sig = inspect.signature(cls)
    names = [p.name for p in sig.parameters.values()
             if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    unknown = [k for k in params if k not in names]
    if unknown:
        raise ValueError(f"unknown parameter(s) {', '.join(map(repr, unknown))} for {what}; "
                         f"accepted: {', '.join(map(repr, names)) or 'none'}")
    missing = [p.name for p in sig.parameters.values()
               if p.name in names and p.default is p.empty and p.name not in params]
    if missing:
        raise ValueError(f"missing required parameter(s) {', '.join(map(repr, missing))} for {what}")


def _as_float_array(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


# --------------------------------------------------------------------------------------------------

class Bottom(ABC):
    """Base class of bed profiles ``h(x)`` (real bed elevation above the reference line, metres).

    Subclasses implement the vectorised methods :meth:`h`, :meth:`dh` and :meth:`d2h`. They supply
    ``h, h', h''`` to the transforms of METHOD.md §3.5 (``beta = -alpha h``, ``s = -alpha h'``,
    ``c0 = -alpha h''``) and §8 (``D = eta0 - h``).
    """

    # each returns a float array with the shape of x (horizontal positions [m])
    @abstractmethod
    def h(self, x):
        """Bed elevation ``h(x)`` [m] (METHOD.md §3.5)."""

    @abstractmethod
    def dh(self, x):
        """Bed slope ``h'(x)`` [-], which enters ``s`` (METHOD.md eq. 17, §3.5)."""

    @abstractmethod
    def d2h(self, x):
        """Bed curvature ``h''(x)`` [1/m], which enters ``c0`` (METHOD.md eq. 20, §3.5)."""
