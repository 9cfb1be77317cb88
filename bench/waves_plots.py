"""The plots of bench/waves.py (``./run bench waves --report``): the sloshing series, the
one-at-a-time changes, the convergence in dx, and the solitary wave's crest."""

import os

import numpy as np


def plot_solitary(rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4))
    for k, r in enumerate(rows):
        x = (np.asarray(r["crest_x"]) - r["crest_x"][0]) / r["depth"]
        ax.plot(x, np.asarray(r["crest_height"]) / r["crest_height"][0], lw=1.0,
                ls=("-", "--", ":", "-.")[k // 10 % 4], label=r["variant"])
    ax.axhspan(0.97, 1.03, color="0.9", label="goal: within 3 %")
    ax.set_xlabel("depths travelled")
    ax.set_ylabel("crest height / its reading at t = 0")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("solitary wave on constant depth (d = 0.1 m): bench/waves.py")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "waves_solitary.png"), dpi=110)
    print(f"wrote {out}/waves_solitary.csv, waves_solitary.png")


def plot_ablations(rows, out):
    """Horizontal bars: period error, loss per period and |v|max / linear theory per variant."""
    import matplotlib.pyplot as plt
    rows = sorted(rows, key=lambda r: (not r["variant"].startswith("tank"), r["variant"]))
    names = [r["variant"].replace("_dx1", "") for r in rows]
    y = np.arange(len(rows))
    fig, axes = plt.subplots(1, 3, figsize=(13, 0.3 * len(rows) + 1.5), sharey=True)
    stopped = [bool(r["failure"]) for r in rows]
    for ax, vals, label, goal in (
            (axes[0], [100 * r["period_error"] for r in rows], "period error [%]", 0.5),
            (axes[1], [100 * r["loss_per_period"] for r in rows], "amplitude lost per period [%]", 2.0),
            (axes[2], [r["vmax"] / r["v_linear"] for r in rows], "|v|max / (a omega / tanh kd)", 1.0)):
        vals = np.nan_to_num(np.asarray(vals, dtype=float), nan=0.0)
        ax.barh(y, vals, color=["0.7" if s else ("C3" if n.startswith("waves") else "C0")
                                for s, n in zip(stopped, names)])
        ax.axvline(goal, color="gray", ls=":")
        if goal != 1.0:
            ax.axvline(-goal, color="gray", ls=":")
        ax.set_xlabel(label)
    axes[2].set_xscale("log")
    axes[0].set_yticks(y)
    axes[0].set_yticklabels([n + (" (stopped)" if s else "") for n, s in zip(names, stopped)], fontsize=7)
    axes[0].invert_yaxis()
    fig.suptitle("sloshing at dx = 1 cm, one change at a time (bench/waves.py); dotted: the goals")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "waves_ablations.png"), dpi=110)


def plot(rows, out, stokes_loss):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    panels = ((lambda r: r["variant"].startswith(("tank_dx", "waves_dx", "dynamic_dx"))
               and r["dx"] == 0.01,
               "dx = 1 cm: the hydrostatic tank's settings (tank_), the first session's wave settings "
               "(waves_) and the wave settings (dynamic_)"),
              (lambda r: r["variant"].startswith(("waves_dx", "dynamic_dx")),
               "the wave settings: resolution and scheme"))
    for ax, (pick, title) in zip(axes, panels):
        for k, r in enumerate(x for x in rows if pick(x)):
            t, y = np.asarray(r["t"]) / r["T_linear"], np.asarray(r["eta1"]) / r["amplitude"]
            ax.plot(t, y, lw=1.0, ls=("-", "--", ":", "-.")[k // 10 % 4], label=r["variant"])
        T = np.linspace(0, 4, 400)
        ax.plot(T, np.cos(2 * np.pi * T), "k", lw=0.8, label="linear theory (undamped)")
        ax.set_ylabel("eta_1 / a")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=6, ncol=4)
    axes[-1].set_xlabel("t / T_linear")
    fig.suptitle("sloshing, first mode from the centre of mass (bench/waves.py)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "waves_sloshing.png"), dpi=110)
    plot_ablations([r for r in rows if r["dx"] == 0.01 and r["scheme"] == "proposed"
                    and abs(r["kd"] - np.pi / 2) < 1e-9 and r["amplitude"] == 0.005], out)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for family, colour in (("tank_dx", "C0"), ("waves_dx", "C3"), ("dynamic_dx", "C2")):
        for scheme, mk in (("proposed", "o-"), ("conventional", "s--")):
            rs = sorted((r for r in rows if r["variant"].startswith(family) and r["scheme"] == scheme
                         and np.isfinite(r["period_error"])), key=lambda r: r["dx"])
            if not rs:
                continue
            dx = [100 * r["dx"] for r in rs]
            label = f"{family.rstrip('_dx')} settings, {scheme}"
            axes[0].loglog(dx, [max(abs(r["period_error"]), 1e-5) * 100 for r in rs], mk,
                           color=colour, label=label)
            axes[1].semilogx(dx, [r["loss_per_period"] * 100 for r in rs], mk, color=colour,
                             label=label)
    axes[0].axhline(0.5, color="gray", ls=":", label="goal (dx = 1 cm)")
    axes[1].axhline(2.0, color="gray", ls=":", label="goal (dx = 1 cm)")
    axes[1].axhline(100 * stokes_loss, color="k", ls="-.", lw=0.8,
                    label="laminar Stokes layers")
    axes[0].set_ylabel("|period error| [%]")
    axes[1].set_ylabel("amplitude lost per period [%]")
    for ax in axes:
        ax.set_xlabel("dx [cm]")
        ax.legend(fontsize=7)
    fig.suptitle("sloshing (kd = pi/2, a/d = 0.02): bench/waves.py")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "waves_sloshing_convergence.png"), dpi=110)
    print(f"wrote {out}/waves_sloshing.csv, waves_sloshing.png, waves_sloshing_convergence.png, "
          "waves_ablations.png")
