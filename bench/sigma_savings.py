"""What sigma-coordinate particles save (issue 7): gauge error against particle count and wall time.

    ./run bench sigma_savings                   # reference, uniform and sigma runs, mpirun -n 2 (hours)
    ./run bench sigma_savings --report          # CSV and plot from the runs finished so far
    ./run bench sigma_savings --end 0.5 --ref-dx 0.02 --uniform-dx 0.04 --sigma-dx 0.04 --rows 4 6
                                                # a smoke test of the machinery (minutes)

Case: ``cases/sigma_solitary_wave.yaml`` (a solitary wave, H/d = 0.2, from 0.2 m depth up a 1:20
slope onto a 0.1 m shelf), to ``--end`` (4 s: the crest reaches the shelf's end).

* reference: uniform particles at ``--ref-dx`` (default 7 mm; 5 mm took 2.8 h on 2 ranks) in the
  layout ``--ref-layout`` (default ``displaced``);
* uniform runs at ``--uniform-dx`` (2, 1.4, 1 cm);
* sigma runs with ``N`` rows in every column (``--rows`` 8, 12, 16, 24; ``H_hat = N dx``) at each
  horizontal spacing ``--sigma-dx`` (1 and 2 cm): real vertical spacing ``D / N``; at 1 cm coarser
  than dx in the 0.2 m deep part for N < 20 and finer than the uniform runs' on the shelf, at 2 cm
  flat particles (alpha = N dx / D > 1) except N = 8 in the deep part. A combination the map
  cannot hold (alpha above 4 on the 0.1 m shelf: N = 24 at 2 cm) is reported and not run. The
  sigma runs use the case's DS metric (``--ds-stretch column``, ``stabilisation.ds.stretch``; their
  tags end in ``_stretch``); ``--ds-stretch none column`` makes each with either (the uniform runs
  with ``none``: the stretch is sigma's).

Wave layouts (``--layouts``, ``fluid[0].wave.rows``; default ``displaced``, the case's): ``fill``
(rows of dx up to the wave's surface; the first runs' layout, worse at every resolution:
``bench/results/sigma_savings_copy_walls.csv``) and ``displaced`` (the still water's particles
moved by the wave's displacement); the uniform and sigma runs are made with each (tags of the
layouts other than ``fill`` end in ``_<layout>``). Savings compare runs of the same layout.

"Uniform particles" are the bottom-fitted map with alpha = 1: spacing dx in both directions, rows
following the bed (sph2mpi's identity map has no bed but z = 0); their number of rows is D / dx.
Every run uses the case's settings otherwise, ``time.dt_max = 0.05 s/m * dx`` (5e-4 s per cm), on
``--ranks`` ranks, one after the other, each into ``runs/sigma_savings/<tag>/`` (a finished run is
not repeated; an interrupted one continues with --restart; a directory holding a run of a
different case is refused: ``--fresh`` or another ``--runs``).

Gauge error: for each gauge G1-G5 the RMSE of the water level against the reference's over
[0, end], in units of the wave height H = 0.04 m; the run's error is the mean over the gauges.
Wall time: the time loop as the run reports it (without mpirun and import start-up).
Written: ``bench/results/sigma_savings.csv`` (one row per run) and ``sigma_savings.png`` (error
against particle count and against wall time), and the savings: for each sigma run the particle
count and wall time a uniform run needs for the same error (log-log interpolation between the
uniform runs), divided by the sigma run's.
"""

import argparse
import csv
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

import mpi_runs  # noqa: E402

CASE = os.path.join(ROOT, "cases", "sigma_solitary_wave.yaml")
RESULTS = os.path.join(HERE, "results")
H_WAVE = 0.04


def base_case(end, layout):
    from sph2mpi.case import parse_case
    case = parse_case(CASE).to_dict()
    case["time"]["end"] = end
    case["output"]["interval"] = max(end / 4, 0.05)       # frames only for restarts and a look
    case["fluid"][0]["wave"]["rows"] = layout
    return case


def uniform_case(dx, end, layout="fill"):
    case = base_case(end, layout)
    tr = case["transform"]
    case["transform"] = {"kind": "bottom_fitted", "bottom": tr["bottom"]}
    case["stabilisation"]["ds"]["stretch"] = "none"        # the column stretch is sigma's
    case["resolution"]["dx"] = dx
    case["time"]["dt_max"] = 0.05 * dx
    return case


def sigma_case(dx, rows, end, layout="fill", stretch="none"):
    case = base_case(end, layout)
    case["transform"]["H_hat"] = rows * dx
    case["resolution"]["dx"] = dx
    case["time"]["dt_max"] = 0.05 * dx
    case["stabilisation"]["ds"]["stretch"] = stretch
    return case


def jobs(args):
    """``(tag, kind, dx, rows, layout, case)`` of every run (the reference in ``--ref-layout``)."""
    from sph2mpi.case import CaseError, parse_case
    out = [("reference", "uniform", args.ref_dx, None, args.ref_layout,
            uniform_case(args.ref_dx, args.end, args.ref_layout))]
    for lay in args.layouts:
        sfx = "" if lay == "fill" else f"_{lay}"
        out += [(f"uniform_dx{100 * dx:g}cm{sfx}", "uniform", dx, None, lay,
                 uniform_case(dx, args.end, lay)) for dx in args.uniform_dx]
        for dx, n, stretch in ((dx, n, st) for dx in args.sigma_dx for n in args.rows
                               for st in args.ds_stretch):
            tag = f"sigma_N{n}_dx{100 * dx:g}cm{sfx}" + ("" if stretch == "none" else "_stretch")
            case = sigma_case(dx, n, args.end, lay, stretch)
            try:
                parse_case(case)
            except CaseError as exc:          # e.g. alpha above the cap on the shelf
                print(f"[sigma_savings] {tag}: not run: {exc}")
                continue
            out.append((tag, "sigma", dx, n, lay, case))
    return out


def gauges(out, name):
    from sph2mpi.io.frames import read_gauges
    path = os.path.join(out, name + "_gauges.csv")
    return read_gauges(path) if os.path.exists(path) else None


def gauge_error(g, ref, names, height=H_WAVE):
    """Mean over the gauges of the RMSE of the level against the reference's (``ref``: "time" and
    a level per gauge), in units of the wave height (``height``), and the per-gauge list."""
    errs = []
    for n in names:
        t, y = ref["time"], ref[n]
        ok = np.isfinite(y) & (t <= g["time"][-1] + 1e-9)
        ys = np.interp(t[ok], g["time"], np.nan_to_num(g[n], nan=0.0))
        errs.append(float(np.sqrt(np.mean((ys - y[ok]) ** 2))) / height)
    return float(np.mean(errs)), errs


def savings(rows):
    """Particles and wall time a uniform run of the same wave layout would need for each sigma
    run's error."""
    for lay in dict.fromkeys(r["layout"] for r in rows):
        _savings([r for r in rows if r["layout"] == lay])


def _savings(rows):
    uni = [r for r in rows if r["kind"] == "uniform" and r["tag"] != "reference"]
    for r in rows:
        if r["kind"] != "sigma":
            continue
        for key in ("particles", "wall_s"):
            need = same_error(uni, "error_H", key, r["error_H"])
            r[f"uniform_{key}_same_error"] = need
            r[f"saving_{key}"] = need / r[key] if np.isfinite(need) else float("nan")


def same_error(uniform, error_key, key, error):
    """``key`` (particles, wall time) that the uniform runs need for ``error``: log-log
    interpolation between the runs (sorted by error), nan outside their range of errors."""
    uni = sorted((u for u in uniform if np.isfinite(u[error_key])), key=lambda u: u[error_key])
    if len(uni) < 2 or not np.isfinite(error):
        return float("nan")
    le = np.log([u[error_key] for u in uni])
    lv = np.log([u[key] for u in uni])
    e = np.log(error)
    return float(np.exp(np.interp(e, le, lv))) if le[0] <= e <= le[-1] else float("nan")


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for ax, key, label in ((axes[0], "particles", "particles"),
                           (axes[1], "wall_s", "wall time [s], mpirun -n 2")):
        def group(r):                     # one line per (kind, layout) and sigma spacing
            return r["kind"], r["layout"], r["dx"] if r["kind"] == "sigma" else None

        runs = [r for r in rows if r["tag"] != "reference"]
        sigma_dx = sorted({r["dx"] for r in runs if r["kind"] == "sigma"})
        for kind, lay, gdx in dict.fromkeys(map(group, runs)):
            rr = sorted((r for r in runs if group(r) == (kind, lay, gdx)), key=lambda r: r[key])
            ax.loglog([r[key] for r in rr], [r["error_H"] for r in rr],
                      ("s" if kind == "uniform" else "o") + LAYOUT_LINES[lay],
                      color="C0" if kind == "uniform" else ("C3", "C1", "C2", "C4")[sigma_dx.index(gdx) % 4],
                      label=("uniform (alpha = 1)" if kind == "uniform" else
                             f"sigma, N rows, dx {100 * gdx:g} cm") + f", rows: {lay}")
            for r in rr:
                ax.annotate(f"dx {100 * r['dx']:g} cm" if kind == "uniform" else
                            f"N = {r['rows']}",
                            (r[key], r["error_H"]), fontsize=7, textcoords="offset points",
                            xytext=(4, 4))
        ax.set_xlabel(label)
        ax.set_ylabel("gauge RMSE against the reference / H")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    ref = next((r for r in rows if r["tag"] == "reference"), None)
    fig.suptitle("Solitary wave (H/d = 0.2) up a 1:20 slope onto a shelf: gauges G1-G5 against the "
                 f"uniform reference (dx {100 * ref['dx']:g} cm, {ref['particles']} particles)"
                 if ref else "", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: line style of each wave layout in the plots
LAYOUT_LINES = {"fill": "-", "still": ":", "displaced": "--"}


def plot_gauges(rows, runs, names, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.0 * len(names)), sharex=True)
    for r in rows:
        g = gauges(os.path.join(runs, r["tag"]), "sigma_solitary_wave")
        for ax, n in zip(axes, names):
            ax.plot(g["time"], g[n], "k-" if r["tag"] == "reference" else "-",
                    lw=1.4 if r["tag"] == "reference" else 0.8, label=r["tag"])
            ax.set_ylabel(f"{n} level [m]")
    axes[0].legend(fontsize=6, ncol=3)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--end", type=float, default=4.0)
    ap.add_argument("--ref-dx", type=float, default=0.007)
    ap.add_argument("--ref-layout", default="displaced", choices=list(LAYOUT_LINES))
    ap.add_argument("--uniform-dx", type=float, nargs="+", default=[0.02, 0.014, 0.01])
    ap.add_argument("--sigma-dx", type=float, nargs="+", default=[0.01, 0.02])
    ap.add_argument("--rows", type=int, nargs="+", default=[8, 12, 16, 24])
    ap.add_argument("--layouts", nargs="+", default=["displaced"],
                    choices=list(LAYOUT_LINES), help="wave row layouts (fluid[0].wave.rows)")
    ap.add_argument("--ds-stretch", nargs="+", default=["column"], choices=["none", "column"],
                    help="DS metrics of the sigma runs (stabilisation.ds.stretch; the case's is "
                         "column; tags of 'column' end in _stretch)")
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--fresh", action="store_true", help="run every point again")
    ap.add_argument("--report", action="store_true", help="run nothing; tables from finished runs")
    ap.add_argument("--runs", default=os.path.join(ROOT, "runs", "sigma_savings"))
    ap.add_argument("--out", default=os.path.join(RESULTS, "sigma_savings.csv"))
    args = ap.parse_args(argv)
    rows = []
    todo = jobs(args)
    for tag, kind, dx, n, lay, case in todo:
        out = os.path.join(args.runs, tag)
        if args.report and not os.path.exists(os.path.join(out, "summary.json")):
            continue
        s = mpi_runs.run(case["name"], case, out, args.ranks, args.fresh, label="sigma_savings")
        if s["exit"] != 0 or s.get("t_end", 0.0) < args.end - 1e-9:
            print(f"[sigma_savings] {tag}: not finished (exit {s['exit']}): {s['message']}")
            continue
        rows.append({"tag": tag, "kind": kind, "dx": dx, "rows": n, "layout": lay,
                     "particles": s["particles"],
                     "steps": s["steps"], "wall_s": s.get("run_wall_s") or s["wall_s"], "ranks": s["ranks"],
                     "restarted": s["restarted"]})
    ref = next((r for r in rows if r["tag"] == "reference"), None)
    if ref is None:
        print("[sigma_savings] no finished reference run yet")
        return 0
    from sph2mpi.case import parse_case
    names = [g.name for g in parse_case(CASE).output.gauges]
    g_ref = gauges(os.path.join(args.runs, "reference"), "sigma_solitary_wave")
    for r in rows:
        g = gauges(os.path.join(args.runs, r["tag"]), "sigma_solitary_wave")
        r["error_H"], per = gauge_error(g, g_ref, names)
        r.update({f"error_{n}_H": e for n, e in zip(names, per)})
        r.update({f"crest_{n}_m": float(np.nanmax(g[n])) for n in ("G4", "G5")})
    savings(rows)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    base = os.path.splitext(args.out)[0]
    plot(rows, base + ".png")
    for lay in args.layouts:
        sel = [r for r in rows if r["tag"] == "reference" or (r["layout"] == lay)]
        plot_gauges(sel, args.runs, names,
                    base + ("_gauges.png" if lay == "fill" else f"_gauges_{lay}.png"))
    for r in rows:
        extra = ""
        if "saving_particles" in r:
            extra = (f"  uniform needs {r['saving_particles']:.2f}x the particles, "
                     f"{r['saving_wall_s']:.2f}x the wall time" if np.isfinite(r["saving_particles"])
                     else "  error outside the uniform runs' range")
        print(f"{r['tag']:24s} {r['particles']:7d} particles {r['wall_s']:8.0f} s  "
              f"error {r['error_H']:.4f} H{extra}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
