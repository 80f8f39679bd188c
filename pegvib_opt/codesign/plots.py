"""Figures of the co-design front (each returns its figure; axes-level helpers take ``ax=``).
House style: one column (front_2d) or two columns (front_pairwise), legends outside the
data, the paper's design marked with a star and labelled "paper" on the axes."""

from __future__ import annotations

from .._figures import house_style, legend_outside, new_figure, plain_log_ticks

_styled = house_style()
"""Plot functions here run under the house style (see :func:`.._figures.house_style`)."""


__all__ = ["plot_front_2d", "plot_front_pairwise", "scatter_front"]

_LABELS = {"worst_Pn_Ns": "worst-case Pn over φ (N s)",
           "worst_gamma_deg": "worst-case γ over φ (deg)"}
_PAPER_COLOR = "#d62728"


def _label(c: str) -> str:
    if c.endswith("_engagement_time_upper_s"):  # the guaranteed upper bracket (issue 23)
        q = c.split("_")[0]
        return f"{q.upper() if q.startswith('p') else q} engagement time, upper bracket (s)"
    if c.endswith("_engagement_time_s"):
        return f"{c.split('_')[0].upper() if c.startswith('p') else c.split('_')[0]} engagement time (s)"
    return _LABELS.get(c, c)


@_styled
def scatter_front(front, x: str, y: str, *, ax, color: str | None = None, paper=None,
                  paper_xy=None, knees=None, grid=None):
    """One pair of objectives: grid front (grey), front points (coloured by ``color``),
    knees (diamonds) and the paper's design (red star at ``paper_xy``, labelled "paper").
    Returns the front's scatter (for a colour bar)."""
    if grid is not None and len(grid):
        ax.scatter(grid[x], grid[y], s=6, c="0.75", label="grid-check front", zorder=1)
    kw = {"c": front[color], "cmap": "viridis"} if color else {}
    sc = ax.scatter(front[x], front[y], s=14, label="Pareto front (NSGA-II)", zorder=2, **kw)
    if knees is not None and len(knees):
        kn = knees[knees.role == "knee"]
        ax.scatter(kn[x], kn[y], marker="D", s=36, facecolors="none", edgecolors="k",
                   label="knee design", zorder=3)
    if paper_xy is not None:
        ax.scatter([paper_xy[0]], [paper_xy[1]], marker="*", s=110, c=_PAPER_COLOR,
                   edgecolors="k", linewidths=0.5, label="paper's design", zorder=4)
        # right of the star: the paper's design can sit at the axes' left edge (under the
        # moving-hole impact it is the fastest point and infeasible), so not left of it
        ax.annotate("paper", paper_xy, xytext=(7, 0), textcoords="offset points",
                    ha="left", va="center", color=_PAPER_COLOR, fontsize=8, zorder=5)
    ax.set_xlabel(_label(x))
    ax.set_ylabel(_label(y))
    return sc


def _log_time_axis(ax, column: str) -> None:
    if column.endswith("_engagement_time_s"):
        ax.set_xscale("log")
        plain_log_ticks(ax.xaxis)


@_styled
def plot_front_2d(front, columns, *, paper=None, knees=None, grid=None):
    """Engagement time against worst-case Pn, coloured by worst-case γ."""
    t, pn, g = columns
    fig, ax = new_figure(width="one", aspect=1.15)
    sc = scatter_front(front, t, pn, ax=ax, color=g, paper_xy=None if paper is None else
                       (paper[0], paper[1]), knees=knees, grid=grid)
    fig.colorbar(sc, ax=ax, label=_label(g))
    _log_time_axis(ax, t)
    legend_outside(ax, where="below", ncols=2)
    ax.set_title(f"Co-design front: {_label(t).split(' ')[0]} time against worst Pn\n"
                 "(colour: worst γ over φ; all minimised)")
    return fig


@_styled
def plot_front_pairwise(front, columns, *, paper=None, knees=None, grid=None):
    """Every pair of the three objectives (lower triangle) with the paper's design; the
    legend takes the empty upper-right panel."""
    cols = list(columns)
    n = len(cols)
    fig, axes = new_figure(n - 1, n - 1, width="two", aspect=0.8, squeeze=False)
    for i in range(1, n):
        for j in range(n - 1):
            ax = axes[i - 1][j]
            if j >= i:
                ax.set_axis_off()
                continue
            xy = None if paper is None else (paper[j], paper[i])
            scatter_front(front, cols[j], cols[i], ax=ax, paper_xy=xy, knees=knees, grid=grid)
            _log_time_axis(ax, cols[j])
    h, lab = axes[0][0].get_legend_handles_labels()
    if n > 2:
        axes[0][n - 2].legend(h, lab, loc="center")
    else:
        legend_outside(axes[0][0])
    fig.suptitle("Co-design front, every pair of objectives (all minimised; "
                 "paper's design starred)")
    return fig
