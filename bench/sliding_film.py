"""Bed friction, numerical and physical: a film sliding over a flat bed (issue 18).

    ./run bench sliding_film                 # every variant, one process each (about 5 minutes)
    ./run bench sliding_film --only pair_2 plane_2

A film 1, 2 or 4 rows deep (dx = 1 cm) and 0.5 m long, released at u = 1 m/s over a flat bed in a
4 m tank (cases/thin_film.yaml with overrides), run for 1 s with the adaptive step. Without a bed
model nothing but the laminar wall term (nu = 1e-6 m^2/s, below 1e-3 m/s over 1 s) should slow it.
Variants: DS against the dummies' pair direction (``stabilisation.ds.walls: pair``, the
default), against the wall line (``plane``), DS off, and ``plane`` with the log-law wall shear of
a smooth bed (``physics.bed_friction.kind: log_law``), whose 1-row film has the ODE reference
``du/dt = -u*(u)^2 / dx`` (y = 5 mm; sph2mpi.isph.bed_friction). Reported per variant: the fluid's
mean u every 0.1 s, the highest fluid particle (a splash kicked off the bed shows there), the
failure if the run stopped. Writes bench/results/sliding_film.csv and sliding_film.png.
"""

import csv
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "results")
sys.path.insert(0, HERE)
import variants  # noqa: E402  (bench/variants.py: one process per variant)
END = 1.0

#: name -> (rows, overrides)
VARIANTS = {}
for _rows in (1, 2, 4):
    VARIANTS[f"pair_{_rows}"] = (_rows, {"stabilisation.ds.walls": "pair"})
    VARIANTS[f"plane_{_rows}"] = (_rows, {"stabilisation.ds.walls": "plane"})
    VARIANTS[f"plane_smooth_{_rows}"] = (_rows, {"stabilisation.ds.walls": "plane",
                                                 "physics.bed_friction.kind": "log_law"})
VARIANTS["ds_off_2"] = (2, {"stabilisation.ds.enabled": False})
VARIANTS["ds_off_4"] = (4, {"stabilisation.ds.enabled": False})


def one(name, runs_dir):
    """Run one variant in this process; print a JSON line."""
    import petsc4py
    petsc4py.init([sys.argv[0]])
    import numpy as np
    from sph2mpi.case.loading import dotted_overrides
    from sph2mpi.core.particles import FLUID
    from sph2mpi.isph.step import UnstableRun
    from sph2mpi.simulation import load_case
    rows, over = VARIANTS[name]
    level = 0.01 * rows
    over = {"domain.x_max": 4.0, "fluid[0].x": [0.5, 1.0], "fluid[0].level": level,
            "fluid[0].velocity": [1.0, 0.0], "time.end": END, "time.fixed_dt": False,
            "time.dt_max": 1e-3, **over}
    pairs = [f"{k}={json.dumps(v)}" for k, v in over.items()]
    pairs += [f"name={name}", f"output.directory={runs_dir}/{name}", "output.interval=100"]
    sim = load_case(os.path.join(ROOT, "cases", "thin_film.yaml"), overrides=dotted_overrides(pairs))
    series, failure, z_top = [], "", 0.0

    def sample():
        P = sim.particles
        f = P.kind == FLUID
        series.append((sim.t, float(np.mean(P.v[f, 0]))))
        return float(P.x[f, 1].max())

    z_top = sample()
    try:
        for k in range(1, 11):
            while sim.t < 0.1 * k * END - 1e-12:
                sim.step(until=0.1 * k * END)
            z_top = max(z_top, sample())
    except UnstableRun as exc:
        failure = str(exc)
    print(json.dumps({"variant": name, "rows": rows, "t_end": sim.t, "steps": sim.step_no,
                      "u_mean_end": series[-1][1], "z_top_max": z_top, "film_top": level,
                      "failure": failure, "series": series}))


def ode_reference():
    """The smooth-bed 1-row film's mean speed every 0.1 s: du/dt = -u*(u)^2 / dx, y = dx / 2."""
    from scipy.integrate import solve_ivp
    from sph2mpi.isph.bed_friction import friction_velocity
    t = [0.1 * k * END for k in range(11)]
    sol = solve_ivp(lambda _, u: -friction_velocity(u, 0.005, 1e-6, 0.0) ** 2 / 0.01, (0.0, END),
                    [1.0], t_eval=t, rtol=1e-10, atol=1e-12)
    return list(zip(t, sol.y[0]))


def main():
    args = variants.arguments(__doc__, VARIANTS, os.path.join(ROOT, "runs", "bench_sliding_film"))
    if args.one:
        return one(*args.one)
    os.makedirs(OUT, exist_ok=True)
    rows = variants.run_each(__file__, args.only or VARIANTS, args.runs, lambda r: (
        f"{r['variant']:16s} t={r['t_end']:.2f} s  mean u {r['u_mean_end']:.4f} m/s  highest particle "
        f"{r['z_top_max']:.3f} m (film {r['film_top']:.2f} m) {r['failure'][:90]}"))
    ode = ode_reference()
    rows.append({"variant": "ode_smooth_1", "rows": 1, "t_end": END, "steps": 0,
                 "u_mean_end": ode[-1][1], "z_top_max": "", "film_top": 0.01, "failure": "",
                 "series": ode})
    keys = [k for k in rows[0] if k != "series"]
    with open(os.path.join(OUT, "sliding_film.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys + [f"u_t{k / 10:.1f}" for k in range(11)], extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({**r, **{f"u_t{k / 10:.1f}": u for k, (_, u) in enumerate(r["series"])}})
    plot(rows, os.path.join(OUT, "sliding_film.png"))


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12, 4), sharey=True)
    styles = {"pair": "-", "plane": "-", "plane_smooth": "--", "ds_off": ":", "ode_smooth": "-"}
    for ax, n in zip(axes, (1, 2, 4)):
        for r in rows:
            if r["rows"] != n:
                continue
            kind = r["variant"].rsplit("_", 1)[0]
            t, u = zip(*r["series"])
            ax.plot(t, u, styles[kind], color="k" if kind == "ode_smooth" else None, lw=1.2,
                    label=kind + (" (stopped)" if r["failure"] else ""), marker=".")
        ax.set_title(f"{n} row{'s' if n > 1 else ''} (dx = 1 cm)")
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("mean u of the film [m/s] (released at 1 m/s)")
    fig.suptitle("a film sliding over a flat bed (bench/sliding_film.py)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
