"""Where sigma should save (issue 19), second scene: a long wave crossing a 10:1 step in depth, on
uniform, constant-alpha and sigma particles; gauge error against particle count and wall time.

    ./run bench step_savings                     # the runs not yet made (one core each), then the report
    ./run bench step_savings --only uniform_dx5mm sigma_N6_dx8mm   # some runs, then the report
    ./run bench step_savings --report            # CSV, Markdown table and plots from the runs made

The scene is ``bench/longwave_step.yaml``: still water 0.1 m deep, a 1:4.4 slope up to a 0.01 m
shelf, a solitary wave H = 2 mm (H/d1 = 0.02) that is half reflected at the step and carried onto
the shelf at a / d2 ~ 0.3. Uniform particles need dx <= d2 / 4 for four rows on the shelf and so 40
rows offshore; sigma puts N rows in every column. Variants (``VARIANTS``), each with the case's
settings otherwise, one after another on one core each, into ``runs/step_savings/<tag>/``
(``mpi_runs.run``: a finished run is not repeated, an interrupted one continues):

* uniform particles (the bottom-fitted map, alpha = 1) at dx = 5, 3.33, 2.5 mm (2, 3, 4 rows on the
  shelf), without refinement (nothing changes alpha);
* constant flat particles (bottom-fitted ellipsoidal, alpha = 2 and 4 at dx = 1 cm, 8 at 2 cm;
  vertical spacing 5, 2.5, 2.5 mm);
* sigma with N rows (H_hat = N dx, D_min = H_hat / 8 so alpha <= 8) and refinement (the case):
  N = 4 at 1.25 cm, 6 at 8 mm, 8 at 5 mm, 12 at 4 mm.

Error: for each gauge G1-G4 the RMSE of the water level against the shallow-water reference
(``bench/swe_reference.py``: bench/results/longwave_step_reference.csv, made when missing) over
[0, 4.5 s], in units of H; a run's error is the mean over the gauges (``shelf``: over G3, G4). For
each run that is not uniform: the particles and wall time uniform runs need for the same error
(log-log interpolation between them, ``sigma_savings.same_error``; nan outside their range),
divided by the run's; and the largest fluid speed in the run's frames over the reference's largest
depth-averaged speed at that time (the shelf's edge, bench/longwave_step.yaml). Written:
bench/results/step_savings.csv, step_savings.md (runs that stopped too), step_savings.png (error
against particles and wall time) and step_savings_gauges.png.
"""

import argparse
import csv
import os
import re
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

import mpi_runs  # noqa: E402
import plotting  # noqa: E402
import sigma_savings  # noqa: E402
import swe_reference  # noqa: E402

CASE = os.path.join(HERE, "longwave_step.yaml")
NAME = "longwave_step"
RESULTS = os.path.join(HERE, "results")
REFERENCE = os.path.join(RESULTS, "longwave_step_reference.csv")
H_WAVE = 0.002
LEVEL = 0.1             # the still level [m]: the gauges read the level, the reference eta
GAUGES = ("G1", "G2", "G3", "G4")
SHELF = ("G3", "G4")


def _uniform(dx):
    return ("uniform", f"dx {1000 * dx:.3g} mm", {"transform": "bottom_fitted", "dx": dx})


def _flat(alpha, dx):
    return ("constant alpha", f"alpha {alpha}, dx {100 * dx:g} cm",
            {"transform": "bottom_fitted_ellipsoidal", "alpha": alpha, "dx": dx})


def _sigma(rows, dx):
    return ("sigma", f"N {rows}, dx {1000 * dx:g} mm", {"transform": "sigma", "rows": rows, "dx": dx})


#: tag -> (family, label, settings)
VARIANTS = {
    "uniform_dx5mm": _uniform(0.005),
    "uniform_dx3.33mm": _uniform(0.01 / 3),
    "uniform_dx2.5mm": _uniform(0.0025),
    "alpha2_dx1cm": _flat(2, 0.01),
    "alpha4_dx1cm": _flat(4, 0.01),
    "alpha8_dx2cm": _flat(8, 0.02),
    "sigma_N4_dx12.5mm": _sigma(4, 0.0125),
    "sigma_N6_dx8mm": _sigma(6, 0.008),
    "sigma_N8_dx5mm": _sigma(8, 0.005),
    "sigma_N12_dx4mm": _sigma(12, 0.004),
}
STYLE = {"uniform": ("C0", "s-"), "constant alpha": ("C2", "^-"), "sigma": ("C3", "o-")}


def case_of(settings):
    """The case mapping of a variant: ``bench/longwave_step.yaml`` with its map and spacing."""
    from sph2mpi.case import parse_case
    case = parse_case(CASE).to_dict()
    bottom = case["transform"]["bottom"]
    kind, dx = settings["transform"], settings["dx"]
    case["resolution"]["dx"] = dx
    if kind == "sigma":
        h_hat = settings["rows"] * dx
        case["transform"].update(H_hat=h_hat, D_min=h_hat / 8.0)
    else:
        case["transform"] = {"kind": kind, "bottom": bottom}
        if "alpha" in settings:
            case["transform"]["alpha"] = float(settings["alpha"])
        case["refinement"]["enabled"] = False
        case["stabilisation"]["ds"]["stretch"] = "none"          # sigma only
    return case


def run_variant(tag, runs, fresh=False):
    family, label, settings = VARIANTS[tag]
    s = mpi_runs.run(NAME, case_of(settings), os.path.join(runs, tag), 1, fresh, label="step_savings")
    return s


def gauge_errors(out, ref_t, ref):
    """``{G: RMSE / H}`` of a run's gauges against the reference (``sigma_savings.gauge_error``;
    the reference's eta lifted to the still level the gauges read)."""
    levels = {"time": ref_t, **{n: ref[n] + LEVEL for n in GAUGES}}
    _, per = sigma_savings.gauge_error(sigma_savings.gauges(out, NAME), levels, GAUGES, H_WAVE)
    return dict(zip(GAUGES, per))


def rows_of_runs(runs, end):
    if not os.path.exists(REFERENCE):
        t, lv = swe_reference.reference(CASE, 0.001, end, 0.01)
        swe_reference.write(REFERENCE, t, lv)
    ref_t, ref = swe_reference.read(REFERENCE)
    keep = ref_t <= end + 1e-9
    ref_t, ref = ref_t[keep], {n: v[keep] for n, v in ref.items()}
    rows, stopped = [], []
    for tag, (family, label, settings) in VARIANTS.items():
        out = os.path.join(runs, tag)
        path = os.path.join(out, "summary.json")
        if not os.path.exists(path):
            continue
        s = mpi_runs.run(NAME, case_of(settings), out, 1, label="step_savings")
        if s["exit"] != 0 or s.get("t_end", 0.0) < end - 1e-9:
            print(f"[step_savings] {tag}: not finished (exit {s['exit']}): {s.get('message')}")
            why = re.search(r"run stopped: ([^;\n]*)", s.get("stderr") or "")
            stopped.append((tag, family, label, s.get("t_end"), why[1] if why else s.get("message")))
            continue
        err = gauge_errors(out, ref_t, ref)
        t_s, v_s = frame_speeds(out)
        ratio = v_s / np.interp(t_s, ref_t, ref["max_speed"])
        rows.append({"tag": tag, "family": family, "label": label, "dx": settings["dx"],
                     "particles": s["particles"], "steps": s["steps"],
                     "wall_s": s.get("run_wall_s") or s["wall_s"],
                     "error": float(np.mean([err[n] for n in GAUGES])),
                     "shelf": float(np.mean([err[n] for n in SHELF])),
                     **{f"err_{n}": err[n] for n in GAUGES},
                     "speed_ratio_max": float(ratio.max()),
                     "speed_ratio_t": float(t_s[np.argmax(ratio)])})
    uni = [r for r in rows if r["family"] == "uniform"]
    for r in rows:
        for err in ("error", "shelf"):
            for key in ("particles", "wall_s"):
                need = (sigma_savings.same_error(uni, err, key, r[err])
                        if r["family"] != "uniform" else float("nan"))
                r[f"saving_{key}_{err}"] = need / r[key] if np.isfinite(need) else float("nan")
    return rows, stopped, (ref_t, ref)


def frame_speeds(out):
    """``(times, largest fluid speed)`` of a run's frames."""
    from sph2mpi.io.frames import read_frames
    frames = read_frames(out)
    return (np.array([f["time"] for f in frames]),
            np.array([np.sqrt(np.max(np.sum(f["velocity"][f["kind"] == 0] ** 2, axis=1)))
                      for f in frames]))


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for i, (err, elabel) in enumerate((("error", "gauge RMSE / H, G1-G4"),
                                        ("shelf", "gauge RMSE / H, shelf (G3, G4)"))):
        for j, (key, xlabel) in enumerate((("particles", "particles (fluid + walls)"),
                                           ("wall_s", "wall time [s], one core"))):
            ax = axes[i, j]
            for fam, (colour, style) in STYLE.items():
                rr = sorted((r for r in rows if r["family"] == fam), key=lambda r: r[key])
                if rr:
                    ax.loglog([r[key] for r in rr], [r[err] for r in rr], style, color=colour,
                              label=fam)
            plotting.pareto_axes(ax, rows, key, err, xlabel, elabel, i == 0 and j == 0)
    fig.suptitle("Long wave over a 10:1 step (H/d1 = 0.02): gauge error against the shallow-water "
                 "reference and cost", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_gauges(rows, runs, reference, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ref_t, ref = reference
    fig, axes = plt.subplots(len(GAUGES), 1, figsize=(9, 2.3 * len(GAUGES)), sharex=True)
    for ax, n in zip(axes, GAUGES):
        ax.plot(ref_t, 1000 * ref[n], "k-", lw=1.6, label="shallow-water reference")
        for r in rows:
            g = sigma_savings.gauges(os.path.join(runs, r["tag"]), NAME)
            colour = STYLE[r["family"]][0]
            ax.plot(g["time"], 1000 * (g[n] - LEVEL), "-", color=colour, lw=0.8,
                    alpha=0.5 + 0.5 * (r["tag"] in ("uniform_dx2.5mm", "sigma_N6_dx8mm")),
                    label=f"{r['family']}, {r['label']}")
        ax.set_ylabel(f"{n}: eta [mm]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6, ncol=3)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(rows, stopped, path):
    def saving(r, err):
        sp, sw = r[f"saving_particles_{err}"], r[f"saving_wall_s_{err}"]
        if r["family"] == "uniform":
            return "-"
        return f"{sp:.2f}x / {sw:.2f}x" if np.isfinite(sp) else "outside the uniform runs' range"

    with open(path, "w") as fh:
        fh.write("| run | particles | steps | wall [s] | RMSE / H, G1 / G2 / G3 / G4 | mean | shelf "
                 "| largest speed / reference's (at t) | uniform needs (particles / wall), mean "
                 "| : shelf |\n|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            per = " / ".join(f"{r['err_' + n]:.3f}" for n in GAUGES)
            fh.write(f"| {r['family']}, {r['label']} | {r['particles']} | {r['steps']} | "
                     f"{r['wall_s']:.0f} | {per} | {r['error']:.4f} | {r['shelf']:.4f} | "
                     f"{r['speed_ratio_max']:.2f} ({r['speed_ratio_t']:.1f} s) | "
                     f"{saving(r, 'error')} | {saving(r, 'shelf')} |\n")
        for tag, family, label, t_end, message in stopped:
            fh.write(f"| {family}, {label} | stopped at t = {t_end:.2f} s: {message} |||||||||\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="+", choices=list(VARIANTS), help="run only these variants")
    ap.add_argument("--report", action="store_true", help="run nothing; tables from finished runs")
    ap.add_argument("--fresh", action="store_true", help="run the chosen variants again")
    ap.add_argument("--runs", default=os.path.join(ROOT, "runs", "step_savings"))
    ap.add_argument("--end", type=float, default=4.5)
    args = ap.parse_args(argv)
    if not args.report:
        for tag in args.only or list(VARIANTS):
            s = run_variant(tag, args.runs, args.fresh)
            print(f"[step_savings] {tag}: exit {s['exit']}, t_end {s.get('t_end')}")
    rows, stopped, reference = rows_of_runs(args.runs, args.end)
    if not rows:
        print("[step_savings] no finished runs yet")
        return
    csv_path = os.path.join(RESULTS, "step_savings.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    table(rows, stopped, os.path.join(RESULTS, "step_savings.md"))
    plot(rows, os.path.join(RESULTS, "step_savings.png"))
    plot_gauges(rows, args.runs, reference, os.path.join(RESULTS, "step_savings_gauges.png"))
    print(f"wrote {csv_path}, step_savings.md, step_savings.png, step_savings_gauges.png")


if __name__ == "__main__":
    main()
