"""Speed against accuracy: resolution x scheme x PPE tolerance on two hydrostatic tanks.

    ./run bench tradeoff                      # 42 runs to t = 1 s, writes bench/results/tradeoff.csv/.png
    ./run bench tradeoff --report             # CSV + plot from the runs finished so far
    ./run bench tradeoff --dx 0.02 0.01 --rtol 1e-6 --end 0.5      # a quick look

Cases: the shipped cosine-bed tank (bottom-fitted, R = 5 cm) and the ellipsoidal tank
(alpha = 2.5), each at analysis spacings ``--dx`` (default 2, 1 and 0.625 cm; the time step
``dt_max`` scales with dx, METHOD.md §5.1), both schemes, and PPE relative tolerances ``--rtol``
(``-ppe_ksp_rtol``; default 1e-4, 1e-6, 1e-8), plus the proposed scheme with the half-cell
surface pressure (``free_surface.pressure: half_cell``) at 1e-6, run to ``--end`` (default 1 s) by
``bench/hydrostatic.py`` in separate processes (``--jobs`` at a time, finished runs cached in
``runs/bench_tradeoff/results.jsonl``). Recorded per run: wall time, particles, steps, mean KSP
iterations and the relative L2 pressure error of seed eq. 27, against the still-water pressure
``rho g (eta0 - z)`` (what a measurement would see) and offset-free (METHOD.md §6.2).

The plot shows error against wall time per case, one marker per scheme and tolerance, the
Pareto front (no other run is both faster and more accurate) as a line.
"""

import argparse
import csv
import math
import os
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import hydrostatic  # noqa: E402

CASES = {   # name: (shipped case, transform override or None)
    "cosine bed R = 5 cm (bottom-fitted)": ("hydrostatic_cosine_bottom", None),
    "ellipsoidal alpha = 2.5": ("hydrostatic_ellipsoidal", None),
}
DX_REF = 0.01          # the shipped cases' spacing, whose dt_max is 5e-4 s


#: the surface-pressure variant (README "Choosing settings"): proposed scheme at this tolerance only
HALF_CELL_RTOL = 1e-6


def jobs(dxs, rtols, schemes, half_cell=True):
    """Every (case, dx, scheme, rtol) with the shipped ``free_surface.pressure`` (zero), plus the
    proposed scheme with ``half_cell`` at ``HALF_CELL_RTOL`` (tag suffix ``_half_cell``)."""
    out = []
    for label, (case, _) in CASES.items():
        with open(os.path.join(hydrostatic.ROOT, "cases", case + ".yaml")) as f:
            raw = yaml.safe_load(f)
        for dx in sorted(dxs, reverse=True):
            base = {"resolution": {**raw.get("resolution", {}), "dx": dx},
                    "time": {**raw["time"], "dt_max": raw["time"]["dt_max"] * dx / DX_REF}}
            for scheme in schemes:
                for rtol in rtols:
                    out.append((case, scheme, {**base, "solver": {"ksp_rtol": rtol}},
                                f"_dx{dx:g}_rtol{rtol:g}"))
            if half_cell and "proposed" in schemes:
                out.append((case, "proposed",
                            {**base, "solver": {"ksp_rtol": HALF_CELL_RTOL},
                             "free_surface": {**raw.get("free_surface", {}), "pressure": "half_cell"}},
                            f"_dx{dx:g}_rtol{HALF_CELL_RTOL:g}_half_cell"))
    return out


def surface_pressure(r):
    return (r.get("overrides", {}).get("free_surface") or {}).get("pressure", "zero")


def label_of(case):
    return next(k for k, (c, _) in CASES.items() if c == case)


def pareto(points):
    """Indices of the points that no other point beats in both time and error (sorted by time)."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def comparable(rows, label, key):
    """The finished runs of one case that ``key`` measures: the offset-free error removes the p = 0
    surface offset, which the half-cell runs do not have, so they appear in the plain error only."""
    return [r for r in rows if r["label"] == label and not r["failure"]
            and not (key == "e_L2_offset_free" and r["surface_pressure"] == "half_cell")]


def plot(rows, path, end):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = (("e_L2", "relative L2 pressure error vs rho g (eta0 - z)"),
            ("e_L2_offset_free", "offset-free relative L2 pressure error"))
    fig, axes = plt.subplots(2, len(CASES), figsize=(6 * len(CASES), 8.5))
    markers = {1e-4: "v", 1e-6: "o", 1e-8: "s"}
    colours = {"proposed": "C0", "conventional": "C1"}
    for col, label in enumerate(CASES):
        for row, (key, ylabel) in enumerate(keys):
            sel = comparable(rows, label, key)
            ax = axes[row, col]
            for r in sel:
                half = r["surface_pressure"] == "half_cell"
                ax.loglog(r["cpu_s"], r[key], "*" if half else markers.get(r["rtol"], "D"),
                          color="C2" if half else colours[r["scheme"]],
                          ms=(3 if half else 0) + 5 + 8 * (0.02 - r["dx"]) / 0.02, alpha=0.8)
                ax.annotate(f"{100 * r['dx']:g}", (r["cpu_s"], r[key]), fontsize=6,
                            xytext=(3, 3), textcoords="offset points")
            pts = [(r["cpu_s"], r[key]) for r in sel]
            front = pareto(pts)
            if front:
                ax.loglog(*zip(*[pts[i] for i in front]), "k-", lw=1, label="Pareto front")
            for r in rows:
                if r["label"] == label and r["failure"]:
                    ax.annotate(f"unstable: {r['scheme']} dx {100 * r['dx']:g} cm", (0.02, 0.02),
                                xycoords="axes fraction", fontsize=7, color="red")
            ax.set_xlabel("CPU time of the run [s] (one process, one core)")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3, which="both")
            ax.set_title(f"{label}, t = {end:g} s (labels: dx [cm])", fontsize=9)
            if row == 0 and col == 0:
                for s, c in colours.items():
                    ax.plot([], [], "o", color=c, label=s)
                for t, m in markers.items():
                    ax.plot([], [], m, color="grey", label=f"ksp_rtol {t:g}")
                ax.plot([], [], "*", color="C2", ms=9,
                        label=f"proposed, half_cell surface pressure, rtol {HALF_CELL_RTOL:g}")
                ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--end", type=float, default=1.0)
    ap.add_argument("--dx", type=float, nargs="+", default=[0.02, 0.01, 0.00625])
    ap.add_argument("--rtol", type=float, nargs="+", default=[1e-4, 1e-6, 1e-8])
    ap.add_argument("--schemes", nargs="+", default=["proposed", "conventional"])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--no-half-cell", dest="half_cell", action="store_false",
                    help="leave out the proposed runs with free_surface.pressure: half_cell")
    ap.add_argument("--report", action="store_true",
                    help="run nothing: write the CSV and plot from the runs finished so far")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "tradeoff.csv"))
    args = ap.parse_args(argv)
    runs_dir = os.path.join(hydrostatic.ROOT, "runs", "bench_tradeoff")
    results = hydrostatic.run_jobs(jobs(args.dx, args.rtol, args.schemes, args.half_cell), args.end, runs_dir,
                                   args.jobs, fresh=args.fresh, cached_only=args.report)
    rows = []
    for r in results:
        ov = r.get("overrides", {})
        rows.append({"label": label_of(r["case"]), "case": r["case"], "scheme": r["scheme"],
                     "surface_pressure": surface_pressure(r),
                     "dx": ov["resolution"]["dx"], "rtol": ov["solver"]["ksp_rtol"],
                     "particles": r.get("particles"), "steps": r.get("steps"),
                     "ksp_iterations_mean": r.get("ksp_iterations_mean"), "wall_s": r.get("wall_s"), "cpu_s": r.get("cpu_s"),
                     "e_L2": r.get("e_L2"), "e_L2_offset_free": r.get("e_L2_offset_free"),
                     "max_speed": r.get("max_speed"), "t": r.get("t"), "failure": r.get("failure", "")})
    for label in CASES:
        for key in ("e_L2", "e_L2_offset_free"):
            sel = comparable(rows, label, key)
            for i in pareto([(r["cpu_s"], r[key]) for r in sel]):
                sel[i]["pareto_" + key] = True
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    keys = ["case", "scheme", "surface_pressure", "dx", "rtol", "particles", "steps", "ksp_iterations_mean", "cpu_s", "wall_s",
            "e_L2", "e_L2_offset_free", "max_speed", "pareto_e_L2", "pareto_e_L2_offset_free", "t",
            "failure"]
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({**r, "pareto_e_L2": bool(r.get("pareto_e_L2")),
                        "pareto_e_L2_offset_free": bool(r.get("pareto_e_L2_offset_free"))})
    plot(rows, os.path.splitext(args.out)[0] + ".png", args.end)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
