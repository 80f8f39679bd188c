"""Plots for the impact model (maps as in paper Figs 2.9–2.26, Pareto front, workspace
map). Each function takes ``ax=`` (a new one-column house-style figure when None) and
returns the axes; legends sit outside the data."""

from __future__ import annotations

import numpy as np

from .._figures import OKABE_ITO, house_style, legend_outside, new_figure

_styled = house_style()
"""Plot functions here run under the house style (see :func:`.._figures.house_style`)."""


__all__ = ["plot_map", "plot_pareto", "plot_workspace_map", "plot_worst_case_phi"]


def _ax(ax, aspect=0.85):
    """The given axes, or those of a new one-column (3.5 in) house-style figure."""
    if ax is None:
        _, ax = new_figure(width="one", aspect=aspect)
    return ax


ENERGY_GAIN_LABEL = "impact adds kinetic energy\n(paper's friction law as printed)"


@_styled
def plot_map(x, y, z, *, ax=None, xlabel="", ylabel="", zlabel="", title="", levels=20,
             energy_gain=None):
    """Filled contour map ``z(x, y)`` on a regular grid (``z`` shaped (len(y), len(x)))
    with labelled contour lines and a colour bar. ``energy_gain`` (bool, shaped like
    ``z``): the points where the impact adds kinetic energy, hatched, with a legend entry
    below the axes when there are any."""
    ax = _ax(ax)
    x, y, z = np.asarray(x), np.asarray(y), np.asarray(z)
    cs = ax.contourf(x, y, z, levels=levels, cmap="viridis")
    ax.figure.colorbar(cs, ax=ax, label=zlabel)
    if energy_gain is not None and np.asarray(energy_gain, bool).any():
        from matplotlib.patches import Patch

        g = np.asarray(energy_gain, bool).astype(float)
        ax.contourf(x, y, g, levels=[0.5, 1.5], colors="none", hatches=["////"])
        ax.contour(x, y, g, levels=[0.5], colors="w", linewidths=0.8)
        ax.legend(handles=[Patch(facecolor="none", edgecolor="k", hatch="////",
                                 label=ENERGY_GAIN_LABEL)],
                  loc="upper center", bbox_to_anchor=(0.5, -0.2), borderaxespad=0.0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    _labelled_contours(ax, x, y, z)
    return ax


def _labelled_contours(ax, x, y, z, *, levels: int = 6, margin_px: float = 3.0,
                       max_rounds: int = 4):
    """Black contour lines with inline value labels, none cut by the axes edge.

    Matplotlib places a contour label where the line is long enough, not where the label
    fits inside the axes. So the labels are placed on a laid-out figure, those not lying
    wholly inside the axes (``margin_px`` from the edge) are dropped, and the contours are
    drawn again with labels only at the kept places — repeated (at most ``max_rounds``
    times) until every label drawn fits."""
    fig = ax.figure
    manual = None
    for _ in range(max_rounds):
        cl = ax.contour(x, y, z, levels=levels, colors="k", linewidths=0.5)
        if manual is not None and not manual:
            return cl
        texts = ax.clabel(cl, fontsize=8, fmt="%.3g",
                          manual=False if manual is None else manual)
        fig.draw_without_rendering()
        box = ax.get_window_extent().padded(-margin_px)
        inside = [box.contains(*t.get_window_extent().p0)
                  and box.contains(*t.get_window_extent().p1) for t in texts]
        if all(inside):
            return cl
        # the label anchors in data coordinates (labelXYs are display coordinates)
        xy = ax.transData.inverted().transform(np.asarray(cl.labelXYs, float).reshape(-1, 2))
        manual = [tuple(p) for p, ok in zip(xy, inside, strict=True) if ok]
        cl.remove()
    cl = ax.contour(x, y, z, levels=levels, colors="k", linewidths=0.5)
    return cl  # no label fits after max_rounds: the lines without labels


@_styled
def plot_pareto(pn, gamma_deg, *, ax=None, grid_pn=None, grid_gamma_deg=None, title="",
                grid_label="grid (θ2, θ4, α)"):
    """Pareto front of normal impulse against departure angle (optionally over a cloud of
    grid points)."""
    ax = _ax(ax)
    if grid_pn is not None:
        ax.scatter(grid_gamma_deg, grid_pn, s=3, c="0.75", label=grid_label, rasterized=True)
    order = np.argsort(gamma_deg)
    ax.plot(np.asarray(gamma_deg)[order], np.asarray(pn)[order], "o-", c=OKABE_ITO["vermilion"], ms=3, label="IPOPT ε-constraint")
    ax.set_xlabel("departure angle γ (deg)")
    ax.set_ylabel("normal impulse Pn (N s)")
    ax.set_title(title)
    legend_outside(ax, where="below", ncols=1)
    return ax


@_styled
def plot_workspace_map(x, y, z, *, optimum=None, ax=None, r_in=None, r_out=None, zlabel="",
                       title="", optimum_label="optimum (IPOPT)"):
    """Worst case over φ on the reachable workspace (NaN outside), optimum marked."""
    ax = _ax(ax, aspect=1.0)
    cs = ax.pcolormesh(x, y, z, shading="auto", cmap="viridis")
    ax.figure.colorbar(cs, ax=ax, label=zlabel, shrink=0.8)
    th = np.linspace(0, 2 * np.pi, 400)
    lab = "reach of the arm (|a1 ± a2|)"
    for r in (r_in, r_out):
        if r:
            ax.plot(r * np.cos(th), r * np.sin(th), "k--", lw=0.7, label=lab)
            lab = None
    ax.plot([0], [0], "k+", ms=8, label="robot base (joint-1 axis)")
    if optimum is not None:
        ax.plot([optimum[0]], [optimum[1]], "*", c="w", ms=11, mec="k", mew=0.8,
                label=optimum_label)
    legend_outside(ax, where="below", ncols=1)
    ax.set_aspect("equal")
    ax.set_xlabel("hole x (m)")
    ax.set_ylabel("hole y (m)")
    ax.set_title(title)
    return ax


@_styled
def plot_worst_case_phi(phi_deg, values, *, ax=None, label="", ylabel=""):
    """An objective against the contact location φ (the inner max of the min–max)."""
    ax = _ax(ax)
    ax.plot(phi_deg, values, label=label)
    ax.set_xlabel("contact location φ (deg)")
    ax.set_ylabel(ylabel)
    if label:
        legend_outside(ax)
    return ax
