"""Plot helpers shared by the benchmarks (matplotlib with the Agg backend, chosen on first use)."""

import numpy as np


def stacked_phases(labels, phases, ylabel, title, path, notes=None):
    """One stacked bar per entry of ``labels``; ``phases`` is a list (one per bar) of
    ``{phase: value}`` with the same keys; ``notes`` an optional text above each bar."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.4, 4.4))
    bottom = np.zeros(len(labels))
    keys = list(phases[0])
    colours = plt.get_cmap("tab20" if len(keys) > 10 else "tab10").colors   # one colour a phase
    for k, colour in zip(keys, colours):
        v = np.array([p[k] for p in phases])
        ax.bar(labels, v, bottom=bottom, label=k, color=colour, width=0.5)
        bottom += v
    for i, note in enumerate(notes or []):
        ax.text(i, bottom[i] * 1.02, note, ha="center", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    handles, names = ax.get_legend_handles_labels()
    ax.legend(handles[::-1], names[::-1], fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def pareto_axes(ax, rows, key, err, xlabel, ylabel, legend):
    """Label each of ``rows``' points ``(r[key], r[err])`` with ``r["label"]`` and finish a
    log-log error-against-cost panel (the savings benchmarks' Pareto plots)."""
    for r in rows:
        ax.annotate(r["label"], (r[key], r[err]), fontsize=6.5, textcoords="offset points",
                    xytext=(4, 3))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel, fontsize=8)
    ax.grid(alpha=0.3, which="both")
    if legend:
        ax.legend(fontsize=7)
