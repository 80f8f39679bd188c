"""Plots for the vibration-assisted search (chapter 3). Each takes ``ax=`` and returns it.

Lengths are shown in mm and angles in degrees, as in the paper's figures.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colors
from matplotlib.patches import Rectangle

from .._figures import OKABE_ITO, colormap, legend_outside, not_covered_handle, plain_log_ticks
from ..geometry import ToleranceBox, Uncertainty
from ..paths.trajectories import LissajousPath

__all__ = ["plot_kt_map", "plot_ratio_map", "plot_sweep_path", "plot_engagement_cdf",
           "plot_regret"]


def _masked_times(times: np.ndarray) -> np.ma.MaskedArray:
    t = np.asarray(times, dtype=float)
    return np.ma.masked_invalid(np.where(np.isinf(t), np.nan, t))


def _time_mesh(ax, x, y, times_s, t_max_s: float):
    """Log-scaled map of sweep times (s) over x × y with a colour bar (plain-number
    ticks); cells not covered within ``t_max_s`` in the house "not covered" colour.
    Returns the legend handles to add (the "not covered" patch when a cell is)."""
    t = _masked_times(times_s)
    positive = t[t > 0]
    lo = float(positive.min()) if positive.count() else 1.0
    norm = colors.LogNorm(vmin=max(min(lo, t_max_s / 2), 1e-3), vmax=t_max_s)
    mesh = ax.pcolormesh(np.asarray(x), np.asarray(y), t.T, shading="nearest",
                         cmap=colormap(), norm=norm, rasterized=True)
    cb = ax.figure.colorbar(mesh, ax=ax)
    cb.set_label("sweep time (s, log scale)")
    plain_log_ticks(cb.ax.yaxis)
    uncovered = ~np.isfinite(np.asarray(times_s, dtype=float))
    if uncovered.any():
        h = not_covered_handle()
        h.set_label(f"not covered in {t_max_s:g} s")
        return [h]
    return []


def _title(ax, title: str) -> None:
    if title:
        ax.set_title(title)


def plot_kt_map(k, theta_deg, times_s, *, t_max_s: float, ax, title: str = "",
                mark_best: bool = True, tie_rel_tol: float | None = None):
    """Sweep time (s) over k × θ, log colour scale; cells not covered within ``t_max_s``
    in the "not covered" colour; every cell of the tie set at the minimum marked (the
    criterion's exact ties, or within ``tie_rel_tol`` of the minimum: see
    :func:`~pegvib_opt.search.analysis.tie_set`), not one arbitrary best. Legend below
    the axes."""
    from .analysis import QUANTUM_REL, tie_set

    handles = _time_mesh(ax, k, theta_deg, times_s, t_max_s)
    ts = tie_set(k, theta_deg, times_s,
                 rel_tol=QUANTUM_REL if tie_rel_tol is None else tie_rel_tol) \
        if mark_best else None
    if ts is not None:
        (mark,) = ax.plot(ts.k, ts.theta_deg, ls="none", marker="*" if ts.count == 1 else "o",
                          color="white", ms=9 if ts.count == 1 else 3.5, mec="black", mew=0.6,
                          label=_tie_label(ts))
        handles = [mark, *handles]
    if handles:
        legend_outside(ax, where="below", handles=handles, ncols=1)
    ax.set_xlabel("frequency ratio k")
    ax.set_ylabel("phase angle θ (deg)")
    ax.grid(False)
    _title(ax, title)
    return ax


def _tie_label(ts) -> str:
    (k0, k1), (t0, t1) = ts.k_range, ts.theta_range_deg
    n = f"{ts.count} tied points" if ts.count > 1 else "1 point"
    return (f"best: {n} at {ts.time_s:.2f} s\n"
            f"k {k0:.3f}–{k1:.3f}, θ {t0:g}–{t1:g}°")


def plot_ratio_map(k, ratios, times_s, *, t_max_s: float, ax, title: str = ""):
    """Sweep time (s) over k × uncertainty/tolerance ratio (as in Fig 3.12), log colour
    scale, "not covered" cells in the house colour with a legend entry below."""
    handles = _time_mesh(ax, k, ratios, times_s, t_max_s)
    if handles:
        legend_outside(ax, where="below", handles=handles, ncols=1)
    ax.set_xlabel("frequency ratio k")
    ax.set_ylabel("uncertainty / tolerance ratio U/T")
    ax.grid(False)
    _title(ax, title)
    return ax


def plot_regret(k, worst_regret, *, ax, k_best: float | None = None, title: str = ""):
    """Worst relative regret max_ρ t(k, ρ)/t*(ρ) against k (robust-k criterion); k where
    some ratio is not covered (infinite regret) are left out of the line."""
    r = np.asarray(worst_regret, dtype=float)
    ax.semilogy(k, np.where(np.isfinite(r), r, np.nan), lw=1.0,
                label="worst regret (gaps: a ratio never covered)")
    plain_log_ticks(ax.yaxis)
    if k_best is not None:
        ax.axvline(k_best, color=OKABE_ITO["vermilion"], ls="--", lw=1, label=f"robust k = {k_best:.3f}")
        legend_outside(ax, where="below", ncols=1)
    ax.set_xlabel("frequency ratio k")
    ax.set_ylabel("worst regret max$_ρ$ t(k, ρ) / t*(ρ)")
    _title(ax, title)
    return ax


def plot_sweep_path(path: LissajousPath, tolerance: ToleranceBox, uncertainty: Uncertainty, *,
                    t_end_s: float, ax, n: int = 4000, title: str = ""):
    """The path of the tolerance centre over [0, t_end_s] (mm), with the uncertainty
    region U (black outline, labelled "U") and the tolerance square T at t = 0 (orange,
    labelled "T"). The artists carry legend labels for a figure-level legend."""
    t = np.linspace(0.0, t_end_s, n)
    x, y = path.position(t)
    ax.plot(x * 1e3, y * 1e3, lw=0.6, color=OKABE_ITO["blue"], label="path of the peg centre")
    x0, x1, y0, y1 = uncertainty.bounds_m
    ax.add_patch(Rectangle((x0 * 1e3, y0 * 1e3), (x1 - x0) * 1e3, (y1 - y0) * 1e3, fill=False,
                           ec="k", lw=1.0, label="U: uncertainty region of the hole"))
    ax.text(x0 * 1e3, y1 * 1e3, " U", ha="left", va="bottom", fontsize=8)
    tx0, ty0 = (x[0] - tolerance.tx_m / 2) * 1e3, (y[0] - tolerance.ty_m / 2) * 1e3
    ax.add_patch(Rectangle((tx0, ty0), tolerance.tx_m * 1e3, tolerance.ty_m * 1e3, fill=True,
                           alpha=0.35, fc=OKABE_ITO["orange"], ec=OKABE_ITO["orange"],
                           label="T: tolerance square at t = 0"))
    ax.text(x[0] * 1e3, y[0] * 1e3, "T", ha="center", va="center", fontsize=8,
            color="saddlebrown", fontweight="bold")
    ax.set_aspect("equal")
    ax.margins(0.12)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    _title(ax, title)
    return ax


def plot_engagement_cdf(times_s, *, ax, label: str = "", t_max_s: float | None = None):
    """Empirical CDF of engagement times (s) of a uniformly distributed hole offset.
    Call :func:`pegvib_opt._figures.legend_outside` once all curves are drawn."""
    t = np.sort(np.asarray(times_s, dtype=float).ravel())
    frac = np.arange(1, t.size + 1) / t.size
    finite = np.isfinite(t)
    ax.plot(t[finite], frac[finite], lw=1.2, label=label or None)
    ax.set_xlabel("engagement time (s)")
    ax.set_ylabel("fraction of offsets in U engaged")
    ax.set_ylim(0, 1.01)
    if t_max_s is not None:
        ax.set_xlim(0, t_max_s)
    return ax
