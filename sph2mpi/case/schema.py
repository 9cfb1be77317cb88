"""The case schema: every key's type, bound, default and one-line meaning, in one place (pydantic v2).

Each section is a frozen pydantic dataclass, each key a field: its type (allowed values: a ``Literal``
of the list owned by the module that implements them), its bounds, its default and its description
(what it is, its unit). ``--print-default-case`` is generated from the fields
(:mod:`sph2mpi.case.default_text`); why the defaults are what they are: ``docs/case_defaults.md``.
Checks across keys are ``model_validator``s (those across sections: :mod:`sph2mpi.case.checks`).
"""

import dataclasses
import math
import re
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Any, ClassVar, Literal, Mapping, TypeVar

from pydantic import (AfterValidator, ConfigDict, Field, PlainSerializer, StrictBool, StrictFloat, StrictInt,
                      StrictStr, model_serializer, model_validator)
from pydantic.dataclasses import dataclass

from sph2mpi.case.checks import check_case
from sph2mpi.case.errors import refuse
from sph2mpi.core.bottoms import BOTTOMS, Bottom, make_bottom
from sph2mpi.core.kernels import KERNELS
from sph2mpi.core.transforms import TRANSFORMS, Transform, make_transform
from sph2mpi.io.diagnostics import GAUGE_ESTIMATORS, SHORELINE_COLUMNS
from sph2mpi.io.fields import OUTPUT_FIELDS
from sph2mpi.isph.advection import PARTICLE_MASSES
from sph2mpi.isph.boundaries import WALL_SOURCES
from sph2mpi.isph.free_surface import SURFACE_PRESSURES
from sph2mpi.isph.bed_friction import BED_FRICTION
from sph2mpi.isph.schemes import MOMENTS, SCHEMES
from sph2mpi.isph.stabilisation import (DS_STRETCHES, DS_WALLS, XSPH_CORRECTIONS, XSPH_TARGETS,
                                        XSPH_WALLS)
from sph2mpi.scene.layout import ROW_LAYOUTS
from sph2mpi.scene.waves import SOLITARY_THEORIES, WAVES

section = dataclass(frozen=True, config=ConfigDict(extra="forbid", allow_inf_nan=False))
Real, Int, Bool = StrictFloat, StrictInt, StrictBool          # ints count as reals; bools as neither
Name = Annotated[StrictStr, Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")]
V = TypeVar("V")
ReadOnly = Annotated[Mapping[str, V], AfterValidator(MappingProxyType), PlainSerializer(dict)]


def key(default, description, **constraints) -> Any:
    """A key: its default (``...``: none, the key is required), its description, bounds and title."""
    return Field(default, description=description, **constraints)


def sub(cls, description) -> Any:
    return Field(default_factory=cls, description=description)


def one_of(names) -> Any:
    return Literal[tuple(names)]


def _unique(values):
    for i, v in enumerate(values):
        if v in values[:i]:
            refuse(f"[{i}]", "listed twice", got=v)
    return values


@section
class Domain:
    x_min: Real = key(0.0, "real x [m] of the left side wall (its dummy columns lie at x < x_min)")
    x_max: Real = key(0.5, "real x [m] of the right side wall; > x_min")
    z_top: Real = key(0.5, "real height [m] of the side-wall dummy columns (METHOD.md §6.1); above every "
                      "fluid level")
    wall_source: one_of(WALL_SOURCES) = key("copy", title="wall source velocity", description=(
        "the wall dummies' velocity in the PPE source's divergence (METHOD.md §5 steps 6-7): the Shepard "
        "copy of v* (note A), or impermeable: that copy with the wall-normal part of the flow v^N mirrored"))

    @model_validator(mode="after")
    def _check(self):
        if not self.x_max > self.x_min:
            refuse("x_max", f"must be > domain.x_min = {self.x_min:g}", got=self.x_max)
        return self


@section
class Resolution:
    dx: Real = key(0.01, "particle spacing [m] in ANALYSIS space (METHOD.md §4.1); the real vertical "
                   "spacing is dx/alpha", gt=0)
    kernel: one_of(KERNELS) = key("wendland_c2", "smoothing kernel (" + "; ".join(
        f"{k}: h = {v.h_ratio:g} dx, support {v.support:g} h" for k, v in KERNELS.items()) + ")")
    h_ratio: Real | None = key(None, "h = h_ratio dx; null = the kernel's own ratio (at most 4: a "
                               "support radius of 8-12 dx, 200-450 neighbours)", gt=0, le=4)
    wall_layers: Int | None = key(None, "dummy layers behind every wall (METHOD.md §6.1); null = "
                                  "ceil(support radius / dx)", ge=1)

    @property
    def smoothing_length(self) -> float:
        """``h = h_ratio dx`` [m, analysis space] (the kernel's ratio when ``h_ratio`` is null)."""
        return KERNELS[self.kernel].smoothing_length(self.dx, self.h_ratio)

    @property
    def n_wall_layers(self) -> int:
        """Dummy layers: ``wall_layers``, or ``ceil(r_c / dx)`` (3 for Wendland C2, METHOD.md §6.1)."""
        if self.wall_layers is not None:
            return self.wall_layers
        return max(1, math.ceil(KERNELS[self.kernel].support_radius(self.smoothing_length) / self.dx - 1e-9))


def _param(value, name, lists):
    """A transform/bottom parameter: a number, or (``lists``) a nested list of numbers -> tuple."""
    if lists and isinstance(value, (list, tuple)):
        return tuple(_param(v, f"{name}[{i}]", lists) for i, v in enumerate(value))
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        refuse(name, "must be a number", got=value)
    if not math.isfinite(value):
        refuse(name, "must be finite", got=float(value))
    return float(value)


class _Kind:
    """A section ``{kind: ..., **parameters}``, stored as ``kind`` and ``params`` and written back flat.
    The parameters are checked by sph2mpi.core's builders, whose ValueError (``"<param> must be > 0,
    got -1.0"``, ``"... parameter(s) '<param>' ..."``) is turned into an error naming that key."""

    KEYS: ClassVar[str] = "kind and the kind's parameters"

    @model_validator(mode="before")
    @classmethod
    def _split(cls, data):
        if not isinstance(data, Mapping):
            return data
        if "kind" not in data:
            refuse("kind", "missing required key", allowed=list(cls.REGISTRY))
        keep = {k: v for k, v in data.items() if k in ("kind", "bottom")}
        return {**keep, "params": {k: _param(v, k, cls.REGISTRY is BOTTOMS) for k, v in data.items()
                                   if k not in keep}}

    @model_validator(mode="after")
    def _check(self):
        try:
            self.build()
        except ValueError as exc:
            first, _, rest = str(exc).partition(" ")
            if first in self.params:
                problem, sep, got = rest.rpartition(", got ")
                refuse(first, f"{problem} (got {got})" if sep else rest)
            m = re.search(r"parameter(?:\(s\))? '(\w+)'", str(exc))
            refuse(m[1] if m else "", str(exc))
        return self

    @model_serializer(mode="wrap")
    def _flat(self, handler):
        data = handler(self)
        return {"kind": data.pop("kind"), **data.pop("params"), **data}


@section
class BottomSpec(_Kind):
    REGISTRY: ClassVar = BOTTOMS
    kind: one_of(BOTTOMS) = key("flat", title="bottom kind", description=(
        "bed profile h(x) [m, real z] (METHOD.md §3.5, eq. 28) and its parameters [m]: flat: z0; cosine: R, "
        "Lx (h = R cos(2 pi x / Lx)); piecewise_linear: points [[x, h], ...] (x increasing), smooth_width "
        "(half-width of the C2 smoothing of each kink); tabulated: x [...], h [...] (cubic spline)"))
    params: ReadOnly[Any] = Field(default_factory=lambda: MappingProxyType({"z0": 0.0}))

    def build(self) -> Bottom:
        return make_bottom(self.kind, **self.params)


@section
class TransformSpec(_Kind):
    REGISTRY: ClassVar = TRANSFORMS
    KEYS: ClassVar[str] = "kind, bottom and the kind's parameters"
    kind: one_of(TRANSFORMS) = key("identity", title="transform kind", description=(
        "vertical map z_hat = alpha(x) z + beta(x) (METHOD.md §3.5, §8), its parameters beside kind: "
        "identity; ellipsoidal: alpha (or H_hat, H [m]: alpha = H_hat/H); bottom_fitted (beta = -h); "
        "bottom_fitted_ellipsoidal: as ellipsoidal, beta = -alpha h; sigma: eta0 (still level), H_hat (its "
        "z_hat), D_min (the map's smallest depth) [m]. bottom_fitted* and sigma use bottom"))
    params: ReadOnly[Any] = Field(default_factory=lambda: MappingProxyType({}))
    bottom: BottomSpec = sub(BottomSpec, "the bed; identity and ellipsoidal: flat at z = 0 only")

    @model_validator(mode="after")
    def _check(self):
        bed = self.bottom
        if not TRANSFORMS[self.kind].needs_bottom and (bed.kind, bed.params.get("z0", 0.0)) != ("flat", 0.0):
            shaped = [k for k, c in TRANSFORMS.items() if c.needs_bottom]
            refuse("bottom", f"transform {self.kind!r} has a flat bed at z = 0; use "
                   f"{', '.join(shaped[:-1])} or {shaped[-1]} for a shaped bottom",
                   got={"kind": bed.kind, **bed.params})
        return super()._check()

    def build_bottom(self) -> Bottom:
        """The real bed ``h(x)`` (``Flat(0)`` for identity and ellipsoidal)."""
        return self.bottom.build()

    def build(self) -> Transform:
        bottom = self.build_bottom() if TRANSFORMS[self.kind].needs_bottom else None
        return make_transform(self.kind, bottom=bottom, **self.params)


@section
class Wave:
    kind: one_of(WAVES) = key("none", "initial wave (sph2mpi.scene.waves); solitary needs height and x0, "
                              "standing (at rest, eta = height cos(2 pi (x - x0) / wavelength)) also "
                              "wavelength", title="wave")
    height: Real | None = key(None, "crest height [m] above the level", gt=0)
    x0: Real | None = key(None, "real x [m] of the crest at t = 0, inside the region")
    wavelength: Real | None = key(None, "wavelength [m] of a standing wave (twice the tank length "
                                  "for the first sloshing mode)", gt=0)
    direction: Int = key(1, "1: the wave moves towards +x; -1: towards -x", ge=-1, le=1)
    theory: one_of(SOLITARY_THEORIES) = key("first_order", title="solitary wave theory", description=(
        "the solitary wave's shape, celerity and velocity: first order (Boussinesq, the initial condition "
        "of Synolakis 1987) or third order in H/d (Grimshaw 1971, Fenton 1972; sph2mpi.scene.waves)"))
    rows: one_of(ROW_LAYOUTS) = key("displaced", title="wave row layout", description=(
        "the columns under the wave (sph2mpi.scene.layout): the still particles displaced, rows of dx "
        "filled up to the surface, or the still row count stretched to it"))

    @model_validator(mode="after")
    def _check(self):
        needed = {"none": (), "solitary": ("height", "x0"),
                  "standing": ("height", "x0", "wavelength")}[self.kind]
        for name in needed:
            if getattr(self, name) is None:
                refuse(name, f"required by wave kind {self.kind!r}")
        if self.kind != "solitary" and self.theory != "first_order":
            refuse("theory", "only a solitary wave has one", got=self.theory)
        if self.kind != "standing" and self.wavelength is not None:
            refuse("wavelength", "only a standing wave has one", got=self.wavelength)
        if self.kind != "none" and self.direction == 0:
            refuse("direction", "must be 1 (towards +x) or -1", got=0)
        return self


@section
class FluidRegion:
    x: tuple[Real, Real] = key(..., "[x0, x1], real [m], x0 < x1, inside the domain")
    level: Real = key(..., "real z [m] of the still surface: above the bed somewhere, below z_top")
    velocity: tuple[Real, Real] = key((0.0, 0.0), "initial real velocity (u, w) [m/s]")
    wave: Wave = sub(Wave, "an initial wave on the region")

    @model_validator(mode="after")
    def _check(self):
        if not self.x[0] < self.x[1]:
            refuse("x", "needs x0 < x1", got=list(self.x))
        return self


@section
class BedFriction:
    kind: one_of(BED_FRICTION) = key("none", "the bed's wall shear on the bottom-row particles "
                                     "(sph2mpi.isph.bed_friction): none, or the log law of the wall",
                                     title="bed friction")
    roughness: Real = key(0.0, "equivalent sand roughness k_s [m] of the bed (0: smooth)", ge=0)


@section
class Physics:
    rho: Real = key(1000.0, "reference density rho0 [kg/m^3]", gt=0)
    nu: Real = key(1.0e-6, "kinematic viscosity [m^2/s]", ge=0)
    gravity: Real = key(9.81, "gravitational acceleration g [m/s^2], pointing to -z", ge=0)
    bed_friction: BedFriction = sub(BedFriction, "wall shear of the bed's unresolved boundary layer")

    @model_validator(mode="after")
    def _check(self):
        f = self.bed_friction
        if f.kind != "none" and f.roughness == 0 and self.nu == 0:
            refuse("bed_friction.roughness", "0 (a smooth bed) needs physics.nu > 0; give the bed a "
                   "roughness k_s > 0 [m]", got=0)
        return self


@section
class FreeSurface:
    threshold: Real = key(1.7, "d < threshold: free-surface particle (Dirichlet)", gt=0, lt=2)
    splash: Real = key(0.4, "d < splash: splash particle (p = 0, no SPH(2)); < threshold", ge=0)
    min_neighbors: Int = key(8, "fewer neighbours than this: splash particle", ge=0)
    scan: Bool = key(False, "confirm each candidate by a real-space scan of the cone of 45 degrees around "
                     "its outward normal (Marrone et al. 2010)")
    scan_min_div: Real = key(1.5, "with scan: a candidate with d below this is a free-surface particle whatever "
                             "the scan sees (sph2mpi.isph.free_surface)", ge=0, lt=2)
    pressure: one_of(SURFACE_PRESSURES) = key("zero", title="free-surface pressure", description=(
        "Dirichlet value of the free-surface particles: 0 (the seed's), rho g dx / (2 alpha), or rho g V / "
        "(2 dx) with V their real volume, or dynamic: V / (2 s) |grad p| with s their spacing along the "
        "surface and the previous step's pressure, the pressure at their depth below a surface at p = 0 "
        "(sph2mpi.isph.free_surface)"))

    @model_validator(mode="after")
    def _check(self):
        if not self.splash < self.threshold:
            refuse("splash", f"must be < free_surface.threshold = {self.threshold:g}", got=self.splash)
        if not self.scan_min_div <= self.threshold:
            refuse("scan_min_div", f"must be <= free_surface.threshold = {self.threshold:g}",
                   got=self.scan_min_div)
        return self


@section
class OPS:
    enabled: Bool = key(False, "run OPS every step")
    A: Real = key(2.0, "diffusion coefficient, D = A h |v_hat| dt", gt=0)
    max_shift: Real = key(0.1, "limiter |delta r_hat| <= max_shift dx [dx]", gt=0, le=0.5)
    R: Real = key(0.2, "tensile-correction amplitude", ge=0)
    n: Int = key(4, "tensile-correction exponent", ge=1)
    velocity_correction: Bool = key(False, "v += (dr_hat . grad_hat) v after each shift")


@section
class DS:
    enabled: Bool = key(False, "run DS every step")
    d_ds: Real = key(0.8, "minimum pair distance restored [dx]", gt=0, lt=1)
    walls: one_of(DS_WALLS) = key("pair", "what DS keeps fluid particles from: each wall dummy "
                                  "(pair direction), or the wall line (no bed friction)", title="DS walls")
    stretch: one_of(DS_STRETCHES) = key("none", "the pair distance in the plain metric, or in the "
                                        "metric of the water column's stretch (sigma only)",
                                        title="DS stretch")


@section
class XSPH:
    enabled: Bool = key(False, "run XSPH every step")
    epsilon: Real = key(0.05, "XSPH coefficient", ge=0, le=0.5)
    target: one_of(XSPH_TARGETS) = key("velocity", "what is smoothed: the stored velocity, or only the "
                                       "advection velocity", title="XSPH target")
    walls: one_of(XSPH_WALLS) = key("none", "what the wall dummies add: nothing, or the mirrored (no-slip) "
                                    "velocity", title="XSPH walls")
    correction: one_of(XSPH_CORRECTIONS) = key("none", (
        "none: the classic average; linear: minus its first-moment term, so a linear velocity field "
        "is left as it is where the kernel is cut by the surface (sph2mpi.isph.stabilisation)"),
        title="XSPH correction")


@section
class Stabilisation:
    gamma: Real = key(0.0, "density relaxation of the PPE source, gamma rho0 (1 - n/n0) / dt^2 (METHOD.md "
                      "§5.1); 0 = off", ge=0, lt=1)
    sound_speed: Real = key(0.0, (
        "artificial sound speed c [m/s] of the PPE's compressible term: lap p - p/(c dt)^2 = ... - "
        "p^n/(c dt)^2 on interior rows away from the surface, so that an impact rises over the time sound "
        "takes to cross the stencil (sph2mpi.isph.pressure); experimental: a dam break grows unstable "
        "with it (docs/wall_loads.md); 0 = incompressible (off)"), ge=0)
    ops: OPS = sub(OPS, "optimized particle shifting in analysis space (METHOD.md §7.1)")
    ds: DS = sub(DS, "dynamic stabilisation, pairwise repulsion (METHOD.md §7.2)")
    xsph: XSPH = sub(XSPH, "XSPH velocity smoothing (METHOD.md §7.3)")


@section
class Time:
    end: Real = key(1.0, "end time [s]", ge=0)
    cfl: Real = key(0.1, "C_CFL in dt <= C_CFL dx / max|v_hat|", gt=0, le=1)
    viscous: Real = key(0.125, "coefficient of dx^2 / (nu max(alpha^2 + s^2))", gt=0, le=1)
    gravity_wave: Real = key(0.25, "coefficient of sqrt(h / (alpha_max g))", gt=0, le=1)
    dt_max: Real = key(5.0e-4, "largest dt [s]", gt=0)
    fixed_dt: Bool = key(False, "true: dt = dt_max every step; false: adaptive")


@section
class Gauge:
    name: Name = key(..., "unique over gauges and probes", title="gauge name")
    x: Real = key(..., "real x [m], strictly inside the domain")


@section
class Probe:
    name: Name = key(..., "unique over gauges and probes", title="probe name")
    x: Real = key(..., "real x [m], inside the domain (a wall sensor: on the wall)")
    z: Real = key(..., "real z [m], between the bed and domain.z_top")
    diameter: Real = key(0.0, ("diameter [m] of the sensor's face, a vertical disc centred at (x, z): the "
                               "probe reads the mean over it, each height weighted by the disc's chord "
                               "(sph2mpi.io.diagnostics.pressure_probes); 0: the pressure at the point"), ge=0)


@section
class Shoreline:
    landward: Literal["none", "+x", "-x"] = key("none", (
        "run-up gauge: where the land rises (+x or -x); adds the columns shoreline_x, shoreline_z (real "
        "x [m] of the most landward wet bed particle, the water surface height [m] over it) to the gauge "
        "CSV; none: off"), title="landward direction")
    min_neighbors: Int = key(2, "fluid particles within the kernel support that make a bed particle wet "
                             "(sph2mpi.io.diagnostics.shoreline)", ge=0)


@section
class Parallel:
    rebalance_every: Int = key(50, "steps between load-balance checks", ge=1)
    max_imbalance: Real = key(0.1, "rebalance above this max/mean - 1 of fluid counts", ge=0)
    reorder_every: Int = key(50, (
        "steps between putting each rank's particles in column order for memory locality, also "
        "done after every frame (sph2mpi.core.particles.column_order); 0: never"), ge=0)


@section
class Refinement:
    enabled: Bool = key(False, "split and merge fluid particles to keep V_hat near dx^2 "
                        "(sph2mpi.isph.refinement); needs particle_mass: constant")
    split_above: Real = key(1.4, "split a fluid particle whose V_hat exceeds this times dx^2", gt=1)
    merge_below: Real = key(0.6, "merge mutually nearest vertical pairs whose V_hat are both below "
                            "this times dx^2", gt=0, lt=1)

    @model_validator(mode="after")
    def _check(self):
        if not self.split_above > 2 * self.merge_below:
            refuse("merge_below", f"must be below split_above / 2 = {self.split_above / 2:g} (or "
                   "children would merge back and merged pairs split again)", got=self.merge_below)
        return self


@section
class Output:
    directory: StrictStr = key("runs/{name}", "output directory; \"{name}\": the case name")
    interval: Real = key(0.1, "simulated time between frames [s]", gt=0)
    fields: Annotated[tuple[one_of(OUTPUT_FIELDS), ...], AfterValidator(_unique)] = key(
        ("position", "velocity", "pressure", "kind", "id"), title="output field",
        description="particle fields of every frame, each at most once")
    gauges: tuple[Gauge, ...] = key((), "water-level gauges, e.g. [{name: centre, x: 0.25}]")
    probes: tuple[Probe, ...] = key((), "pressure probes (Shepard interpolation; nan where < 10 % of a "
                                    "support is fluid), e.g. [{name: P1, x: 1.61, z: 0.003}]")
    gauge_interval: Real | None = key(None, "time between gauge samples [s]; null = every step", gt=0)
    gauge_estimator: one_of(GAUGE_ESTIMATORS) = key("highest", (
        "how a gauge reads the water level (sph2mpi.io.diagnostics): the highest fluid particle with 5 "
        "fluid neighbours + dx/(2 alpha), the top of the column on the bed, where the kernel sum reaches 1/2 "
        "on the gauge's line, or the fluid volume over it as a depth"))
    progress_interval: Real = key(1.0, "wall-clock seconds between progress lines", ge=0)
    shoreline: Shoreline = sub(Shoreline, "the run-up gauge (sph2mpi.io.diagnostics.shoreline)")

    @model_validator(mode="after")
    def _check(self):
        named = [(f"{kind}[{i}].name", item.name) for kind in ("gauges", "probes")
                 for i, item in enumerate(getattr(self, kind))]
        for k, (path, name) in enumerate(named):
            if name == "time" or name in SHORELINE_COLUMNS:
                refuse(path, f"{name!r} is reserved for the "
                       + ("time column" if name == "time" else "shoreline gauge"), got=name)
            if name in [n for _, n in named[:k]]:
                refuse(path, "duplicate name (gauges and probes share the gauge CSV)", got=name)
        return self


#: the pressure solve's PETSc options (METHOD.md §5.2) and what each is
SOLVER_DEFAULTS = {"ksp_type": ("gmres", "Krylov method (the PPE matrix is non-symmetric)"),
                   "ksp_rtol": (1.0e-8, "relative residual tolerance"),
                   "ksp_max_it": (500, "iteration limit"),
                   "pc_type": ("hypre", "preconditioner package"),
                   "pc_hypre_type": ("boomeramg", "algebraic multigrid (METHOD.md §5.2)"),
                   "pc_rebuild_every": (10, "sph2mpi's, not PETSc's: steps a preconditioner is "
                                        "kept (1: rebuilt every step; docs/performance.md)"),
                   "pc_rebuild_growth": (2.0, "sph2mpi's: rebuilt sooner when a solve takes more "
                                         "than this times the iterations of the one that built "
                                         "it (0: never sooner)"),
                   "initial_guess": ("extrapolated", "sph2mpi's: the solve starts from the last "
                                     "step's pressure (previous) or from it plus dt times its "
                                     "last rate (extrapolated)")}


def option_value(value) -> str:
    """PETSc option value as text: null -> "" (a flag), true/false -> "true"/"false", 1e-08 -> "1e-08"."""
    if value is None or isinstance(value, bool):
        return "" if value is None else str(value).lower()
    return repr(float(value)) if isinstance(value, float) else str(value)


@section
class Case:
    """A validated case; build it with :func:`sph2mpi.case.parse_case` (``Case()`` is the default case).
    ``source``: the merged case as YAML text, for provenance (not compared by ``==``)."""

    name: Name = key("case", "the case's name, \"{name}\" in output.directory", title="case name")
    domain: Domain = sub(Domain, "the tank: two vertical side walls and their height")
    resolution: Resolution = sub(Resolution, "particle spacing, kernel and wall layers")
    transform: TransformSpec = sub(TransformSpec, "vertical coordinate transform and bed")
    fluid: tuple[FluidRegion, ...] = key((FluidRegion(x=(0.0, 0.5), level=0.25),), (
        "water at t = 0: regions filled from the bed up to level for x0 <= x <= x1, not overlapping in x"),
        min_length=1)
    physics: Physics = sub(Physics, "material constants (METHOD.md §9: water)")
    scheme: one_of(SCHEMES) = key("proposed", "operator set (METHOD.md §2.6, seed Table 1): SPH(2) and "
                                  "eq. 10, or eqs. 22 and 8")
    moments: one_of(MOMENTS) = key("real", "where the corrected operators take their Taylor moments: "
                                   "analysis or real displacements (sph2mpi.isph.schemes)")
    particle_mass: one_of(PARTICLE_MASSES) = key("constant", "what a particle keeps when alpha varies "
                                                 "along x (METHOD.md §8 item 2): its mass or its V_hat")
    free_surface: FreeSurface = sub(FreeSurface, "by the analysis position divergence d = div_hat r_hat "
                                    "(METHOD.md §6.2)")
    stabilisation: Stabilisation = sub(Stabilisation, "each item off unless the case asks for it")
    refinement: Refinement = sub(Refinement, "adaptive particle resolution in analysis space")
    time: Time = sub(Time, "time stepping (METHOD.md §5.1): dt = min of the four bounds")
    output: Output = sub(Output, "frames, gauges, progress lines")
    parallel: Parallel = sub(Parallel, "MPI slabs along x: load balance of the fluid particles")
    solver: ReadOnly[StrictStr] = Field(default_factory=lambda: MappingProxyType(
        {k: option_value(v) for k, (v, _) in SOLVER_DEFAULTS.items()}), description=(
        "PETSc options of the pressure solve without the prefix -ppe_; nested maps join with '_' "
        "(pc: {hypre: {type: boomeramg}} is pc_hypre_type); null = a flag; the command line wins"))
    source: Annotated[str, Field(exclude=True)] = dataclasses.field(default="", init=False, compare=False,
                                                                    repr=False)

    _check = model_validator(mode="after")(check_case)

    @property
    def output_dir(self) -> Path:
        return Path(self.output.directory.replace("{name}", self.name))

    def to_dict(self) -> dict:
        """Plain nested dict in the case-file layout; ``parse_case(case.to_dict()) == case``."""
        return self.__pydantic_serializer__.to_python(self, mode="json")
