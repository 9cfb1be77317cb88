"""Checks that involve keys of several sections of a case (run by :class:`~sph2mpi.case.schema.Case`).

Fluid regions against the domain and the bed, gauges and probes, the sigma map's measured stability
envelope, and whether the case's particles fit into this machine's memory.
"""

import os

import numpy as np

from sph2mpi.case.errors import refuse
from sph2mpi.scene.layout import estimate_particles

#: the measured envelope the sigma map must stay in (docs/validation.md, "Flat particles beyond
#: alpha = 4"): the proposed scheme's still ellipsoidal tank is stable to alpha = 16
#: (bench/paper_hydrostatics.py, bench/flat_particles.py); the Synolakis run-up runs to its end on
#: constant alpha 6-16 and on sigma to alpha 16, but sigma's run-up over the dry beach is right
#: (R/d 0.079, lab 0.076) only to alpha = 8: at 16 it is 0.208 (bench/runup_savings.py); the
#: cosine bed to max |s| = max |h'| = 1.0 (R = 8 cm, Lx = 50 cm) at t = 10 s
SIGMA_ALPHA_MAX = 8.0
SIGMA_SLOPE_MAX = 1.0
#: memory of a run per particle [bytes]: 5.6 kB, measured (issue 21; bench/step.py, bench/results/step.csv)
BYTES_PER_PARTICLE = 5.6e3


def check_case(case):
    d, dx = case.domain, case.resolution.dx
    bed = case.transform.build_bottom()
    for i, region in enumerate(case.fluid):
        key, (x0, x1), level, wave = f"fluid[{i}]", region.x, region.level, region.wave
        if x0 < d.x_min or x1 > d.x_max:
            refuse(f"{key}.x", "outside the domain", got=list(region.x),
                   allowed=f"domain.x_min = {d.x_min:g} <= x0 < x1 <= domain.x_max = {d.x_max:g}")
        h = bed.h(np.linspace(x0, x1, int(min(100_001, max(201, 8 * (x1 - x0) / dx + 1)))))
        if np.all(level <= h):
            refuse(f"{key}.level", f"below the bottom everywhere in x = [{x0:g}, {x1:g}] "
                   f"(bed from {h.min():g} to {h.max():g})", got=level)
        if not level < d.z_top:
            refuse(f"{key}.level", f"must be below domain.z_top = {d.z_top:g}", got=level)
        if wave.kind != "none":
            if not x0 <= wave.x0 <= x1:
                refuse(f"{key}.wave.x0", f"outside the region x = [{x0:g}, {x1:g}]", got=wave.x0)
            if not level > float(bed.h(np.array([wave.x0]))[0]):
                refuse(f"{key}.wave.x0", "the bed is above the level there (no depth for the wave)",
                       got=wave.x0)
            if not level + wave.height < d.z_top:
                refuse(f"{key}.wave.height", f"crest above domain.z_top = {d.z_top:g}", got=wave.height)
            trail = x0 if wave.direction > 0 else x1   # the end the wave runs away from
            if wave.rows == "displaced" and not level > float(bed.h(np.array([trail]))[0]):
                refuse(f"{key}.wave.rows", f"'displaced' moves the water behind the wave towards it, "
                       f"so the region's trailing end (x = {trail:g} m) must be under water; use 'fill' "
                       f"or 'still' here", got=wave.rows)
    spans = sorted((r.x[0], r.x[1], i) for i, r in enumerate(case.fluid))
    for (a0, a1, i), (b0, b1, j) in zip(spans, spans[1:]):
        if b0 < a1:
            (k, span), (m, other) = sorted(((i, [a0, a1]), (j, [b0, b1])), reverse=True)
            refuse(f"fluid[{k}].x", f"overlaps fluid[{m}].x = [{other[0]:g}, {other[1]:g}]", got=span)
    if case.refinement.enabled and case.particle_mass != "constant":
        refuse("refinement.enabled", "splitting and merging keep each particle's mass; needs "
               "particle_mass: constant", got=True)
    ds = case.stabilisation.ds
    if ds.enabled and ds.stretch == "column" and case.transform.kind != "sigma":
        refuse("stabilisation.ds.stretch", "'column' measures the stretch of sigma's columns; "
               f"needs transform.kind: sigma (here {case.transform.kind}), or use 'none'", got="column")
    if case.transform.kind == "sigma":
        _check_sigma(case.transform, d, dx, case.fluid)
    for i, gauge in enumerate(case.output.gauges):
        if not d.x_min < gauge.x < d.x_max:
            refuse(f"output.gauges[{i}].x", "gauge outside the domain", got=gauge.x,
                   allowed=f"{d.x_min:g} < x < {d.x_max:g}")
    for i, probe in enumerate(case.output.probes):
        if not d.x_min <= probe.x <= d.x_max:
            refuse(f"output.probes[{i}].x", "probe outside the domain", got=probe.x,
                   allowed=f"{d.x_min:g} <= x <= {d.x_max:g} (a wall sensor sits at the wall)")
        h = float(bed.h(np.array([probe.x]))[0])
        if not h <= probe.z <= d.z_top:
            refuse(f"output.probes[{i}].z", "probe below the bed or above domain.z_top", got=probe.z,
                   allowed=f"bed {h:g} <= z <= {d.z_top:g}")
        if not (h <= probe.z - probe.diameter / 2 and probe.z + probe.diameter / 2 <= d.z_top):
            refuse(f"output.probes[{i}].diameter", "the sensor's face reaches below the bed or above "
                   "domain.z_top", got=probe.diameter,
                   allowed=f"<= {2 * min(probe.z - h, d.z_top - probe.z):g} m at z = {probe.z:g}")
    _check_memory(case)
    return case


def _check_sigma(spec, domain, dx, regions):
    """Refuse a sigma map (METHOD.md §8) beyond the measured envelope: alpha = H_hat / D_e above
    SIGMA_ALPHA_MAX anywhere in the domain (water may reach any column: the shoreline blend's cap
    H_hat / D_min over dry land included), or a bed slope s = alpha' z + beta' above SIGMA_SLOPE_MAX
    at the bed or the level of a fluid region."""
    t = spec.build()
    xs = np.linspace(domain.x_min, domain.x_max,
                     int(min(400_001, max(201, 8 * (domain.x_max - domain.x_min) / dx + 1))))
    alpha = t.alpha(xs)
    k = int(np.argmax(alpha))
    if alpha[k] > SIGMA_ALPHA_MAX:
        D = t.depth(xs[k])
        refuse("transform.H_hat", f"alpha = H_hat / D reaches {alpha[k]:.3g} at x = {xs[k]:g} m "
               f"(the map's depth D = {D:.4g} m{', its cap D_min' if D <= t.D_min else ''}); the "
               f"measured range ends at alpha = {SIGMA_ALPHA_MAX:g}: lower H_hat below "
               f"{SIGMA_ALPHA_MAX * D:.4g} m (fewer rows), raise transform.D_min or transform.eta0",
               got=spec.params["H_hat"])
    for i, region in enumerate(regions):
        xw = xs[(xs >= region.x[0]) & (xs <= region.x[1])]
        h = t.bottom.h(xw)
        xw, h = xw[region.level > h], h[region.level > h]
        if xw.size:
            slope = np.maximum(np.abs(t.s(xw, h)), np.abs(t.s(xw, np.full(xw.shape, region.level))))
            k = int(np.argmax(slope))
            if slope[k] > SIGMA_SLOPE_MAX:
                refuse("transform.bottom", f"the map's bed slope s = alpha' z + beta' reaches "
                       f"{slope[k]:.3g} at x = {xw[k]:g} m in fluid[{i}]; the measured stable range "
                       f"ends at |s| = {SIGMA_SLOPE_MAX:g} (a gentler bed, or a smaller H_hat)")


def available_memory() -> float | None:
    """This machine's available memory [bytes]: MemAvailable of /proc/meminfo, else os.sysconf; None if
    unknown."""
    try:
        with open("/proc/meminfo") as f:
            return next(float(ln.split()[1]) * 1024 for ln in f if ln.startswith("MemAvailable:"))
    except (OSError, StopIteration, ValueError, IndexError):
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def _check_memory(case):
    """Refuse a case whose particles (estimated from the case, nothing allocated) need more memory
    than this machine has available, at :data:`BYTES_PER_PARTICLE`."""
    d, res = case.domain, case.resolution
    n = estimate_particles(case.transform.build(), d.x_min, d.x_max, d.z_top, res.dx, res.n_wall_layers,
                           [(r.x[0], r.x[1], r.level) for r in case.fluid])
    need, have = n * BYTES_PER_PARTICLE, available_memory()
    if have is not None and need > have:
        refuse("resolution.dx", f"about {n:.3g} particles (fluid and wall dummies) need about "
               f"{need / 1e9:.3g} GB at {BYTES_PER_PARTICLE / 1e3:g} kB per particle (measured, issue 21), "
               f"more than the {have / 1e9:.3g} GB this machine has available (MemAvailable)",
               got=res.dx)
