"""Operator build speed: neighbour list + first-order gradient (eq. 10) + SPH(2) (eqs. 11-15).

    ./run bench operators            # N = 1e4, 1e5, 4e5; writes bench/results/operators.csv

Process set-up as in ``python -m sph2mpi`` (``sph2mpi.runtime.tune_malloc``). One core, a jittered lattice (+-0.25 dx) of N particles, Wendland C2 with h = 1.5 dx. Each stage
is timed as the best of ``--repeat`` runs after one warm-up (numba compilation excluded; it is
cached on disk). Stages: the neighbour list (default cell list, and the cKDTree alternative),
gradient1, sph2, and for reference the conventional Espanol-Revenga build.
"""

import argparse
import csv
import os
import sys
import time

import numpy as np

from sph2mpi.core import operators as op
from sph2mpi.core.kernels import get_kernel
from sph2mpi.core.neighbours import build_neighbors
from sph2mpi.runtime import tune_malloc

HERE = os.path.dirname(os.path.abspath(__file__))


def lattice(n, dx=0.01, jitter=0.25, seed=0):
    nx = int(round(np.sqrt(n)))
    nz = int(round(n / nx))
    rng = np.random.default_rng(seed)
    X, Z = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(nz) + 0.5) * dx, indexing="ij")
    pos = np.column_stack((X.ravel(), Z.ravel())) + rng.uniform(-jitter, jitter, (nx * nz, 2)) * dx
    return pos, np.full(nx * nz, dx * dx), dx


def best(fn, repeat):
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def run(n, repeat):
    pos, vol, dx = lattice(n)
    k = get_kernel("wendland_c2")
    h = k.smoothing_length(dx)
    rc = k.support_radius(h)
    t_kd, _ = best(lambda: build_neighbors(pos, rc, method="kdtree"), repeat)
    t_nl, nl = best(lambda: build_neighbors(pos, rc), repeat)
    st = op.Stencil(nl, pos, vol, k, h)
    t_g1, g1 = best(lambda: op.gradient1(st), repeat)
    t_s2, _ = best(lambda: op.sph2(st, g1), repeat)
    t_er, _ = best(lambda: op.espanol_revenga(st), repeat)
    n = len(pos)
    rows = {
        "neighbors (cKDTree alternative)": t_kd,
        "neighbors (cell list, default)": t_nl,
        "gradient1 (eq. 10)": t_g1,
        "sph2 (eqs. 11-15)": t_s2,
        "neighbors + gradient1 + sph2": t_nl + t_g1 + t_s2,
        "espanol_revenga (eq. 22)": t_er,
    }
    return n, nl.nnz / n - 1, rows


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ns = [r[0] for r in results]
    for stage in results[0][2]:
        us = [1e6 * r[2][stage] / r[0] for r in results]
        ax.plot(ns, us, "o-", lw=2.5 if "+" in stage else 1.2, label=stage)
    ax.axhline(5.0, color="k", ls=":", lw=1, label="target (neighbours + eq. 10 + SPH(2))")
    ax.set_xscale("log")
    ax.set_ylim(0, None)
    ax.set_xlabel("particles N (one core)")
    ax.set_ylabel("build time per particle [us]")
    ax.set_title("Operator build cost (jittered lattice, Wendland C2, h = 1.5 dx)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=float, nargs="+", default=[1e4, 1e5, 4e5])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "operators.csv"))
    args = ap.parse_args(argv)
    tune_malloc()
    results = [run(int(n), args.repeat) for n in args.sizes]
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["N", "neighbors_per_particle", "stage", "seconds", "us_per_particle"])
        for n, nnb, rows in results:
            for stage, t in rows.items():
                w.writerow([n, f"{nnb:.1f}", stage, f"{t:.4f}", f"{1e6 * t / n:.2f}"])
    print(f"{'stage':36s}" + "".join(f"{'N=' + str(n):>16s}" for n, _, _ in results) + "   (us/particle)")
    for stage in results[0][2]:
        print(f"{stage:36s}" + "".join(f"{1e6 * r[2][stage] / r[0]:16.2f}" for r in results))
    key = "neighbors + gradient1 + sph2"
    if len(results) >= 2:
        (n1, _, r1), (n2, _, r2) = results[-2], results[-1]
        print(f"time(N={n2})/time(N={n1}) for '{key}': {r2[key] / r1[key]:.2f} "
              f"(N ratio {n2 / n1:.2f})")
    png = os.path.splitext(args.out)[0] + ".png"
    plot(results, png)
    print(f"wrote {args.out} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
