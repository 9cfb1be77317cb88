"""Still water with shorelines and thin films at full size (issue 18, part 1).

    ./run bench shoreline                    # all variants, one process each (about 25 minutes)
    ./run bench shoreline --only beach_uniform film_2

Each variant is a shipped case (cases/still_beach.yaml, still_island.yaml, thin_film.yaml) with
``--set``-style overrides, run to t = 20 sqrt(d/g) (d the still depth, the film's depth for a
film). Reported per variant: particles, the largest fluid speed of any step over sqrt(g d) (goal
1e-3), the relative L2 pressure error against rho g (eta0 - z) at the end (goal 1e-3), the
shorelines' displacement over dx (goal < 1), the bed row's largest relative deviation from
hydrostatic (films, goal 5 %), wall time. Writes bench/results/shoreline.csv and shoreline.png
(largest speed against time).
"""

import csv
import json
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "results")
sys.path.insert(0, HERE)
import variants  # noqa: E402  (bench/variants.py: one process per variant)

SIGMA = {"transform.kind": "sigma", "transform.eta0": 0.1, "transform.H_hat": 0.1,
         "transform.D_min": 0.025}
ELLIPSOIDAL = {"transform.kind": "bottom_fitted_ellipsoidal", "transform.alpha": 2}
SLOPE = {"transform.bottom.kind": "piecewise_linear",
         "transform.bottom.points": [[0.0, 0.0], [1.0, 0.05038]],
         "transform.bottom.smooth_width": 0.03, "fluid[0].level": 0.065}
#: name -> (case, overrides, depth d [m] of the goals, island)
VARIANTS = {
    "beach_uniform": ("still_beach", {}, 0.1, False),
    "beach_ellipsoidal_2": ("still_beach", ELLIPSOIDAL, 0.1, False),
    "beach_sigma": ("still_beach", SIGMA, 0.1, False),
    "island_uniform": ("still_island", {}, 0.1, True),
    "island_ellipsoidal_2": ("still_island", ELLIPSOIDAL, 0.1, True),
    "island_sigma": ("still_island", SIGMA, 0.1, True),
    "beach_uniform_no_scan": ("still_beach", {"free_surface.scan": False}, 0.1, False),
    "beach_uniform_gamma_0.01": ("still_beach", {"stabilisation.gamma": 0.01}, 0.1, False),
    "beach_uniform_half_cell": ("still_beach", {"free_surface.pressure": "half_cell"}, 0.1, False),
    **{f"film_{k}": ("thin_film", {"fluid[0].level": 0.01 * k}, 0.01 * k, False)
       for k in (1, 2, 3, 4)},
    "film_slope": ("thin_film", SLOPE, 0.015, False),     # the thin end: 1.5 rows
}


def one(name, runs_dir):
    """Run one variant in this process; print a JSON line."""
    import petsc4py
    petsc4py.init([sys.argv[0]])
    import numpy as np
    from sph2mpi.case.loading import dotted_overrides
    from sph2mpi.core.particles import FLUID
    from sph2mpi.io.diagnostics import shoreline
    from sph2mpi.isph.step import UnstableRun
    from sph2mpi.simulation import load_case
    case, over, depth, island = VARIANTS[name]
    pairs = [f"{k}={json.dumps(v)}" for k, v in over.items()]
    pairs += [f"name={name}", f"output.directory={runs_dir}/{name}", "output.interval=100"]
    sim = load_case(os.path.join(ROOT, "cases", case + ".yaml"), overrides=dotted_overrides(pairs))
    c = sim.case
    level = c.fluid[0].level
    end = 20.0 * math.sqrt(level / c.physics.gravity)
    rc = sim.kernel.support_radius(sim.h)

    def shores():
        P = sim.particles
        if c.name.startswith("film"):
            return []
        if not island:
            return [shoreline(P, sim.transform, sim.dx, rc, +1)[0]]
        x0 = c.transform.bottom.params["x0"]
        sides = [P.subset(np.flatnonzero(m | (P.kind != FLUID)))
                 for m in (P.x[:, 0] < x0, P.x[:, 0] >= x0)]
        return [shoreline(sides[0], sim.transform, sim.dx, rc, +1)[0],
                shoreline(sides[1], sim.transform, sim.dx, rc, -1)[0]]

    before = shores()
    series, v_max, failure = [], 0.0, ""
    t0 = time.perf_counter()
    try:
        while sim.t < end - 1e-12:
            info = sim.step(until=end)
            v_max = max(v_max, info.max_speed)
            if sim.step_no % 10 == 0:
                series.append((sim.t, info.max_speed))
    except UnstableRun as exc:
        failure = str(exc)
    wall = time.perf_counter() - t0
    P = sim.particles
    f = P.kind == FLUID
    g, rho = c.physics.gravity, c.physics.rho
    exact = rho * g * (level - P.x[f, 1])
    e_l2 = float(np.linalg.norm(P.p[f] - exact) / np.linalg.norm(exact))
    bed = f & (sim.transform.to_analysis(P.x[:, 0], P.x[:, 1]) < sim.dx)
    bed_dev = float(np.max(np.abs(P.p[bed] / (rho * g * (level - P.x[bed, 1])) - 1.0)))
    after = shores()
    drift = max([abs(a - b) for a, b in zip(after, before)], default=0.0) / sim.dx
    print(json.dumps({"variant": name, "particles": int(P.n), "fluid": int(f.sum()),
                      "t_end": sim.t, "steps": sim.step_no, "depth": depth,
                      "max_speed": v_max, "max_speed_over_sqrt_gd": v_max / math.sqrt(g * depth),
                      "e_L2": e_l2, "shoreline_drift_dx": drift,
                      "bed_row_max_dev": bed_dev, "wall_s": wall, "failure": failure,
                      "series": series}))


def main():
    args = variants.arguments(__doc__, VARIANTS, os.path.join(ROOT, "runs", "bench_shoreline"))
    if args.one:
        return one(*args.one)
    os.makedirs(OUT, exist_ok=True)
    rows = variants.run_each(__file__, args.only or VARIANTS, args.runs, lambda r: (
        f"{r['variant']:26s} n={r['particles']:6d} max|v|/sqrt(gd)={r['max_speed_over_sqrt_gd']:.2e} "
        f"e_L2={r['e_L2']:.2e} drift={r['shoreline_drift_dx']:.2f} dx "
        f"bed={r['bed_row_max_dev']:.2e} wall={r['wall_s']:.0f}s {r['failure'][:80]}"))
    keys = [k for k in rows[0] if k != "series"] if rows else []
    with open(os.path.join(OUT, "shoreline.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    plot(rows, os.path.join(OUT, "shoreline.png"))


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 5))
    for r in rows:
        if r["series"]:
            t, v = zip(*r["series"])
            scale = math.sqrt(9.81 * r["depth"])
            ax.semilogy([ti / math.sqrt(r["depth"] / 9.81) for ti in t],
                        [max(vi / scale, 1e-14) for vi in v], label=r["variant"], lw=1)
    ax.axhline(1e-3, color="k", ls="--", lw=1, label="goal 1e-3")
    ax.set_xlabel("t / sqrt(d/g)")
    ax.set_ylabel("max |v| / sqrt(g d)")
    ax.set_title("still shorelines and films (bench/shoreline.py)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
