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
