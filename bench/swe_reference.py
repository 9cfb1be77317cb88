"""A 1D nonlinear shallow-water reference for long waves over a bed (issue 19: the 10:1 step).

    ./run bench swe_reference                       # bench/longwave_step.yaml's gauges, two grids
    ./run bench swe_reference --check               # lake at rest; Lamb's R, T in the linear limit

The shallow-water equations (hydrostatic, inviscid, the depth-averaged velocity ``u``)::

    h_t + (h u)_x = 0,    (h u)_t + (h u^2 + g h^2 / 2)_x = -g h b_x

on cells of width ``dx`` over ``[x_min, x_max]`` with reflecting walls at both ends, solved by the
hydrostatic reconstruction of Audusse, Bouchut, Bristeau, Klein & Perthame (2004, SIAM J. Sci.
Comput. 25: 2050), second order: minmod-limited slopes of the level ``eta = h + b``, of ``h`` and of
``u``, the HLL flux between the reconstructed depths ``h* = max(0, eta - max(b_L, b_R))`` at each
face, the centred bed source, and the two-stage SSP Runge-Kutta step at Courant number 0.4.
The scheme keeps a lake at rest exactly (``--check``). The bed is the case's own
(``transform.bottom``, smoothed kinks included); the initial level and the depth-averaged velocity
``u = c eta / (d + eta)`` (a steadily moving wave carries its mass) are the case's solitary wave.

It is the long-wave limit of the equations the ISPH solves: no dispersion, no vertical
acceleration. For ``bench/longwave_step.yaml`` (H / d1 = 0.02, a wave ~35 d1 long) that is the
reference the gauges are compared with over [0, 4.5 s]; on the shelf the wave (a / d2 ~ 0.3)
steepens towards a bore, which this model makes sooner than the dispersive one, so gauges farther
out than 0.6 m from the shelf's edge or later than ~4.5 s measure the model's limit, not the
particles' (``bench/step_savings.py``).
"""

import argparse
import csv
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
G = 9.81


def _minmod(a, b):
    return np.where(a * b > 0.0, np.sign(a) * np.minimum(np.abs(a), np.abs(b)), 0.0)


def _with_walls(v, odd):
    """``v`` with two mirrored ghost cells each side (``odd``: the velocity changes sign)."""
    s = -1.0 if odd else 1.0
    return np.concatenate((s * v[1::-1], v, s * v[:-3:-1]))


def _hll(hl, ul, hr, ur):
    """HLL flux ``(mass, momentum)`` between the face states."""
    cl, cr = np.sqrt(G * hl), np.sqrt(G * hr)
    sl = np.minimum(ul - cl, ur - cr)
    sr = np.maximum(ul + cl, ur + cr)
    fl = (hl * ul, hl * ul * ul + 0.5 * G * hl * hl)
    fr = (hr * ur, hr * ur * ur + 0.5 * G * hr * hr)
    ql, qr = hl * ul, hr * ur
    den = np.where(sr - sl > 0.0, sr - sl, 1.0)
    out = []
    for f_l, f_r, u_l, u_r in ((fl[0], fr[0], hl, hr), (fl[1], fr[1], ql, qr)):
        mid = (sr * f_l - sl * f_r + sl * sr * (u_r - u_l)) / den
        out.append(np.where(sl >= 0.0, f_l, np.where(sr <= 0.0, f_r, mid)))
    return out


def rhs(h, q, b, dx):
    """``d(h, q)/dt`` of the well-balanced second-order scheme (module docstring)."""
    u = np.where(h > 1e-12, q / np.maximum(h, 1e-12), 0.0)
    H, U, B = _with_walls(h, False), _with_walls(u, True), _with_walls(b, False)
    E = H + B
    parts = []
    for v in (E, H, U):
        d = _minmod(v[1:-1] - v[:-2], v[2:] - v[1:-1])      # cells 1 .. n + 2 of the padded array
        parts.append((v[1:-1] - 0.5 * d, v[1:-1] + 0.5 * d))
    (e_m, e_p), (h_m, h_p), (u_m, u_p) = parts               # west and east face values per cell
    h_m, h_p = np.maximum(h_m, 0.0), np.maximum(h_p, 0.0)
    b_m, b_p = e_m - h_m, e_p - h_p
    # faces between padded cells k and k + 1, k = 0 .. n: left state = east of k, right = west of k+1
    bl, br = b_p[:-1], b_m[1:]
    bstar = np.maximum(bl, br)
    hl = np.maximum(0.0, e_p[:-1] - bstar)
    hr = np.maximum(0.0, e_m[1:] - bstar)
    fm, fq = _hll(hl, u_p[:-1], hr, u_m[1:])
    # the cell's own face corrections (Audusse et al. 2004): east face of cell i uses its left
    # state, west face its right state
    corr_e = 0.5 * G * (h_p[:-1] ** 2 - hl ** 2)        # for the cell west of the face
    corr_w = 0.5 * G * (h_m[1:] ** 2 - hr ** 2)         # for the cell east of the face
    hc_e, hc_w = h_p[1:-1], h_m[1:-1]                   # the real cells' face depths
    src = -G * 0.5 * (hc_e + hc_w) * (b_p[1:-1] - b_m[1:-1])
    dh = -(fm[1:] - fm[:-1]) / dx
    dq = -((fq[1:] + corr_e[1:]) - (fq[:-1] + corr_w[:-1])) / dx + src / dx
    return dh, dq


def solve(bed, x_min, x_max, eta0, eta_init, u_init, times, gauges_x, dx=0.002, cfl=0.4,
          speeds=False):
    """Water level ``eta - eta0`` at ``gauges_x`` at each of ``times`` (an array ``(len(times),
    len(gauges_x))``), from the level ``eta0 + eta_init(x)`` and velocity ``u_init(x)``; with
    ``speeds`` also the largest ``|u|`` at each time."""
    n = int(round((x_max - x_min) / dx))
    x = x_min + (np.arange(n) + 0.5) * dx
    b = bed(x)
    h = np.maximum(eta0 + eta_init(x) - b, 0.0)
    q = h * u_init(x)
    out = np.empty((len(times), len(gauges_x)))
    top = np.empty(len(times))
    t = 0.0
    for k, t_out in enumerate(times):
        while t < t_out - 1e-12:
            u = np.where(h > 1e-12, q / np.maximum(h, 1e-12), 0.0)
            dt = min(cfl * dx / float(np.max(np.abs(u) + np.sqrt(G * h))), t_out - t)
            k1h, k1q = rhs(h, q, b, dx)
            h1, q1 = h + dt * k1h, q + dt * k1q
            k2h, k2q = rhs(h1, q1, b, dx)
            h = 0.5 * (h + h1 + dt * k2h)
            q = 0.5 * (q + q1 + dt * k2q)
            t += dt
        out[k] = np.interp(gauges_x, x, h + b) - eta0
        top[k] = float(np.max(np.abs(np.where(h > 1e-12, q / np.maximum(h, 1e-12), 0.0))))
    return (out, top) if speeds else out


def case_setup(case_path):
    """``(bed, x_min, x_max, eta0, eta_init, u_init, wave, gauges)`` of a case with one fluid region
    holding a solitary wave (bench/longwave_step.yaml)."""
    from sph2mpi.case import parse_case
    from sph2mpi.scene.waves import initial_wave
    c = parse_case(case_path)
    bed = c.transform.build_bottom()
    region = c.fluid[0]
    wave = initial_wave(region, bed, c.physics.gravity)
    d = region.level - float(bed.h(np.array([wave.x0]))[0])

    def eta_init(x):
        return wave.eta(x)

    def u_init(x):
        e = wave.eta(x)
        return wave.direction * wave.celerity * e / (d + e)

    gauges = {g.name: g.x for g in c.output.gauges}
    return bed.h, c.domain.x_min, c.domain.x_max, region.level, eta_init, u_init, wave, gauges


def reference(case_path, dx, end, interval):
    """``(times, {gauge: level, "max_speed": largest |u|})`` of the shallow-water reference for
    the case."""
    bed, x0, x1, eta0, e_i, u_i, _, gauges = case_setup(case_path)
    times = np.round(np.arange(0.0, end + 0.5 * interval, interval), 10)
    levels, top = solve(bed, x0, x1, eta0, e_i, u_i, times, np.array(list(gauges.values())),
                        dx=dx, speeds=True)
    return times, {**{name: levels[:, j] for j, name in enumerate(gauges)}, "max_speed": top}


def write(path, times, levels):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + list(levels))
        for k, t in enumerate(times):
            w.writerow([f"{t:.6g}"] + [f"{levels[g][k]:.6e}" for g in levels])


def read(path):
    """``(times, {gauge: level})`` from :func:`write`'s CSV."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    names = [n for n in data.dtype.names if n != "time"]
    return data["time"], {n: data[n] for n in names}


def check():
    """Lake at rest over the step (exact to round-off) and Lamb's long-wave step coefficients in
    the linear limit (R = (1 - r) / (1 + r), T = 2 / (1 + r), r = sqrt(d2 / d1))."""
    from sph2mpi.core.piecewise_bed import PiecewiseLinear
    step = PiecewiseLinear([(9.95, 0.0), (10.05, 0.09)], smooth_width=0.02)
    flat = solve(step.h, 0.0, 20.0, 0.1, lambda x: 0.0 * x, lambda x: 0.0 * x,
                 np.array([5.0]), np.array([5.0, 15.0]), dx=0.01)
    print(f"lake at rest over the step, 5 s: max |eta| = {np.abs(flat).max():.2e} m")
    a, L = 1e-5, 1.0                      # a Gaussian hump 1 m wide, c1 ~ 1 m/s, u = c eta / d
    c1 = np.sqrt(G * 0.1)
    times = np.arange(0.0, 14.0, 0.01)
    hump = lambda x: a * np.exp(-((x - 6.0) / L) ** 2)            # noqa: E731
    lv = solve(step.h, 0.0, 20.0, 0.1, hump, lambda x: c1 * hump(x) / 0.1, times,
               np.array([4.0, 9.0, 12.0]), dx=0.0025)
    r = np.sqrt(0.01 / 0.1)               # c2 / c1
    inc = lv[times < 7.5, 1].max()        # the incident crest 1 m before the step
    late = times > 7.0                    # the reflection back at x = 4 m (t ~ 10 m / c1)
    print(f"reflected / incident: {lv[late, 0].max() / inc:.4f} (Lamb {(1 - r) / (1 + r):.4f}); "
          f"transmitted / incident: {lv[:, 2].max() / inc:.4f} (Lamb {2 / (1 + r):.4f}); "
          "cells 2.5 mm, the step 0.1 m wide")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default=os.path.join(HERE, "longwave_step.yaml"))
    ap.add_argument("--dx", type=float, nargs="+", default=[0.002, 0.001])
    ap.add_argument("--end", type=float, default=4.5)
    ap.add_argument("--interval", type=float, default=0.01)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "longwave_step_reference.csv"))
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    if args.check:
        check()
        return
    runs = [reference(args.case, dx, args.end, args.interval) for dx in args.dx]
    times, fine = runs[-1]
    for dx, (_, lv) in zip(args.dx[:-1], runs[:-1]):
        diff = {g: float(np.sqrt(np.mean((lv[g] - fine[g]) ** 2))) for g in fine if g != "max_speed"}
        print(f"cells {1000 * dx:g} mm against {1000 * args.dx[-1]:g} mm: RMSE "
              + ", ".join(f"{g} {v:.2e} m" for g, v in diff.items()))
    write(args.out, times, fine)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
