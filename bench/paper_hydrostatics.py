"""The seed's two hydrostatic studies (ch. 5(1)-(2), METHOD.md §9.1-9.2), both schemes.

    ./run bench paper_hydrostatics                     # the paper's ranges, t = 10 s (hours)
    ./run bench paper_hydrostatics --extended          # plus alpha 0.25, 3, 3.5, 4 and R 6-8 cm
    ./run bench paper_hydrostatics --end 0.5 --alphas 1 2.5 --radii 0.01 0.05   # a quick look
    ./run bench paper_hydrostatics --extended --report # CSV + plots from the runs finished so far

Ellipsoidal particles in the hydrostatic tank (alpha 0.5 ... 2.5 in steps of 0.25) and
bottom-fitted particles over h = R cos(2 pi x / 0.5 m) (R = 1 ... 5 cm); each point is the
shipped case (``cases/hydrostatic_ellipsoidal.yaml``, ``cases/hydrostatic_cosine_bottom.yaml``)
with its transform changed, run to ``--end`` by ``bench/hydrostatic.py`` in its own process, two at
a time (both cores). Writes ``bench/results/paper_hydrostatics.csv`` and ``.png`` (e_L2 of seed
eq. 27 both ways against alpha and R, log scale; a run that went unstable is marked with the time
it stopped).
"""

import argparse
import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import hydrostatic  # noqa: E402

PAPER_ALPHAS = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5]
PAPER_RADII = [0.01, 0.02, 0.03, 0.04, 0.05]
EXTRA_ALPHAS = [0.25, 3.0, 3.5, 4.0]
EXTRA_RADII = [0.06, 0.07, 0.08]


#: the seed's method as METHOD.md specifies it, and this project's defaults (README "Choosing settings")
VARIANTS = {
    "seed": {"moments": "analysis", "free_surface": {"scan": False}},
    "improved": {"moments": "real", "free_surface": {"scan": True}},
}


#: alphas at which the improved variant is run too. For constant alpha both settings build the
#: same operators (tests/test_real_moments.py); the surface scan flags the same particles at
#: alpha = 0.5, 1, 2.5 and 4 (20 steps of the tank: same flags, pressure equal to 5e-11 Pa) but not
#: at 0.25 (measured), so 0.25 is run, and 4 as the check at the top of the range
ALPHA_CHECKS = (0.25, 4.0)


def jobs(alphas, radii, schemes, variants):
    """Largest runs first (cost ~ particle count ~ alpha), so that two workers finish together.
    The cosine-bed points come first: the variants differ there (for constant alpha they build
    the same operators and flag the same surface in still water)."""
    out = []
    for v in variants:
        for R in radii:
            for s in schemes:
                out.append(("hydrostatic_cosine_bottom", s,
                            {"transform": {"kind": "bottom_fitted",
                                           "bottom": {"kind": "cosine", "R": R, "Lx": 0.5}},
                             **VARIANTS[v]}, f"_R{100 * R:g}cm_{v}"))
    for v in variants:
        for a in sorted(alphas, reverse=True):
            if v != "seed" and a not in ALPHA_CHECKS:
                continue
            for s in schemes:
                out.append(("hydrostatic_ellipsoidal", s,
                            {"transform": {"kind": "ellipsoidal", "alpha": a}, **VARIANTS[v]},
                            f"_alpha{a:g}_{v}"))
    return out


def variant(r):
    return r["tag"].rsplit("_", 1)[-1]


def parameter(r):
    tr = r.get("overrides", {}).get("transform") or r.get("transform") or {}
    return ("alpha", tr["alpha"]) if tr.get("kind") == "ellipsoidal" else ("R", tr["bottom"]["R"])


STYLE = {("proposed", "improved"): ("C0", "-", "o"), ("proposed", "seed"): ("C0", "--", "s"),
         ("conventional", "improved"): ("C1", "-", "o"), ("conventional", "seed"): ("C1", "--", "s")}


def status(r):
    if r.get("failure"):
        return f"unstable at t = {r['t']:.3g} s"
    return "stable"


def plot(results, path, end):
    """Stability map and errors: columns alpha / R, rows offset-free / plain e_L2 (seed eq. 27);
    one line per scheme x settings; an unstable point is a cross at the top labelled with the
    time it stopped."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex="col")
    for col, (name, unit) in enumerate((("alpha", ""), ("R", " [cm]"))):
        for row, key in enumerate(("e_L2_offset_free", "e_L2")):
            ax = axes[row, col]
            for (scheme, var), (colour, ls, mk) in STYLE.items():
                rows = sorted((r for r in results if r["scheme"] == scheme and variant(r) == var
                               and parameter(r)[0] == name), key=lambda r: parameter(r)[1])
                xs = [parameter(r)[1] * (100 if name == "R" else 1) for r in rows]
                ok = [(x, r[key]) for x, r in zip(xs, rows) if not r.get("failure")]
                if ok:
                    ax.semilogy(*zip(*ok), ls, marker=mk, color=colour, ms=4,
                                label=f"{scheme}, {var} settings")
                for x, r in zip(xs, rows):
                    if r.get("failure"):
                        ax.plot([x], [0.93], "x", color=colour, ms=9, mew=2,
                                transform=ax.get_xaxis_transform())
                        ax.annotate(f"unstable\nt={r['t']:.2g}s", (x, 0.80 if var == "seed" else 0.68),
                                    xycoords=("data", "axes fraction"), fontsize=6.5, color=colour,
                                    ha="center")
            ax.axhline(0.02, color="k", lw=0.8, ls=":")
            ax.set_ylabel(("offset-free " if row == 0 else "") + "relative L2 pressure error")
            ax.grid(alpha=0.3, which="both")
            if row == 1:
                ax.set_xlabel(name + unit)
            if row == 0 and ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7, loc="center right")
    axes[0, 0].set_title(f"ellipsoidal particles, hydrostatic tank, t = {end:g} s", fontsize=9)
    axes[0, 1].set_title(f"bottom-fitted, cosine bed Lx = 50 cm, t = {end:g} s", fontsize=9)
    fig.suptitle("seed settings: analysis moments, div r < 1.7;  improved: real moments + surface scan"
                 "  (dotted: the 2 % goal)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fields(results, path):
    """The paper's Figs. 2-4 / 6-8 for alpha = 2.5 and R = 5 cm: the offset-free pressure error
    p - rho g (eta0 - dx/(2 alpha) - z) on the particles at the end of each run, per scheme and
    settings, and the pressure-vs-depth scatter against the exact line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from sph2mpi.io.frames import read_frames
    picks = [("alpha", 2.5), ("R", 0.05)]
    panels = [("conventional", "seed"), ("proposed", "seed"), ("proposed", "improved")]
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.5), gridspec_kw={"width_ratios": [1, 1, 1, 0.8]})
    for row, (name, value) in enumerate(picks):
        found = {(r["scheme"], variant(r)): r for r in results
                 if parameter(r) == (name, value) and os.path.exists(r.get("run", ""))}
        for col, key in enumerate(panels):
            ax = axes[row, col]
            r = found.get(key)
            if r is None:
                ax.set_axis_off()
                ax.set_title(f"{key[0]}, {key[1]}: " + (
                    "as seed for constant alpha >= 0.5\n(same operators and surface)"
                    if name == "alpha" and key[1] == "improved" else "not run"), fontsize=8)
                continue
            fr = read_frames(r["run"], last=True)[0]
            f = fr["kind"] == 0
            x, z, p = fr["position"][f, 0], fr["position"][f, 1], fr["pressure"][f]
            alpha = value if name == "alpha" else 1.0
            err = p - 1000 * 9.81 * (0.25 - 0.01 / (2 * alpha) - z)
            lim = max(np.percentile(np.abs(err), 99), 1e-3)
            sc = ax.scatter(x, z, c=err, s=3 if name == "alpha" else 8, cmap="RdBu_r", vmin=-lim, vmax=lim)
            fig.colorbar(sc, ax=ax, fraction=0.05, pad=0.02, label="p error [Pa]")
            ax.set_title(f"{name} = {value * (100 if name == 'R' else 1):g}{' cm' if name == 'R' else ''}: "
                         f"{key[0]}, {key[1]} (t = {fr['time']:.3g} s)\n"
                         f"offset-free e_L2 = {r['e_L2_offset_free']:.2e}, max|v| = {r['max_speed']:.1e} m/s",
                         fontsize=7.5)
            ax.set_aspect("equal")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("z [m]")
            axes[row, 3].plot(p / 1e3, z, ".", ms=1.5, label=f"{key[0]}, {key[1]}")
        zz = np.linspace(0.0, 0.3, 2)
        axes[row, 3].plot(9.81 * (0.25 - zz), zz, "k-", lw=0.8, label="rho g (eta0 - z)")
        axes[row, 3].set_xlabel("p [kPa]")
        axes[row, 3].set_ylabel("z [m]")
        axes[row, 3].legend(fontsize=6.5)
        axes[row, 3].set_xlim(left=-0.1)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def stability_map(results, path):
    """The before/after stability map as a Markdown table: one row per alpha / R, one column per
    scheme x settings, each cell "e_L2 offset-free / plain" or "unstable at t = ..." ("-" not run)."""
    cols = [("proposed", "seed"), ("proposed", "improved"), ("conventional", "seed"),
            ("conventional", "improved")]
    cell = {}
    for r in results:
        cell[(parameter(r), r["scheme"], variant(r))] = (
            f"unstable at t = {r['t']:.2g} s" if r.get("failure") else
            f"{r['e_L2_offset_free']:.1e} / {r['e_L2']:.1e}")
    lines = []
    for name, unit, scale in (("alpha", "", 1.0), ("R", " [cm]", 100.0)):
        values = sorted({parameter(r)[1] for r in results if parameter(r)[0] == name})
        if not values:
            continue
        lines += [f"| {name}{unit} | " + " | ".join(f"{s}, {v}" for s, v in cols) + " |",
                  "|---" * (len(cols) + 1) + "|"]
        for v in values:
            lines.append(f"| {v * scale:g} | " + " | ".join(
                cell.get(((name, v), s, var),
                         "(= seed)" if name == "alpha" and var == "improved" and v >= 0.5 else "-")
                for s, var in cols) + " |")
        lines.append("")
    with open(path, "w") as f:
        f.write("Relative L2 pressure error at the end of each run, offset-free / plain (seed eq. 27,\n"
                "METHOD.md §6.2); written by `./run bench paper_hydrostatics --extended --report`.\n"
                "\"(= seed)\": for constant alpha the improved settings build the seed's operators\n"
                "(tests/test_real_moments.py) and, from alpha = 0.5 up, flag the same surface in the\n"
                "still tank (measured); they are run at alpha = "
                f"{', '.join(f'{a:g}' for a in ALPHA_CHECKS)}. \"-\": not run.\n\n")
        f.write("\n".join(lines))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--end", type=float, default=10.0)
    ap.add_argument("--alphas", type=float, nargs="*", default=PAPER_ALPHAS)
    ap.add_argument("--radii", type=float, nargs="*", default=PAPER_RADII)
    ap.add_argument("--extended", action="store_true", help="add the points beyond the paper")
    ap.add_argument("--schemes", nargs="+", default=["proposed", "conventional"])
    ap.add_argument("--variants", nargs="+", default=["improved", "seed"], choices=list(VARIANTS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--fresh", action="store_true",
                    help="run every point again instead of reusing runs/.../results.jsonl")
    ap.add_argument("--report", action="store_true",
                    help="run nothing: write the CSV and plots from the runs finished so far")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "paper_hydrostatics.csv"))
    args = ap.parse_args(argv)
    alphas = sorted(set(args.alphas + (EXTRA_ALPHAS if args.extended else [])))
    radii = sorted(set(args.radii + (EXTRA_RADII if args.extended else [])))
    runs_dir = os.path.join(hydrostatic.ROOT, "runs", "bench_paper_hydrostatics")
    results = hydrostatic.run_jobs(jobs(alphas, radii, args.schemes, args.variants), args.end,
                                   runs_dir, args.jobs, fresh=args.fresh, cached_only=args.report)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    keys = ["study", "value", "scheme", "settings", "status", "t", "steps", "particles", "e_L2",
            "e_L2_offset_free", "max_speed", "wall_s", "failure"]
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in results:
            study, value = parameter(r)
            w.writerow({**r, "study": study, "value": value, "settings": variant(r),
                        "status": status(r)})
    base = os.path.splitext(args.out)[0]
    plot(results, base + ".png", args.end)
    plot_fields(results, base + "_fields.png")
    stability_map(results, base + "_map.md")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
