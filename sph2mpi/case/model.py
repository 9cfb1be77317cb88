"""Case files: YAML -> frozen dataclasses, merged over the commented default case.

A case file holds only the keys it changes. :func:`parse_case` merges it over ``default_case.yaml``
(shipped in the package, :data:`DEFAULT_CASE_TEXT`; every key is documented there) and validates every
key. It returns a :class:`Case`. The merge rules are:

* mappings merge key by key, and the user wins;
* lists replace the default list (``fluid``, ``output.fields``, ``output.gauges``);
* a mapping whose ``kind`` changes (``transform``, ``transform.bottom``) replaces the default mapping as
  a whole, because its parameters belong to the kind;
* ``solver`` is flattened to PETSc option names first and then merged option by option.

Every problem raises :class:`CaseError` with a one-line message
``"<key.path>: <what is wrong> (got <value>; allowed: <...>)"``.

The validator is generic. Each dataclass field carries a small spec (``_Real``, ``_Int``, ``_Str``, ...)
in its metadata, and :class:`_Node` walks the fields. Checks that involve several keys live in the
``_check`` methods. The names of kernels, transforms and bottoms resolve through the registries of
:mod:`sph2mpi.core.kernels`, :mod:`sph2mpi.core.transforms` and :mod:`sph2mpi.core.bottoms`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import numbers
import os
import re
from dataclasses import MISSING, dataclass, field, fields
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np
import yaml

from sph2mpi.core.bottoms import BOTTOMS, Bottom, make_bottom
from sph2mpi.core.kernels import KERNELS
from sph2mpi.scene.layout import ROW_LAYOUTS
from sph2mpi.core.transforms import TRANSFORMS, Transform, make_transform

__all__ = [
    "CaseError", "DEFAULT_CASE_TEXT", "load_yaml", "parse_case", "Case", "Domain", "Resolution",
    "TransformSpec", "BottomSpec", "FluidRegion", "Physics", "FreeSurface", "Stabilisation", "OPS", "DS",
    "XSPH", "Time", "Output", "Gauge", "Probe", "SCHEMES", "WALL_SOURCES", "OUTPUT_FIELDS",
]

from sph2mpi.io.diagnostics import GAUGE_ESTIMATORS
from sph2mpi.io.fields import OUTPUT_FIELDS
from sph2mpi.isph.advection import PARTICLE_MASSES as PARTICLE_MASS
from sph2mpi.isph.boundaries import WALL_SOURCES
from sph2mpi.isph.free_surface import SURFACE_PRESSURES
from sph2mpi.isph.schemes import MOMENTS, SCHEMES
from sph2mpi.isph.stabilisation import XSPH_TARGETS, XSPH_WALLS
from sph2mpi.scene.waves import WAVES


# --------------------------------------------------------------------------------------------------
# errors

class CaseError(ValueError):
    """A case that cannot be run. ``str(err)`` is one line that starts with the key path (``err.path``)."""

    def __init__(self, message: str, path: str | None = None):
        super().__init__(" ".join(str(message).split()))
        self.path = path

    def __reduce__(self):
        return type(self), (str(self), self.path)


_UNSET = object()


def _show(value: Any) -> str:
    text = repr(dict(value) if isinstance(value, Mapping) else value)
    return text if len(text) <= 80 else text[:77] + "..."


def _fail(path: str, problem: str, *, got: Any = _UNSET, allowed: Any = None):
    """Raise ``CaseError("<path>: <problem> (got <got>; allowed: <allowed>)")``."""
    detail = [] if got is _UNSET else [f"got {_show(got)}"]
    if allowed is not None:
        detail.append("allowed: " + (allowed if isinstance(allowed, str) else
                                     ", ".join(map(str, allowed)) or "none"))
    where = path or "<case>"
    raise CaseError(f"{where}: {problem}" + (f" ({'; '.join(detail)})" if detail else ""), where)


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


# --------------------------------------------------------------------------------------------------
# field specs: convert one raw YAML value at `path` to the dataclass value, and back (dump)

class _Spec:
    def parse(self, value: Any, path: str) -> Any:
        return value

    def dump(self, value: Any) -> Any:
        return value


def _bound_text(gt, ge, lt, le) -> str:
    """``"> 0"``, ``">= 0"``, ``"in (0, 1]"``, ... for the bounds that are not None."""
    lo = f"({gt:g}" if gt is not None else f"[{ge:g}" if ge is not None else None
    hi = f"{lt:g})" if lt is not None else f"{le:g}]" if le is not None else None
    if lo and hi:
        return f"in {lo}, {hi}"
    if lo:
        return f"> {gt:g}" if gt is not None else f">= {ge:g}"
    if hi:
        return f"< {lt:g}" if lt is not None else f"<= {le:g}"
    return "finite"


@dataclass(frozen=True)
class _Real(_Spec):
    """A real number (integers accepted, bools refused), optionally bounded; ``None`` when optional."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    optional: bool = False
    integer: bool = False

    def parse(self, value, path):
        if value is None and self.optional:
            return None
        kind = numbers.Integral if self.integer else numbers.Real
        if isinstance(value, bool) or not isinstance(value, kind):
            what = "an integer" if self.integer else "a number"
            _fail(path, f"must be {what}" + (" or null" if self.optional else ""), got=value)
        v = int(value) if self.integer else float(value)
        ok = (math.isfinite(v) and (self.gt is None or v > self.gt) and (self.ge is None or v >= self.ge)
              and (self.lt is None or v < self.lt) and (self.le is None or v <= self.le))
        if not ok:
            _fail(path, f"must be {_bound_text(self.gt, self.ge, self.lt, self.le)}", got=v)
        return v


def _Int(**kw) -> _Real:
    return _Real(integer=True, **kw)


@dataclass(frozen=True)
class _Bool(_Spec):
    def parse(self, value, path):
        if not isinstance(value, bool):
            _fail(path, "must be true or false", got=value)
        return value


@dataclass(frozen=True)
class _Str(_Spec):
    """A string, optionally one of ``choices`` (a tuple or a registry mapping) or matching ``pattern``."""

    choices: Any = None
    pattern: str | None = None
    what: str = "value"

    def parse(self, value, path):
        if not isinstance(value, str):
            _fail(path, "must be a string", got=value, allowed=self._allowed())
        if self.choices is not None and value not in self.choices:
            _fail(path, f"unknown {self.what}", got=value, allowed=self._allowed())
        if self.pattern is not None and not re.fullmatch(self.pattern, value):
            _fail(path, f"invalid {self.what}", got=value, allowed=f"regex {self.pattern}")
        return value

    def _allowed(self):
        return None if self.choices is None else list(self.choices)


@dataclass(frozen=True)
class _Pair(_Spec):
    """Two real numbers ``[a, b]`` -> ``(a, b)``."""

    def parse(self, value, path):
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            _fail(path, "must be a list of two numbers", got=value)
        return tuple(_Real().parse(v, f"{path}[{i}]") for i, v in enumerate(value))

    def dump(self, value):
        return list(value)


@dataclass(frozen=True)
class _StrList(_Spec):
    """A list of distinct strings from ``choices`` -> tuple."""

    choices: tuple
    what: str = "name"

    def parse(self, value, path):
        if not isinstance(value, (list, tuple)):
            _fail(path, "must be a list", got=value, allowed=self.choices)
        out = tuple(_Str(self.choices, what=self.what).parse(v, f"{path}[{i}]") for i, v in enumerate(value))
        for i, v in enumerate(out):
            if v in out[:i]:
                _fail(f"{path}[{i}]", "listed twice", got=v)
        return out

    def dump(self, value):
        return list(value)


@dataclass(frozen=True)
class _Section(_Spec):
    """A nested mapping parsed into the :class:`_Node` subclass ``cls``."""

    cls: type

    def parse(self, value, path):
        return self.cls._from_yaml(value, path)

    def dump(self, value):
        return value._to_yaml()


@dataclass(frozen=True)
class _Items(_Spec):
    """A list of mappings, each parsed into ``cls`` -> tuple."""

    cls: type
    min_len: int = 0

    def parse(self, value, path):
        if not isinstance(value, (list, tuple)):
            _fail(path, "must be a list of mappings", got=value)
        if len(value) < self.min_len:
            _fail(path, f"needs at least {self.min_len} entry", got=value)
        return tuple(self.cls._from_yaml(v, f"{path}[{i}]") for i, v in enumerate(value))

    def dump(self, value):
        return [v._to_yaml() for v in value]


@dataclass(frozen=True)
class _Solver(_Spec):
    """PETSc options: nested mapping -> flat read-only ``{option name: string value}``."""

    def parse(self, value, path):
        return MappingProxyType({name: _option_value(v, _join(path, name))
                                 for name, v in _flatten_options(value, path).items()})

    def dump(self, value):
        return dict(value)


_OPTION_NAME = re.compile(r"[a-z0-9_]+")


def _option_value(value: Any, path: str) -> str:
    """PETSc option value as text: null -> "" (a flag), true/false -> "true"/"false", 1e-08 -> "1e-08"."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (str, numbers.Real)):
        return repr(float(value)) if isinstance(value, float) else str(value)
    _fail(path, "a PETSc option value must be a string, number, true/false or null", got=value)


def _flatten_options(raw: Any, path: str, prefix: str = "") -> dict:
    """Join nested option keys with ``_`` (values untouched); ``{pc: {type: ilu}} -> {pc_type: ilu}``."""
    if not isinstance(raw, Mapping):
        _fail(path, "must be a mapping of PETSc options", got=raw)
    out = {}
    for key, value in raw.items():
        kpath = _join(path, key)
        if not isinstance(key, str) or not _OPTION_NAME.fullmatch(key):
            _fail(kpath, "invalid PETSc option name (lower-case letters, digits and '_', no leading '-')",
                  got=key)
        sub = (_flatten_options(value, kpath, f"{prefix}{key}_") if isinstance(value, Mapping)
               else {prefix + key: value})
        for name, v in sub.items():
            if name in out:
                _fail(kpath, f"sets the PETSc option {name!r} twice")
            out[name] = v
    return out


def _f(default: Any, spec: _Spec):
    """A dataclass field carrying its ``spec``. Defaults are immutable, so a factory may share them."""
    if default is MISSING or isinstance(default, (int, float, str, bool, type(None))):
        return field(default=default, metadata={"spec": spec})
    return field(default_factory=lambda: default, metadata={"spec": spec})


# --------------------------------------------------------------------------------------------------
# the generic node: a frozen dataclass whose fields carry specs

class _Node:
    """Mixin: parse a mapping field by field (:meth:`_from_yaml`) and dump it back (:meth:`_to_yaml`)."""

    @classmethod
    def _specs(cls) -> dict:
        return {f.name: f for f in fields(cls) if "spec" in f.metadata}

    @classmethod
    def _from_yaml(cls, raw: Any, path: str):
        specs = cls._specs()
        if not isinstance(raw, Mapping):
            _fail(path, "must be a mapping", got=raw, allowed=f"keys {', '.join(specs)}")
        for key in raw:
            if key not in specs:
                _fail(_join(path, key), "unknown key", allowed=list(specs))
        values = {}
        for name, f in specs.items():
            if name in raw:
                values[name] = f.metadata["spec"].parse(raw[name], _join(path, name))
            elif f.default is MISSING and f.default_factory is MISSING:
                _fail(_join(path, name), "missing required key")
        node = cls(**values)
        node._check(path)
        return node

    def _to_yaml(self) -> dict:
        return {name: f.metadata["spec"].dump(getattr(self, name)) for name, f in self._specs().items()}

    def _check(self, path: str) -> None:
        """Checks involving several keys (raise via :func:`_fail`); none by default."""


# --------------------------------------------------------------------------------------------------
# the schema (METHOD.md §5.1, §6, §7, §9); defaults equal default_case.yaml (a test checks this)

@dataclass(frozen=True)
class Domain(_Node):
    """Vertical side walls at real ``x_min``, ``x_max``; wall dummies up to real ``z_top`` [m] (§6.1);
    ``wall_source``: the dummies' velocity in the PPE source (:data:`WALL_SOURCES`)."""

    x_min: float = _f(0.0, _Real())
    x_max: float = _f(0.5, _Real())
    z_top: float = _f(0.5, _Real())
    wall_source: str = _f("copy", _Str(WALL_SOURCES, what="wall source velocity"))

    def _check(self, path):
        if not self.x_max > self.x_min:
            _fail(_join(path, "x_max"), f"must be > {_join(path, 'x_min')} = {self.x_min:g}", got=self.x_max)


@dataclass(frozen=True)
class Resolution(_Node):
    """Analysis-space spacing ``dx`` [m], kernel, ``h = h_ratio dx`` and dummy layers (§4.1, §6.1)."""

    dx: float = _f(0.01, _Real(gt=0))
    kernel: str = _f("wendland_c2", _Str(KERNELS, what="kernel"))
    h_ratio: float | None = _f(None, _Real(gt=0, optional=True))
    wall_layers: int | None = _f(None, _Int(ge=1, optional=True))

    @property
    def smoothing_length(self) -> float:
        """``h = h_ratio dx`` [m, analysis space] (the kernel's ratio when ``h_ratio`` is null)."""
        return KERNELS[self.kernel].smoothing_length(self.dx, self.h_ratio)

    @property
    def n_wall_layers(self) -> int:
        """Dummy layers: ``wall_layers``, or ``ceil(r_c / dx)`` (3 for Wendland C2, METHOD.md §6.1)."""
        if self.wall_layers is not None:
            return self.wall_layers
        r_c = KERNELS[self.kernel].support_radius(self.smoothing_length)
        return max(1, math.ceil(r_c / self.dx - 1e-9))


def _kind_param(value: Any, path: str) -> Any:
    """A transform/bottom parameter: a number, or a (nested) list of numbers -> tuple."""
    if isinstance(value, (list, tuple)):
        return tuple(_kind_param(v, f"{path}[{i}]") for i, v in enumerate(value))
    return _Real().parse(value, path)


def _dump_param(value: Any) -> Any:
    return [_dump_param(v) for v in value] if isinstance(value, tuple) else value


def _translate(exc: ValueError, path: str, names) -> CaseError:
    """Turn a ValueError of sph2mpi.core.bottoms/transforms into a CaseError naming the parameter's key path.

    Their messages read ``"<param> must be > 0, got -1.0"`` or ``"... parameter(s) '<param>' ..."``.
    """
    msg = str(exc)
    first, _, rest = msg.partition(" ")
    if first in names:
        problem, sep, got = rest.rpartition(", got ")
        where = _join(path, first)
        text = f"{problem} (got {got})" if sep else rest
        return CaseError(f"{where}: {text}", where)
    m = re.search(r"parameter(?:\(s\))? '(\w+)'", msg)
    where = _join(path, m[1]) if m else path
    return CaseError(f"{where}: {msg}", where)


def _split_kind(raw: Any, path: str, registry: Mapping, what: str, keys: tuple):
    """Common part of the ``{kind: ..., **params}`` sections: returns ``(kind, raw params)``."""
    if not isinstance(raw, Mapping):
        _fail(path, "must be a mapping", got=raw, allowed=f"keys {', '.join(keys)} and the kind's parameters")
    if "kind" not in raw:
        _fail(_join(path, "kind"), "missing required key", allowed=list(registry))
    kind = _Str(registry, what=f"{what} kind").parse(raw["kind"], _join(path, "kind"))
    return kind, {k: v for k, v in raw.items() if k not in keys}


@dataclass(frozen=True)
class BottomSpec(_Node):
    """Bed profile ``h(x)`` [m, real z]: a kind of :data:`sph2mpi.core.bottoms.BOTTOMS` and its parameters."""

    kind: str = "flat"
    params: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({"z0": 0.0}))

    @classmethod
    def _from_yaml(cls, raw, path):
        kind, params = _split_kind(raw, path, BOTTOMS, "bottom", ("kind",))
        spec = cls(kind, MappingProxyType({k: _kind_param(v, _join(path, k)) for k, v in params.items()}))
        try:
            spec.build()
        except ValueError as exc:
            raise _translate(exc, path, spec.params) from None
        return spec

    def _to_yaml(self):
        return {"kind": self.kind, **{k: _dump_param(v) for k, v in self.params.items()}}

    @property
    def is_flat_at_zero(self) -> bool:
        """True for the flat bed at ``z = 0`` of the identity and ellipsoidal transforms."""
        return self.kind == "flat" and self.params.get("z0", 0.0) == 0.0

    def build(self) -> Bottom:
        """The :class:`sph2mpi.core.bottoms.Bottom` (``make_bottom(kind, **params)``)."""
        return make_bottom(self.kind, **self.params)


@dataclass(frozen=True)
class TransformSpec(_Node):
    """The vertical map ``z_hat = alpha(x) z + beta(x)`` (METHOD.md §3.5, §8).

    Attributes
    ----------
    kind : str
        A key of :data:`sph2mpi.core.transforms.TRANSFORMS`.
    params : Mapping[str, float]
        Its numeric parameters, read-only (``alpha``, or ``H_hat`` and ``H``; ``eta0, H_hat, D_min``
        for sigma). In YAML they sit directly under ``transform:``.
    bottom : BottomSpec
        The bed; flat at ``z = 0`` for the kinds that have no bottom (identity, ellipsoidal).
    """

    kind: str = "identity"
    params: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    bottom: BottomSpec = field(default_factory=BottomSpec)

    @classmethod
    def _from_yaml(cls, raw, path):
        kind, params = _split_kind(raw, path, TRANSFORMS, "transform", ("kind", "bottom"))
        bpath = _join(path, "bottom")
        bottom = BottomSpec._from_yaml(raw["bottom"], bpath) if "bottom" in raw else BottomSpec()
        spec = cls(kind, MappingProxyType({k: _Real().parse(v, _join(path, k)) for k, v in params.items()}),
                   bottom)
        if not TRANSFORMS[kind].needs_bottom and not bottom.is_flat_at_zero:
            shaped = [k for k, c in TRANSFORMS.items() if c.needs_bottom]
            shaped = ", ".join(shaped[:-1]) + " or " + shaped[-1]
            _fail(bpath, f"transform {kind!r} has a flat bed at z = 0; use {shaped} for a shaped bottom",
                  got=bottom._to_yaml())
        try:
            spec.build()
        except ValueError as exc:
            raise _translate(exc, path, spec.params) from None
        return spec

    def _to_yaml(self):
        return {"kind": self.kind, **self.params, "bottom": self.bottom._to_yaml()}

    def build_bottom(self) -> Bottom:
        """The real bed ``h(x)`` (``Flat(0)`` for identity and ellipsoidal)."""
        return self.bottom.build()

    def build(self) -> Transform:
        """The :class:`sph2mpi.core.transforms.Transform` (the bed is passed only if the kind uses one)."""
        bottom = self.build_bottom() if TRANSFORMS[self.kind].needs_bottom else None
        return make_transform(self.kind, bottom=bottom, **self.params)


@dataclass(frozen=True)
class Wave(_Node):
    """An initial wave over a fluid region (:mod:`sph2mpi.scene.waves`): ``kind: none`` or
    ``solitary`` with crest ``height`` [m] above the level at ``x0`` [m], moving to ``direction``
    +1 (towards +x) or -1. ``rows``: how the columns under the wave are laid (:mod:`sph2mpi.scene.layout`):
    ``displaced`` (the default) the still water's particles moved by the wave's long-wave
    displacement (every particle keeps its still-water volume; behind the passed wave they stand
    on the still lattice again), ``fill`` rows of the analysis spacing up to the wave's surface (a
    column under the crest holds more rows than the still water's), ``still`` the still water's row
    count stretched to the wave's surface. Measured (README, "What sigma saves"): ``displaced``
    lowers the solitary wave's gauge error against ``fill`` on uniform and sigma particles.
    """

    kind: str = _f("none", _Str(WAVES, what="wave"))
    height: float | None = _f(None, _Real(gt=0, optional=True))
    x0: float | None = _f(None, _Real(optional=True))
    direction: int = _f(1, _Int(ge=-1, le=1))
    rows: str = _f("displaced", _Str(ROW_LAYOUTS, what="wave row layout"))

    def _check(self, path):
        if self.kind == "none":
            return
        for key in ("height", "x0"):
            if getattr(self, key) is None:
                _fail(_join(path, key), f"required by wave kind {self.kind!r}")
        if self.direction == 0:
            _fail(_join(path, "direction"), "must be 1 (towards +x) or -1", got=0)


@dataclass(frozen=True)
class FluidRegion(_Node):
    """Water from the bed ``h(x)`` up to the real ``level`` [m] for ``x0 <= x <= x1``, at rest or
    with a uniform ``velocity``, plus an optional initial ``wave``."""

    x: tuple[float, float] = _f(MISSING, _Pair())
    level: float = _f(MISSING, _Real())
    velocity: tuple[float, float] = _f((0.0, 0.0), _Pair())
    wave: Wave = _f(Wave(), _Section(Wave))

    def _check(self, path):
        if not self.x[0] < self.x[1]:
            _fail(_join(path, "x"), "needs x0 < x1", got=list(self.x))


@dataclass(frozen=True)
class Physics(_Node):
    """Reference density [kg/m^3], kinematic viscosity [m^2/s] and gravity [m/s^2] (METHOD.md §9)."""

    rho: float = _f(1000.0, _Real(gt=0))
    nu: float = _f(1.0e-6, _Real(ge=0))
    gravity: float = _f(9.81, _Real(ge=0))


@dataclass(frozen=True)
class FreeSurface(_Node):
    """Thresholds on the analysis position divergence ``div r_hat`` (METHOD.md §6.2)."""

    threshold: float = _f(1.7, _Real(gt=0, lt=2))
    splash: float = _f(0.4, _Real(ge=0))
    min_neighbors: int = _f(8, _Int(ge=0))
    scan: bool = _f(False, _Bool())
    pressure: str = _f("zero", _Str(SURFACE_PRESSURES,
                                          what="free-surface pressure"))

    def _check(self, path):
        if not self.splash < self.threshold:
            _fail(_join(path, "splash"), f"must be < {_join(path, 'threshold')} = {self.threshold:g}",
                  got=self.splash)


@dataclass(frozen=True)
class OPS(_Node):
    """Optimized particle shifting (METHOD.md §7.1); ``max_shift`` in units of ``dx``."""

    enabled: bool = _f(False, _Bool())
    A: float = _f(2.0, _Real(gt=0))
    max_shift: float = _f(0.1, _Real(gt=0, le=0.5))
    R: float = _f(0.2, _Real(ge=0))
    n: int = _f(4, _Int(ge=1))
    velocity_correction: bool = _f(False, _Bool())


@dataclass(frozen=True)
class DS(_Node):
    """Dynamic stabilisation (METHOD.md §7.2); ``d_ds`` in units of ``dx``."""

    enabled: bool = _f(False, _Bool())
    d_ds: float = _f(0.8, _Real(gt=0, lt=1))


@dataclass(frozen=True)
class XSPH(_Node):
    """XSPH velocity smoothing (METHOD.md §7.3); ``target`` says what it smooths."""

    enabled: bool = _f(False, _Bool())
    epsilon: float = _f(0.05, _Real(ge=0, le=0.5))
    target: str = _f("velocity", _Str(XSPH_TARGETS, what="XSPH target"))
    walls: str = _f("none", _Str(XSPH_WALLS, what="XSPH walls"))


@dataclass(frozen=True)
class Stabilisation(_Node):
    """PPE density relaxation ``gamma`` (METHOD.md §5 step 8) and OPS / DS / XSPH; all off by default."""

    gamma: float = _f(0.0, _Real(ge=0, lt=1))
    ops: OPS = _f(OPS(), _Section(OPS))
    ds: DS = _f(DS(), _Section(DS))
    xsph: XSPH = _f(XSPH(), _Section(XSPH))


@dataclass(frozen=True)
class Time(_Node):
    """End time and the time-step bounds of METHOD.md §5.1 [s]."""

    end: float = _f(1.0, _Real(ge=0))
    cfl: float = _f(0.1, _Real(gt=0, le=1))
    viscous: float = _f(0.125, _Real(gt=0, le=1))
    gravity_wave: float = _f(0.25, _Real(gt=0, le=1))
    dt_max: float = _f(5.0e-4, _Real(gt=0))
    fixed_dt: bool = _f(False, _Bool())


@dataclass(frozen=True)
class Gauge(_Node):
    """Water-level gauge at real ``x`` [m]."""

    name: str = _f(MISSING, _Str(pattern=r"[A-Za-z0-9_][A-Za-z0-9_.+-]*", what="gauge name"))
    x: float = _f(MISSING, _Real())


@dataclass(frozen=True)
class Probe(_Node):
    """Pressure probe at the real point ``(x, z)`` [m] (Shepard kernel interpolation)."""

    name: str = _f(MISSING, _Str(pattern=r"[A-Za-z0-9_][A-Za-z0-9_.+-]*", what="probe name"))
    x: float = _f(MISSING, _Real())
    z: float = _f(MISSING, _Real())


@dataclass(frozen=True)
class Parallel(_Node):
    """Slab load balance under MPI (issue 4)."""

    rebalance_every: int = _f(50, _Int(ge=1))
    max_imbalance: float = _f(0.1, _Real(ge=0))


@dataclass(frozen=True)
class Output(_Node):
    """Frames, gauges and progress lines."""

    directory: str = _f("runs/{name}", _Str())
    interval: float = _f(0.1, _Real(gt=0))
    fields: tuple[str, ...] = _f(("position", "velocity", "pressure", "kind", "id"),
                                 _StrList(OUTPUT_FIELDS, "output field"))
    gauges: tuple[Gauge, ...] = _f((), _Items(Gauge))
    probes: tuple[Probe, ...] = _f((), _Items(Probe))
    gauge_interval: float | None = _f(None, _Real(gt=0, optional=True))
    gauge_estimator: str = _f("highest", _Str(GAUGE_ESTIMATORS, what="gauge estimator"))
    progress_interval: float = _f(1.0, _Real(ge=0))

    def _check(self, path):
        items = [("gauges", i, g.name) for i, g in enumerate(self.gauges)] + \
                [("probes", i, p.name) for i, p in enumerate(self.probes)]
        names = [name for _, _, name in items]
        for k, (key, i, name) in enumerate(items):
            if name == "time":
                _fail(f"{_join(path, key)}[{i}].name", "'time' is reserved for the time column",
                      got=name)
            if name in names[:k]:
                _fail(f"{_join(path, key)}[{i}].name",
                      "duplicate name (gauges and probes share the gauge CSV)", got=name)


_DEFAULT_SOLVER = {"ksp_type": "gmres", "ksp_rtol": "1e-08", "ksp_max_it": "500", "pc_type": "hypre",
                   "pc_hypre_type": "boomeramg"}


@dataclass(frozen=True)
class Case(_Node):
    """A validated case. Build it with :func:`parse_case`; ``Case()`` is the default case.

    Every field is documented, with its unit and allowed values, in ``sph2mpi/default_case.yaml``
    (:data:`DEFAULT_CASE_TEXT`). Lengths are metres in real space unless stated.

    Attributes
    ----------
    name : str
        Used for output paths.
    domain, resolution, transform, physics, free_surface, stabilisation, time, output
        The sections of the case file, as frozen dataclasses.
    fluid : tuple of FluidRegion
        Water at rest at t = 0 (at least one region, no two overlapping in x).
    scheme : str
        ``"proposed"`` or ``"conventional"`` (METHOD.md §2.6).
    moments : str
        ``"analysis"`` (the seed's) or ``"real"``: where the corrected operators take their
        Taylor moments (:mod:`sph2mpi.isph.schemes`).
    solver : Mapping[str, str]
        PETSc options of the pressure solve, flattened (``pc_hypre_boomeramg_strong_threshold``), read-only.
    source : str
        The merged case as YAML text, for provenance (not compared by ``==``).
    """

    name: str = _f("case", _Str(pattern=r"[A-Za-z0-9_][A-Za-z0-9_.+-]*", what="case name"))
    domain: Domain = _f(Domain(), _Section(Domain))
    resolution: Resolution = _f(Resolution(), _Section(Resolution))
    transform: TransformSpec = _f(TransformSpec(), _Section(TransformSpec))
    fluid: tuple[FluidRegion, ...] = _f((FluidRegion(x=(0.0, 0.5), level=0.25),), _Items(FluidRegion, 1))
    physics: Physics = _f(Physics(), _Section(Physics))
    scheme: str = _f("proposed", _Str(SCHEMES, what="scheme"))
    moments: str = _f("real", _Str(MOMENTS, what="moments"))
    particle_mass: str = _f("constant", _Str(PARTICLE_MASS, what="particle mass"))
    free_surface: FreeSurface = _f(FreeSurface(), _Section(FreeSurface))
    stabilisation: Stabilisation = _f(Stabilisation(), _Section(Stabilisation))
    time: Time = _f(Time(), _Section(Time))
    output: Output = _f(Output(), _Section(Output))
    parallel: Parallel = _f(Parallel(), _Section(Parallel))
    solver: Mapping[str, str] = _f(MappingProxyType(_DEFAULT_SOLVER), _Solver())
    #: the final merged case as YAML text (provenance, written into output files)
    source: str = field(default="", compare=False, repr=False)

    @property
    def output_dir(self) -> Path:
        """``output.directory`` with ``{name}`` replaced by :attr:`name`."""
        return Path(self.output.directory.replace("{name}", self.name))

    def to_dict(self) -> dict:
        """Plain nested dict in the case-file layout; ``parse_case(case.to_dict()) == case``."""
        return self._to_yaml()

    def _check(self, path):
        d = self.domain
        bed = self.transform.build_bottom()
        spans = []
        for i, region in enumerate(self.fluid):
            rpath = f"fluid[{i}]"
            x0, x1 = region.x
            if x0 < d.x_min or x1 > d.x_max:
                _fail(f"{rpath}.x", "outside the domain", got=list(region.x),
                      allowed=f"domain.x_min = {d.x_min:g} <= x0 < x1 <= domain.x_max = {d.x_max:g}")
            xs = np.linspace(x0, x1, int(min(100_001, max(201, 8 * (x1 - x0) / self.resolution.dx + 1))))
            h = bed.h(xs)
            if np.all(region.level <= h):
                _fail(f"{rpath}.level", f"below the bottom everywhere in x = [{x0:g}, {x1:g}] "
                      f"(bed from {h.min():g} to {h.max():g})", got=region.level)
            if not region.level < d.z_top:
                _fail(f"{rpath}.level", f"must be below domain.z_top = {d.z_top:g}", got=region.level)
            wave = region.wave
            if wave.kind != "none":
                if not x0 <= wave.x0 <= x1:
                    _fail(f"{rpath}.wave.x0", f"outside the region x = [{x0:g}, {x1:g}]", got=wave.x0)
                depth = region.level - float(bed.h(np.array([wave.x0]))[0])
                if not depth > 0:
                    _fail(f"{rpath}.wave.x0", "the bed is above the level there (no depth for the wave)",
                          got=wave.x0)
                if not region.level + wave.height < d.z_top:
                    _fail(f"{rpath}.wave.height", f"crest above domain.z_top = {d.z_top:g}",
                          got=wave.height)
                trail = x0 if wave.direction > 0 else x1   # the end the wave runs away from
                if wave.rows == "displaced" and not region.level > float(bed.h(np.array([trail]))[0]):
                    _fail(f"{rpath}.wave.rows", f"'displaced' moves the water behind the wave "
                          f"towards it, so the region's trailing end (x = {trail:g} m) must be "
                          f"under water; use 'fill' or 'still' here", got=wave.rows)
            spans.append((x0, x1, i))
        spans.sort()
        for (a0, a1, i), (b0, b1, j) in zip(spans, spans[1:]):
            if b0 < a1:
                _fail(f"fluid[{max(i, j)}].x", f"overlaps fluid[{min(i, j)}].x = [{a0:g}, {a1:g}]",
                      got=[b0, b1])
        if self.transform.kind == "sigma":
            _check_sigma(self.transform, d, self.resolution.dx, self.fluid)
        for i, gauge in enumerate(self.output.gauges):
            if not d.x_min < gauge.x < d.x_max:
                _fail(f"output.gauges[{i}].x", "gauge outside the domain", got=gauge.x,
                      allowed=f"{d.x_min:g} < x < {d.x_max:g}")
        for i, probe in enumerate(self.output.probes):
            if not d.x_min <= probe.x <= d.x_max:
                _fail(f"output.probes[{i}].x", "probe outside the domain", got=probe.x,
                      allowed=f"{d.x_min:g} <= x <= {d.x_max:g} (a wall sensor sits at the wall)")
            if not bed.h(np.array([probe.x]))[0] <= probe.z <= d.z_top:
                _fail(f"output.probes[{i}].z", "probe below the bed or above domain.z_top",
                      got=probe.z, allowed=f"bed {bed.h(np.array([probe.x]))[0]:g} <= z <= {d.z_top:g}")


#: the measured stability envelope the sigma map must stay in (README, "Stability at the extremes"):
#: the proposed scheme's still ellipsoidal tank is stable to alpha = 4, the cosine bed to
#: max |s| = max |h'| = 1.0 (R = 8 cm, Lx = 50 cm); both at t = 10 s (bench/paper_hydrostatics.py)
SIGMA_ALPHA_MAX = 4.0
SIGMA_SLOPE_MAX = 1.0


def _check_sigma(spec, domain, dx, regions):
    """Refuse a sigma map (METHOD.md §8) beyond the measured envelope: alpha = H_hat / D_e above
    SIGMA_ALPHA_MAX anywhere in the domain (water may reach any column: the shoreline blend's cap
    H_hat / D_min over dry land included), or a bed slope s = alpha' z + beta' above SIGMA_SLOPE_MAX
    at the bed or the level of a fluid region."""
    t = spec.build()
    bed = t.bottom
    xs = np.linspace(domain.x_min, domain.x_max,
                     int(min(400_001, max(201, 8 * (domain.x_max - domain.x_min) / dx + 1))))
    alpha = t.alpha(xs)
    k = int(np.argmax(alpha))
    if alpha[k] > SIGMA_ALPHA_MAX:
        D = t.depth(xs[k])
        _fail("transform.H_hat", f"alpha = H_hat / D reaches {alpha[k]:.3g} at x = {xs[k]:g} m "
              f"(the map's depth D = {D:.4g} m{', its cap D_min' if D <= t.D_min else ''}); the "
              f"measured stable range ends at alpha = {SIGMA_ALPHA_MAX:g}: lower H_hat below "
              f"{SIGMA_ALPHA_MAX * D:.4g} m (fewer rows), raise transform.D_min or transform.eta0",
              got=spec.params["H_hat"])
    for i, region in enumerate(regions):
        x0, x1 = region.x
        xw = xs[(xs >= x0) & (xs <= x1)]
        h = bed.h(xw)
        xw, h = xw[region.level > h], h[region.level > h]
        if not xw.size:
            continue
        slope = np.maximum(np.abs(t.s(xw, h)), np.abs(t.s(xw, np.full(xw.shape, region.level))))
        k = int(np.argmax(slope))
        if slope[k] > SIGMA_SLOPE_MAX:
            _fail("transform.bottom", f"the map's bed slope s = alpha' z + beta' reaches {slope[k]:.3g} "
                  f"at x = {xw[k]:g} m in fluid[{i}]; the measured stable range ends at |s| = "
                  f"{SIGMA_SLOPE_MAX:g} (a gentler bed, or a smaller H_hat)")


# --------------------------------------------------------------------------------------------------
# YAML reading, merging and the public entry points

class _Loader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys and reads ``1e-6`` as a float (YAML 1.2, not a string)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}",
                                                        key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


class _Dumper(yaml.SafeDumper):
    """SafeDumper that quotes strings such as ``"1e-08"`` which :class:`_Loader` would read as floats."""


for _cls in (_Loader, _Dumper):
    _cls.add_implicit_resolver("tag:yaml.org,2002:float",
                               re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
                               list("-+0123456789"))


def _load(text: str, name: str) -> dict:
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{name}:{mark.line + 1}:{mark.column + 1}" if mark else name
        what = "YAML error" if isinstance(exc, yaml.constructor.ConstructorError) else "YAML syntax error"
        problem = " ".join(p for p in (exc.context, exc.problem) if p)
        raise CaseError(f"{where}: {what}: {problem}", where) from None
    except yaml.YAMLError as exc:
        raise CaseError(f"{name}: YAML error: {exc}", name) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        _fail(name, "a case file must hold a mapping of keys", got=type(data).__name__)
    return data


def load_yaml(path: str | os.PathLike) -> dict:
    """Read a YAML case file.

    Parameters
    ----------
    path : str or PathLike

    Returns
    -------
    dict
        The parsed mapping (``{}`` for an empty file).

    Raises
    ------
    CaseError
        For a missing or unreadable file, a YAML syntax error (the message names the file and line),
        duplicate keys, or a top level that is not a mapping.
    """
    name = os.fspath(path)
    try:
        text = Path(name).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CaseError(f"{name}: case file not found", name) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{name}: cannot read the case file: {exc}", name) from None
    return _load(text, name)


#: the commented default case (``sph2mpi/default_case.yaml``)
DEFAULT_CASE_TEXT: str = resources.files(__package__).joinpath("default_case.yaml").read_text("utf-8")
_DEFAULT = _load(DEFAULT_CASE_TEXT, "default_case.yaml")


class _Item(int):
    """A list index in ``--set`` overrides (``fluid[0].level=...``): merged into that list item."""


def _merge(default: Any, user: Any, path: str = "") -> Any:
    """User over default: see the module docstring for the rules; a mapping of :class:`_Item`
    keys (from :func:`dotted_overrides`) is merged into those items of the default's list."""
    if path == "solver":
        return {**_flatten_options(default, path), **_flatten_options(user, path)}
    if isinstance(user, Mapping) and user and all(isinstance(k, _Item) for k in user):
        items = list(default) if isinstance(default, (list, tuple)) else []
        for k, value in user.items():
            if not 0 <= k < len(items):
                _fail(f"{path}[{k}]", f"no such item: {path} has {len(items)} "
                      f"(indices 0 to {len(items) - 1})" if items else f"no such item: {path} "
                      f"is not a list here")
            items[k] = _merge(items[k], value, f"{path}[{k}]")
        return items
    if not (isinstance(default, Mapping) and isinstance(user, Mapping)):
        return copy.deepcopy(user)
    if "kind" in user and user["kind"] != default.get("kind"):
        return copy.deepcopy(dict(user))
    out = copy.deepcopy(dict(default))
    for key, value in user.items():
        out[key] = _merge(default[key], value, _join(path, key)) if key in default else copy.deepcopy(value)
    return out


def dotted_overrides(pairs) -> dict:
    """``["resolution.dx=0.02", "time.end=5"]`` -> ``{"resolution": {"dx": 0.02}, "time": {"end": 5}}``
    (each value read as YAML); a list item is addressed by its index, ``fluid[0].wave.rows=still``
    (merged into that item of the case's list). Raises :class:`CaseError` naming a malformed pair."""
    out: dict = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        parts = []
        for part in key.strip().split("."):
            m = re.fullmatch(r"([A-Za-z_]\w*)((?:\[\d+\])*)", part)
            if not m:
                parts = []
                break
            parts += [m.group(1)] + [_Item(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
        if not sep or not parts:
            _fail("--set", "expects KEY=VALUE with a dotted key, e.g. resolution.dx=0.02 or "
                  "fluid[0].level=0.3", got=pair)
        try:
            value = yaml.load(text, Loader=_Loader)
        except yaml.YAMLError:
            _fail(f"--set {key}", "the value is not valid YAML", got=text)
        node = out
        for name in parts[:-1]:
            node = node.setdefault(name, {})
            if not isinstance(node, dict):
                _fail(f"--set {key}", f"{name!r} was already set to a value, not a mapping")
        node[parts[-1]] = value
    return out


def parse_case(source: str | os.PathLike | Mapping, quick: bool = False,
               overrides: Mapping | None = None) -> Case:
    """Parse and validate a case.

    Parameters
    ----------
    source : str, PathLike or mapping
        Path of a YAML case file, or an already-parsed mapping. It is merged over the default case
        (:data:`DEFAULT_CASE_TEXT`; user wins, lists replace, a changed ``kind`` replaces its mapping,
        ``solver`` merges option by option).
    quick : bool
        Merge the case's ``quick:`` block (a coarse, short variant: any case keys, same rules)
        over it first; an error if the case has none. Without ``quick`` the block is ignored
        (but it must be a mapping).
    overrides : mapping, optional
        Case keys merged over everything else (same rules), e.g. from ``--set KEY=VALUE``.

    Returns
    -------
    Case
        With :attr:`Case.source` set to the merged case as YAML text.

    Raises
    ------
    CaseError
        For any invalid, unknown or ill-typed key; the one-line message starts with the key path.
    """
    if isinstance(source, Mapping):
        raw = source
    elif isinstance(source, (str, os.PathLike)):
        if isinstance(source, str) and "\n" in source:
            _fail("source", "parse_case takes a path or a mapping, not YAML text", got=source)
        raw = load_yaml(source)
    else:
        _fail("source", "must be a path or a mapping", got=source)
    if isinstance(raw, Mapping) and "quick" in raw:
        raw = dict(raw)
        variant = raw.pop("quick")
        if not isinstance(variant, Mapping):
            _fail("quick", "must be a mapping of case keys (the coarse, short variant)", got=variant)
        if quick:
            if "quick" in variant:
                _fail("quick.quick", "a quick variant cannot have its own quick variant")
            raw = _merge(raw, variant, "")
    elif quick:
        _fail("quick", "this case has no quick variant (a 'quick:' block of case keys)")
    if overrides:
        raw = _merge(raw, overrides, "")
    case = Case._from_yaml(_merge(_DEFAULT, raw), "")
    return dataclasses.replace(case, source=yaml.dump(case.to_dict(), Dumper=_Dumper, sort_keys=False,
                                                      default_flow_style=None))
