"""Initial particles of a scene, laid out in analysis space (METHOD.md §6.1, §6.3).

The analysis bed is the line ``z_hat = 0`` for every transform; the side walls are the vertical lines
``x = x_min`` and ``x = x_max`` (the same in both spaces). Columns sit at
``x_c = x_min + (k + 1/2) dx`` (analysis spacing ``dx``), so the domain width must be a multiple of dx.

* Fluid, column-fitted (§6.3, refined): in each column of a region the analysis still-water
  surface is ``zs = alpha(x_c) level + beta(x_c)`` and ``n = round(zs / dx)``. The column
  ``[0, zs]`` is tiled by ``n`` cells with one particle at each centre and ``V_hat = dx * cell``:
  a bottom cell ``[0, dx]`` and a top cell ``[zs - dx, zs]`` of height dx, and ``n - 2`` equal
  cells between them. So, as METHOD.md §6.3 asks, the bottom particle is dx/2 above the bed and the
  top particle dx/2 below the surface in every column (equal Dirichlet depth), and in addition the
  cells tile the column exactly and the bottom cell meets the first dummy cell at the bed. METHOD's
  spacing ``(zs - dx)/(n - 1)`` with ``V_hat = dx * spacing`` does not tile: the number density at
  the bed is then off by ~0.2 % (alpha = 2.5) to 0.3 % (cosine bed), which the density-relaxation
  term (gamma) turns into a spurious flow of ~5e-5 m/s in a still ellipsoidal tank within 0.2 s
  (measured). Columns with ``n = 1`` or ``2`` are split into ``n`` equal cells; ``n = 0`` stays dry.
* Wall/dummy particles (§6.1): ``wall_layers`` rows at ``z_hat = -(m + 1/2) dx`` under the whole
  width including the corners, and ``wall_layers`` columns outside each side wall at
  ``x_wall -+ (k + 1/2) dx`` with rows ``(m + 1/2) dx`` up to the analysis height of the real
  ``z_top``. ``V_hat = dx^2``.

Real positions follow from ``z = (z_hat - beta(x)) / alpha(x)``: dummies follow the real bed.
"""

from dataclasses import dataclass

import numpy as np

from sph2mpi.core.particles import FLUID, WALL, Particles


@dataclass(frozen=True)
class Region:
    """Water from the bed up to the real level ``level`` for ``x0 <= x < x1``, initial velocity;
    ``wave`` (optional) adds its ``eta(x)`` to the level and its ``velocity(x, z)`` to the
    particles' (e.g. a :class:`sph2mpi.scene.waves.SolitaryWave` bound to the bed). ``rows``: how the
    columns under the wave are laid (:func:`_region_columns`): ``"displaced"`` (the default) the
    still water's particles moved by the wave's long-wave displacement (:func:`_displaced`),
    ``"fill"`` rows of ``dx`` up to the wave's surface, ``"still"`` the still water's row count
    stretched to it."""

    x0: float
    x1: float
    level: float
    velocity: tuple = (0.0, 0.0)
    wave: object = None
    rows: str = "displaced"

    def __post_init__(self):
        if self.rows not in ROW_LAYOUTS:
            raise ValueError(f"wave row layout {self.rows!r}; known: {', '.join(ROW_LAYOUTS)}")


#: the wave row layouts of :class:`Region`
ROW_LAYOUTS = ("fill", "still", "displaced")


def build_scene(transform, x_min, x_max, z_top, dx, wall_layers, regions,
                x_range=(-np.inf, np.inf)):
    """Fluid and wall particles of a scene whose column centres lie in ``x_range`` (a rank's slab;
    default everything), all rows owned; fluid rows first.

    Global ids do not depend on ``x_range``: they number the whole scene column by column (fluid
    regions in order, then the bottom dummy rows, then the side dummy columns), and only the
    per-column counts of the whole scene are computed (O(columns)), never its particles.
    Raises ``ValueError`` naming the offending quantity for a domain width that is not a multiple
    of ``dx`` or a scene without fluid particles.
    """
    ncols = (x_max - x_min) / dx
    if abs(ncols - round(ncols)) > 1e-6 * max(1.0, ncols):
        raise ValueError(f"domain width x_max - x_min = {x_max - x_min:g} must be a multiple of "
                         f"resolution.dx = {dx:g} (the side walls sit half a spacing outside the "
                         f"outermost particle columns)")
    ncols = int(round(ncols))
    lo, hi = x_range
    xc = x_min + (np.arange(ncols) + 0.5) * dx
    fluid, base = [], 0
    for r in regions:
        c = _region_columns(transform, xc, dx, r)
        start = base + np.cumsum(c.n) - c.n
        base += int(c.n.sum())
        sel = (c.x >= lo) & (c.x < hi)
        f = _fluid_particles(c.still_x[sel], c.zs[sel], c.n[sel], start[sel], dx, r.velocity,
                             c.width)
        if c.displace is not None:
            f = c.displace(f, np.repeat(c.x[sel], c.n[sel]))
        if r.wave is not None:
            u, w = r.wave.velocity(f[0], transform.to_real(f[0], f[1]))
            f = f[:3] + (f[3] + np.column_stack((u, w)),) + f[4:]
        fluid.append(f)
    if base == 0:
        raise ValueError("the fluid regions hold no particle at this resolution (every column "
                         "is shallower than dx/2 in analysis space)")
    wx, wzh, wgid = _walls(transform, x_min, ncols, z_top, dx, wall_layers, base, lo, hi)
    fx = np.concatenate([f[0] for f in fluid])
    n_f, n_w = len(fx), len(wx)
    x = np.concatenate((fx, wx))
    zh = np.concatenate([f[1] for f in fluid] + [wzh])
    pos = np.column_stack((x, transform.to_real(x, zh)))
    v = np.zeros((n_f + n_w, 2))
    v[:n_f] = np.concatenate([f[3] for f in fluid]).reshape(-1, 2)
    kind = np.concatenate((np.full(n_f, FLUID, np.int8), np.full(n_w, WALL, np.int8)))
    vol = np.concatenate([f[2] for f in fluid] + [np.full(n_w, dx * dx)])
    gid = np.concatenate([f[4] for f in fluid] + [wgid])
    return Particles(pos, v, np.zeros(n_f + n_w), kind, gid, vol)


def column_weights(transform, x_min, x_max, dx, regions):
    """``(x_c, fluid particles per column)`` of the whole scene (for the initial slab edges)."""
    ncols = int(round((x_max - x_min) / dx))
    xc = x_min + (np.arange(ncols) + 0.5) * dx
    w = np.zeros(ncols)
    for r in regions:
        c = _region_columns(transform, xc, dx, r)
        k = np.clip(np.rint((c.x - x_min) / dx - 0.5).astype(np.int64), 0, ncols - 1)
        np.add.at(w, k, c.n)
    return xc, w


@dataclass(frozen=True)
class _Columns:
    """A region's columns with at least one particle, in increasing x: real centres ``x``; the
    layout :func:`_fluid_particles` tiles, at ``still_x`` with analysis surface ``zs``, ``n`` rows
    and width ``width``; ``displace`` (or None) maps that layout's particles to the wave's."""

    x: np.ndarray
    still_x: np.ndarray
    zs: np.ndarray
    n: np.ndarray
    width: float
    displace: object = None


def _region_columns(transform, xc, dx, region):
    """Columns of a region with at least one particle (:class:`_Columns`).

    A column holds ``rint(z_hat_s / dx)`` rows (``z_hat_s`` its analysis surface); with rows
    ``"still"`` a column under the wave holds the still water's count instead, where its rows stay
    at least ``dx/2`` apart (the stretched middle rows of :func:`_fluid_particles`); with
    ``"displaced"`` see :func:`_displaced`."""
    cols = xc[(xc >= region.x0) & (xc < region.x1)]
    if region.rows == "displaced" and region.wave is not None and cols.size:
        return _displaced(transform, cols, dx, region)
    zs, n = _rows_to(transform, cols, dx, region.level + (0.0 if region.wave is None
                                                         else region.wave.eta(cols)))
    if region.rows == "still" and region.wave is not None:
        _, n0 = _rows_to(transform, cols, dx, region.level)
        fits = (n0 > 2) & (zs - 2.0 * dx >= 0.5 * dx * np.maximum(n0 - 2, 1))
        n = np.where(fits & (zs > 0.0), n0, n)
    keep = n > 0
    return _Columns(cols[keep], cols[keep], zs[keep], n[keep], dx)


def _rows_to(transform, cols, dx, level):
    """Analysis surfaces and row counts ``rint(z_hat_s / dx)`` (0 where dry) of columns at
    ``cols`` filled to the real ``level`` (a number or one per column)."""
    zs = transform.to_analysis(cols, np.broadcast_to(np.asarray(level, dtype=float), cols.shape))
    return zs, np.where(zs > 0.0, np.rint(zs / dx), 0).astype(np.int64)


def _displaced(transform, cols, dx, region, samples=40):
    """The ``"displaced"`` wave layout: the still water's particles moved by the wave's long-wave
    displacement (volume conservation of the columns, the particles' real volumes kept).

    The still water of depth ``D(X) = level - h(X)`` is laid in columns of width ``dx_s`` (within
    half a column of dx over the region, see below), anchored at the region's end the wave moves
    towards (the water ahead of a wave has not moved). A still column at ``X`` goes to the ``x``
    with the same real volume between it and the anchor,
    ``int_X^b D dX' = int_x^b (D + eta) dx'`` (mirrored for a wave towards -x), and its particles
    keep their fraction of the depth, ``z = h(x) + (z_still - h(X)) (D(x) + eta(x)) / D(X)``, so a
    column's real area is conserved (width ``dx_s D(X) / (D + eta)``, heights stretched by
    ``(D + eta) / D(X)``) and ``V_hat = alpha(x) V_real``. Behind the wave the water has moved
    by ``Q / D`` (``Q = int eta dx``); the still columns that reach beyond the region's trailing
    end have its depth there. ``dx_s`` makes a whole number of still columns hold the region's water
    (``dx_s / dx - 1 = O(dx D / (L D + Q))``), so the columns next to both ends sit ``dx/2``
    from them. Once the wave has passed, the particles stand again on the still lattice (shifted
    by ``Q / D``): no rows are added (``fill``) or stretched (``still``) for the water to rearrange.
    """
    a, b = float(cols[0] - 0.5 * dx), float(cols[-1] + 0.5 * dx)
    s = np.linspace(a, b, samples * cols.size + 1)
    bed = transform.to_real(s, np.zeros_like(s))
    depth = np.maximum(region.level - bed, 0.0)
    wet = np.maximum(region.level + region.wave.eta(s) - bed, 0.0)    # no water over dry land
    if region.wave.direction < 0:             # anchor at a: mirror x -> a + b - x
        s_m, depth, wet = a + b - s[::-1], depth[::-1], wet[::-1]
    else:
        s_m = s

    def cum_from_anchor(f):                   # int_x^b f on the samples (decreasing in x)
        c = np.concatenate(([0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(s_m))))
        return c[-1] - c

    s_wet, s_still = cum_from_anchor(wet), cum_from_anchor(depth)
    total, d_end = float(s_wet[0]), float(depth[0])
    if not d_end > 0.0:
        raise ValueError(f"wave row layout 'displaced' needs water at the region's trailing end "
                         f"(x = {a if region.wave.direction > 0 else b:g} m): its still depth there "
                         f"is {d_end:g} m")
    span = (b - a) + (total - float(s_still[0])) / d_end   # still length holding the water
    n_cols = max(int(round(span / dx)), 1)
    width = span / n_cols
    X = b - (np.arange(n_cols) + 0.5) * width            # still centres, from the anchor
    vol_still = np.where(X >= a, np.interp(X, s_m, s_still), s_still[0] + (a - X) * d_end)
    x = np.interp(vol_still, s_wet[::-1], s_m[::-1])   # same volume between column and anchor
    if region.wave.direction < 0:
        X, x = a + b - X, a + b - x
    order = np.argsort(x)
    X, x = X[order], x[order]
    X_eval = np.clip(X, a, b)                            # beyond the trailing end: its depth
    zs, n = _rows_to(transform, X_eval, dx, region.level)
    keep = n > 0
    X, X_eval, x, zs, n = X[keep], X_eval[keep], x[keep], zs[keep], n[keep]

    def displace(f, x_new):
        xs, zh, vol = f[0], f[1], f[2]
        h_s, h_x = transform.to_real(xs, np.zeros_like(xs)), transform.to_real(x_new, np.zeros_like(x_new))
        z_still = transform.to_real(xs, zh)
        stretch = (region.level + region.wave.eta(x_new) - h_x) / (region.level - h_s)
        z = h_x + (z_still - h_s) * stretch
        v_real = transform.volume_real(xs, vol)
        vol_hat = v_real * transform.alpha(x_new)
        return (x_new, transform.to_analysis(x_new, z), vol_hat) + tuple(f[3:])

    return _Columns(x, X_eval, zs, n, width, displace)


def _fluid_particles(cols, zs, n, gid_start, dx, velocity, width=None):
    total = int(n.sum())
    col = np.repeat(np.arange(len(cols)), n)
    k = np.arange(total) - np.repeat(np.cumsum(n) - n, n)         # index within the column
    mid = np.where(n > 2, (zs - 2.0 * dx) / np.maximum(n - 2, 1), zs / np.maximum(n, 1))
    kk, nn, zc, mc = k, n[col], zs[col], mid[col]
    three = nn > 2
    zhat = np.where(three, dx + (kk - 0.5) * mc, (kk + 0.5) * mc)
    zhat = np.where(three & (kk == 0), 0.5 * dx, zhat)
    zhat = np.where(three & (kk == nn - 1), zc - 0.5 * dx, zhat)
    cell = np.where(three & ((kk == 0) | (kk == nn - 1)), dx, mc)
    vel = np.broadcast_to(np.asarray(velocity, dtype=float), (total, 2)).copy()
    return cols[col], zhat, (dx if width is None else width) * cell, vel, gid_start[col] + k


def _walls(transform, x_min, ncols, z_top, dx, layers, gid0, lo, hi):
    """Dummy particles in [lo, hi): bottom rows under the whole width (corners included), then
    side columns up to the analysis height of z_top; gids from ``gid0`` in that global order."""
    kx = np.arange(-layers, ncols + layers)
    bx = x_min + (kx + 0.5) * dx
    side_k = np.concatenate((np.arange(-layers, 0), np.arange(ncols, ncols + layers)))
    sx = x_min + (side_k + 0.5) * dx
    top = transform.to_analysis(sx, np.full(sx.shape, z_top))
    m = np.maximum(np.floor(top / dx - 0.5).astype(np.int64) + 1, 0)
    cols = np.concatenate((bx, sx))
    counts = np.concatenate((np.full(bx.size, layers, np.int64), m))
    bottom = np.concatenate((np.ones(bx.size, bool), np.zeros(sx.size, bool)))
    start = gid0 + np.cumsum(counts) - counts
    sel = (cols >= lo) & (cols < hi)
    cols, counts, bottom, start = cols[sel], counts[sel], bottom[sel], start[sel]
    col = np.repeat(np.arange(len(cols)), counts)
    k = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    zhat = np.where(bottom[col], -(k + 0.5) * dx, (k + 0.5) * dx)
    return cols[col], zhat, start[col] + k


def estimate_particles(transform, x_min, x_max, z_top, dx, wall_layers, regions, samples=4096):
    """About how many particles :func:`build_scene` lays, without laying them (O(samples) work and
    memory, whatever ``dx`` and the number of wall layers): the wall dummies exactly when there
    are at most ``samples`` layers (sampled beyond), each region's still water (``(x0, x1, level)``)
    as its columns times their mean row count ``rint(z_hat_s / dx)`` over at most ``samples`` columns."""
    fluid = 0.0
    for x0, x1, level in regions:
        n = max(1, min(samples, int((x1 - x0) / dx)))
        xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
        zs = transform.to_analysis(xs, np.full(n, float(level)))
        fluid += (x1 - x0) / dx * float(np.mean(np.where(zs > 0.0, np.rint(zs / dx), 0.0)))
    m = min(samples, wall_layers)                # every layer when there are at most `samples`
    k = (np.arange(m) + 0.5) * (wall_layers / m)
    sx = np.concatenate((x_min - k * dx, x_max + k * dx))
    top = transform.to_analysis(sx, np.full(sx.shape, float(z_top)))
    side = float(np.maximum(np.floor(top / dx - 0.5) + 1.0, 0.0).sum()) * (wall_layers / m)
    return fluid + wall_layers * ((x_max - x_min) / dx + 2 * wall_layers) + side
