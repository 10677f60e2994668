"""The report's figures from any result: peak loads drawn on the assembly, branch-angle curves.

Each function returns a ``matplotlib.figure.Figure`` made without pyplot, so it chooses no backend and
leaves no figure open: a notebook shows it, ``fig.savefig(path)`` writes it at its own dpi.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from granwave.results import SimulationResult


def peaks_on_assembly(res: SimulationResult, input_peak: float, label_above: float = 0.1, title: str = "",
                      max_labels: int = 12, scale: float | None = None) -> Figure:
    """Normalized peak contact loads drawn on the assembly (Paper B Figs. 4-5, Paper C Figs. 7-11, Paper E Fig. 12).

    Each contact is a bar between the disk centres, its width and colour the peak
    load over the input; the ``max_labels`` largest bars above ``label_above`` carry
    their value, each placed where it overlaps no other label (beside its bar if its
    centre is taken, left out if no place is free).  The frame's walls (the run's
    ``loading.walls``) are drawn, and a scale bar of ``scale`` metres (None: one
    disk diameter).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    a = res.assembly
    fig = Figure(figsize=(6, 6), dpi=130)
    FigureCanvasAgg(fig)            # a renderer to measure the labels with; the global backend is untouched
    ax = fig.subplots()
    for (x, y), r, m in zip(a.positions, a.radii, a.material):
        ax.add_patch(Circle((x, y), r, fill=False, lw=0.6, color="0.3" if a.materials[m].name != "steel" else "k"))
    pad = 1.5 * a.radii.max()
    ax.set_xlim(a.positions[:, 0].min() - pad, a.positions[:, 0].max() + pad)
    ax.set_ylim(a.positions[:, 1].min() - 2 * pad, a.positions[:, 1].max() + pad)
    walls = getattr(getattr(res, "loading", None), "walls", None) or []
    if walls:
        ax.add_collection(LineCollection([[w.a, w.b] for w in walls], colors="0.25", linewidths=3,
                                         label="frame"))
    length = 2 * a.radii.mean() if scale is None else scale
    ax.add_artist(AnchoredSizeBar(ax.transData, length, f"{length * 1e3:.3g} mm", "lower left", pad=0.3,
                                  frameon=False, size_vertical=length / 15, fontproperties={"size": 8}))
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(title, fontsize=9)
    if res.peak_pairs.shape[0]:
        ia, ib = a.index_of(res.peak_pairs[:, 0]), a.index_of(res.peak_pairs[:, 1])
        segs = np.stack([a.positions[ia], a.positions[ib]], axis=1)
        val = res.peak_normal / input_peak
        lc = LineCollection(segs, linewidths=0.5 + 6 * val / max(val.max(), 1e-12), cmap="inferno_r")
        lc.set_array(val)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.7, label="peak contact load / input")
    fig.tight_layout()
    if res.peak_pairs.shape[0]:     # last: the layout is fixed, so the boxes measured are those drawn
        top = [k for k in np.argsort(-val, kind="stable")[:max_labels] if val[k] >= label_above]
        _place_labels(fig, ax, [(segs[k], f"{val[k]:.2f}") for k in top], a.radii.mean())
    return fig


def _place_labels(fig: Figure, ax, labels, step: float) -> None:
    """Each (bar, text) at the first of its bar's centre and points beside it (``step`` m across the bar, then
    along it) whose box overlaps no label placed before; a label with no free place is left out."""
    renderer = fig.canvas.get_renderer()
    taken = []
    for seg, text in labels:
        mid = seg.mean(axis=0)
        along = (seg[1] - seg[0]) / max(np.hypot(*(seg[1] - seg[0])), 1e-300)
        across = np.array([-along[1], along[0]])
        tries = [mid] + [mid + f * step * d for f in (0.6, 1.2) for d in (across, -across, along, -along)]
        for xy in tries:
            t = ax.text(xy[0], xy[1], text, fontsize=8, ha="center", va="center", color="tab:blue",
                        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8))
            box = t.get_window_extent(renderer).expanded(1.05, 1.1)
            if not any(box.overlaps(b) for b in taken):
                taken.append(box)
                break
            t.remove()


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
