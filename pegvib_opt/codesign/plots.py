"""Figures of the co-design front (each returns its figure; axes-level helpers take ``ax=``)."""

from __future__ import annotations

from .._figures import new_figure

__all__ = ["plot_front_2d", "plot_front_pairwise", "scatter_front"]

_LABELS = {"worst_Pn_Ns": "worst-case Pn over φ (N s)",
           "worst_gamma_deg": "worst-case γ over φ (deg)"}


def _label(c: str) -> str:
    if c.endswith("_engagement_time_s"):
        return f"{c.split('_')[0].upper() if c.startswith('p') else c.split('_')[0]} engagement time (s)"
    return _LABELS.get(c, c)


def scatter_front(front, x: str, y: str, *, ax, color: str | None = None, paper=None,
                  paper_xy=None, knees=None, grid=None):
    """One pair of objectives: grid front (grey), front points (coloured by ``color``),
    knees (diamonds) and the paper's design (red star at ``paper_xy``)."""
    if grid is not None and len(grid):
        ax.scatter(grid[x], grid[y], s=6, c="0.75", label="grid front", zorder=1)
    kw = {"c": front[color], "cmap": "viridis"} if color else {}
    sc = ax.scatter(front[x], front[y], s=18, label="Pareto front", zorder=2, **kw)
    if knees is not None and len(knees):
        kn = knees[knees.role == "knee"]
        ax.scatter(kn[x], kn[y], marker="D", s=40, facecolors="none", edgecolors="k",
                   label="knee", zorder=3)
    if paper_xy is not None:
        ax.scatter([paper_xy[0]], [paper_xy[1]], marker="*", s=120, c="#d62728",
                   label="paper's design", zorder=4)
    ax.set_xlabel(_label(x))
    ax.set_ylabel(_label(y))
    return sc


def plot_front_2d(front, columns, *, paper=None, knees=None, grid=None):
    """Engagement time against worst-case Pn, coloured by worst-case γ."""
    t, pn, g = columns
    fig, ax = new_figure(width="one", aspect=0.85)
    sc = scatter_front(front, t, pn, ax=ax, color=g, paper_xy=None if paper is None else
                       (paper[0], paper[1]), knees=knees, grid=grid)
    fig.colorbar(sc, ax=ax, label=_label(g))
    ax.set_xscale("log")
    ax.legend(fontsize=7, loc="best")
    ax.set_title("Co-design front")
    return fig


def plot_front_pairwise(front, columns, *, paper=None, knees=None, grid=None):
    """Every pair of the three objectives (lower triangle) with the paper's design."""
    cols = list(columns)
    n = len(cols)
    fig, axes = new_figure(n - 1, n - 1, width="two", aspect=0.8, squeeze=False)
    for i in range(1, n):
        for j in range(n - 1):
            ax = axes[i - 1][j]
            if j >= i:
                ax.set_visible(False)
                continue
            xy = None if paper is None else (paper[j], paper[i])
            scatter_front(front, cols[j], cols[i], ax=ax, paper_xy=xy, knees=knees, grid=grid)
            if cols[j].endswith("_engagement_time_s"):
                ax.set_xscale("log")
    h, lab = axes[0][0].get_legend_handles_labels()
    fig.legend(h, lab, loc="upper right", fontsize=7)
    fig.suptitle("Pairwise view of the co-design front")
    return fig
