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

from .particles import FLUID, WALL, Particles


@dataclass(frozen=True)
class Region:
    """Water from the bed up to the real level ``level`` for ``x0 <= x < x1``, initial velocity."""

    x0: float
    x1: float
    level: float
    velocity: tuple = (0.0, 0.0)


def build_scene(transform, x_min, x_max, z_top, dx, wall_layers, regions):
    """Fluid and wall particles of a scene (all rows owned); fluid rows first.

    Raises ``ValueError`` naming the offending quantity for a domain width that is not a multiple
    of ``dx`` or a scene without fluid particles.
    """
    ncols = (x_max - x_min) / dx
    if abs(ncols - round(ncols)) > 1e-6 * max(1.0, ncols):
        raise ValueError(f"domain width x_max - x_min = {x_max - x_min:g} must be a multiple of "
                         f"resolution.dx = {dx:g} (the side walls sit half a spacing outside the "
                         f"outermost particle columns)")
    ncols = int(round(ncols))
    xc = x_min + (np.arange(ncols) + 0.5) * dx
    fluid = [_fill_region(transform, xc, dx, r) for r in regions]
    fluid = [f for f in fluid if f is not None]
    if not fluid:
        raise ValueError("the fluid regions hold no particle at this resolution (every column "
                         "is shallower than dx/2 in analysis space)")
    fx = np.concatenate([f[0] for f in fluid])
    fzh = np.concatenate([f[1] for f in fluid])
    fvol = np.concatenate([f[2] for f in fluid])
    fv = np.concatenate([f[3] for f in fluid])
    wx, wzh = _walls(transform, x_min, ncols, z_top, dx, wall_layers)
    x = np.concatenate((fx, wx))
    zh = np.concatenate((fzh, wzh))
    pos = np.column_stack((x, transform.to_real(x, zh)))
    n_f, n_w = len(fx), len(wx)
    v = np.zeros((n_f + n_w, 2))
    v[:n_f] = fv
    kind = np.concatenate((np.full(n_f, FLUID, np.int8), np.full(n_w, WALL, np.int8)))
    vol = np.concatenate((fvol, np.full(n_w, dx * dx)))
    return Particles(pos, v, np.zeros(n_f + n_w), kind, np.arange(n_f + n_w, dtype=np.int64), vol)


def _fill_region(transform, xc, dx, region):
    cols = xc[(xc >= region.x0) & (xc < region.x1)]
    if cols.size == 0:
        return None
    zs = transform.to_analysis(cols, np.full_like(cols, region.level))
    n = np.rint(zs / dx).astype(np.int64)
    n[zs <= 0.0] = 0
    keep = n > 0
    cols, zs, n = cols[keep], zs[keep], n[keep]
    if cols.size == 0:
        return None
    total = int(n.sum())
    col = np.repeat(np.arange(len(cols)), n)
    k = np.arange(total) - np.repeat(np.cumsum(n) - n, n)         # index within the column
    mid = np.where(n > 2, (zs - 2.0 * dx) / np.maximum(n - 2, 1), zs / n)   # inner cell height
    kk, nn, zc, mc = k, n[col], zs[col], mid[col]
    three = nn > 2
    zhat = np.where(three, dx + (kk - 0.5) * mc, (kk + 0.5) * mc)
    zhat = np.where(three & (kk == 0), 0.5 * dx, zhat)
    zhat = np.where(three & (kk == nn - 1), zc - 0.5 * dx, zhat)
    cell = np.where(three & ((kk == 0) | (kk == nn - 1)), dx, mc)
    vol = dx * cell
    vel = np.broadcast_to(np.asarray(region.velocity, dtype=float), (total, 2))
    return cols[col], zhat, vol, vel


def _walls(transform, x_min, ncols, z_top, dx, layers):
    # bottom rows, including the corners under the side-wall columns
    kx = np.arange(-layers, ncols + layers)
    bx = x_min + (kx + 0.5) * dx
    bz = -(np.arange(layers) + 0.5) * dx
    BX, BZ = np.meshgrid(bx, bz, indexing="ij")
    xs, zs = [BX.ravel()], [BZ.ravel()]
    # side columns up to the analysis height of z_top at that column
    side = np.concatenate((np.arange(-layers, 0), np.arange(ncols, ncols + layers)))
    for k in side:
        x = x_min + (k + 0.5) * dx
        top = float(transform.to_analysis(np.array([x]), np.array([z_top]))[0])
        m = np.arange(max(int(np.floor(top / dx - 0.5)) + 1, 0))
        xs.append(np.full(m.size, x))
        zs.append((m + 0.5) * dx)
    return np.concatenate(xs), np.concatenate(zs)
