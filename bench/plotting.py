"""Plot helpers shared by the benchmarks (matplotlib with the Agg backend, chosen on first use)."""

import numpy as np


def stacked_phases(labels, phases, ylabel, title, path, notes=None):
    """One stacked bar per entry of ``labels``; ``phases`` is a list (one per bar) of
    ``{phase: value}`` with the same keys; ``notes`` an optional text above each bar."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    bottom = np.zeros(len(labels))
    for k in phases[0]:
        v = np.array([p[k] for p in phases])
        ax.bar(labels, v, bottom=bottom, label=k)
        bottom += v
    for i, note in enumerate(notes or []):
        ax.text(i, bottom[i] * 1.02, note, ha="center", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
