"""The report's figures from any result: peak loads drawn on the assembly, branch-angle curves.

Each function returns a ``matplotlib.figure.Figure`` made without pyplot, so it chooses no backend and
leaves no figure open: a notebook shows it, ``fig.savefig(path)`` writes it at its own dpi.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from granwave.results import SimulationResult


def peaks_on_assembly(res: SimulationResult, input_peak: float, label_above: float = 0.1, title: str = "",
                      max_labels: int = 12) -> Figure:
    """Normalized peak contact loads drawn on the assembly (Paper B Figs. 4-5, Paper C Figs. 7-11, Paper E Fig. 12).

    Each contact is a bar between the disk centres, its width and colour the peak
    load over the input; the ``max_labels`` largest bars above ``label_above`` carry
    their value, in a size that reads at a glance.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle

    a = res.assembly
    fig = Figure(figsize=(6, 6), dpi=130)
    ax = fig.subplots()
    for (x, y), r, m in zip(a.positions, a.radii, a.material):
        ax.add_patch(Circle((x, y), r, fill=False, lw=0.6, color="0.3" if a.materials[m].name != "steel" else "k"))
    if res.peak_pairs.shape[0]:
        ia, ib = a.index_of(res.peak_pairs[:, 0]), a.index_of(res.peak_pairs[:, 1])
        segs = np.stack([a.positions[ia], a.positions[ib]], axis=1)
        val = res.peak_normal / input_peak
        lc = LineCollection(segs, linewidths=0.5 + 6 * val / max(val.max(), 1e-12), cmap="inferno_r")
        lc.set_array(val)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.7, label="peak contact load / input")
        top = [k for k in np.argsort(-val, kind="stable")[:max_labels] if val[k] >= label_above]
        for k in top:
            mid = segs[k].mean(axis=0)
            ax.text(mid[0], mid[1], f"{val[k]:.2f}", fontsize=8, ha="center", va="center", color="tab:blue",
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8))
    pad = a.radii.max()
    ax.set_xlim(a.positions[:, 0].min() - pad, a.positions[:, 0].max() + pad)
    ax.set_ylim(a.positions[:, 1].min() - pad, a.positions[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def branch_curves(grid: dict) -> Figure:
    """Transfer ratio P2/P1 and contact duration vs branch angle theta2 for each theta1 (Paper F Figs. 11-12)."""
    fig = Figure(figsize=(9, 3.6), dpi=110)
    ax = fig.subplots(1, 2)
    for t1 in sorted({k[0] for k in grid}):
        t2 = sorted(k[1] for k in grid if k[0] == t1)
        ax[0].plot(t2, [grid[(t1, t)]["P2/P1"] for t in t2], "o-", label=f"theta1 = {t1}")
        ax[1].plot(t2, [grid[(t1, t)]["duration_2"] * 1e6 for t in t2], "o-", label=f"theta1 = {t1}")
    ax[0].set_ylabel("load transfer ratio P2/P1")
    ax[1].set_ylabel("contact-load duration on branch 2 (us)")
    for x in ax:
        x.set_xlabel("branch angle theta2 (degrees)")
        x.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    return fig
