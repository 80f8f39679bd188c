"""Plots of the search-strategy comparison. Each takes ``ax=`` and returns it; lengths
in mm as in the paper's figures. House style (:mod:`pegvib_opt._figures`): legends
outside the data, plain-number log ticks, "not covered" in its own colour."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.patches import Rectangle

from .._figures import (
    NOT_COVERED_COLOR,
    OKABE_ITO,
    legend_outside,
    not_covered_handle,
    plain_log_ticks,
)
from ..paths.base import Scene

FAMILY_STYLES = {
    "lissajous": {"color": OKABE_ITO["blue"], "ls": "-", "marker": "o"},
    "spiral": {"color": OKABE_ITO["orange"], "ls": "--", "marker": "s"},
    "raster": {"color": OKABE_ITO["green"], "ls": "-.", "marker": "^"},
    "waypoints": {"color": OKABE_ITO["reddish_purple"], "ls": ":", "marker": "D"},
}
"""One colour, line style and marker per family in every figure (Okabe-Ito colours,
colour-blind safe; never the not-covered red), so families differ in more than colour."""
_OTHER_STYLE = {"color": OKABE_ITO["sky_blue"], "ls": (0, (5, 1)), "marker": "v"}
FAMILY_COLORS = {f: st["color"] for f, st in FAMILY_STYLES.items()}
"""The colour of each family (:data:`FAMILY_STYLES`)."""

__all__ = ["FAMILY_COLORS", "FAMILY_STYLES", "family_color", "family_style", "plot_path_over_u", "plot_time_cdf", "plot_figure_vs_ratio", "plot_bench_vs_field",
           "finish_log_time_axis"]


def family_color(family: str) -> str:
    """The colour of ``family`` in every figure."""
    return family_style(family)["color"]


def family_style(family: str, *, marker: bool = True) -> dict:
    """Colour, line style and (``marker=True``) marker of ``family``:
    ``ax.plot(x, y, **family_style("spiral"))``."""
    st = dict(FAMILY_STYLES.get(family, _OTHER_STYLE))
    if not marker:
        st.pop("marker")
    return st


def plot_path_over_u(path, scene: Scene, *, ax, t_end_s: float | None = None, title: str = "",
                     n: int = 4000, show_box: bool = True):
    """The path (mm) over the uncertainty region U (light grey square) with the
    tolerance box T (black dashed) drawn around the start."""
    x0, x1, y0, y1 = scene.uncertainty.bounds_m
    ax.add_patch(Rectangle((x0 * 1e3, y0 * 1e3), (x1 - x0) * 1e3, (y1 - y0) * 1e3,
                           fill=True, color="0.9", zorder=0, label="U (offsets searched)"))
    d = getattr(path, "duration_s", math.inf)
    t_end = t_end_s if t_end_s is not None else (d if math.isfinite(d) else 10.0)
    t = np.linspace(0.0, t_end, n)
    x, y = path.position(t)
    ax.plot(np.asarray(x) * 1e3, np.asarray(y) * 1e3, lw=0.8, color="C0", label="path")
    if show_box:
        tx, ty = scene.tolerance.tx_m * 1e3, scene.tolerance.ty_m * 1e3
        ax.add_patch(Rectangle((-tx / 2, -ty / 2), tx, ty, fill=False, ls="--", color="k",
                               lw=0.8, label="T at the start"))
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if title:
        ax.set_title(title)
    return ax


def plot_time_cdf(times_s: np.ndarray, *, ax, weights: np.ndarray | None = None, label: str = "",
                  **kw):
    """Empirical CDF of engagement times (``inf`` = never engaged: the curve stays below
    1 by that fraction); optional weights."""
    f = np.asarray(times_s, float).ravel()
    w = np.full(f.size, 1.0 / f.size) if weights is None else np.asarray(weights, float).ravel()
    order = np.argsort(f)
    fs, cw = f[order], np.cumsum(w[order])
    ok = np.isfinite(fs)
    ax.step(fs[ok], cw[ok], where="post", label=label, **kw)
    ax.set_xlabel("engagement time (s)")
    ax.set_ylabel("fraction of offsets engaged")
    ax.set_ylim(0, 1.02)
    return ax


def finish_log_time_axis(ax, times_s, *, floor_s: float = 0.05) -> None:
    """Log time axis from ``floor_s`` (offsets engaged at once sit at t = 0, off the log
    axis; the CDF's jump at the floor shows their share) with plain-number ticks."""
    t = np.asarray(times_s, float)
    t = t[np.isfinite(t) & (t > 0)]
    top = float(t.max()) * 1.2 if t.size else 10.0
    ax.set_xscale("log")
    ax.set_xlim(floor_s, max(top, 2 * floor_s))
    plain_log_ticks(ax.xaxis)


def plot_figure_vs_ratio(df, *, ax, figure: str = "p95", title: str = ""):
    """``<figure>_s`` against the ratio U/T per family, bracket as error bars, lower bound
    dashed; a family whose figure is unbounded (not covered by ``t_max``) at a ratio is
    drawn at the top edge in the not-covered colour. ``df``: one row per (family, ratio)
    with the comparison table's columns."""
    uncovered = []
    for fam, g in df.groupby("family", sort=False):
        g = g.sort_values("ratio_u_over_t")
        est = g[f"{figure}_s"].to_numpy(float)
        lo = g[f"{figure}_lower_s"].to_numpy(float)
        hi = g[f"{figure}_upper_s"].to_numpy(float)
        finite = np.isfinite(est)
        err = np.vstack([est - lo, np.where(np.isfinite(hi), hi - est, 0.0)])
        ax.errorbar(g["ratio_u_over_t"][finite], est[finite], yerr=err[:, finite], ms=3,
                    capsize=2, label=fam, **family_style(fam))
        uncovered += [(r, fam) for r in g["ratio_u_over_t"][~finite]]
    lb = df.groupby("ratio_u_over_t")[f"lb_{figure}_s"].min()
    ax.plot(lb.index, lb.values, "k--", lw=1, label="lower bound (any path)")
    ax.set_xlabel("ratio U / T (side of U over side of T)")
    ax.set_ylabel(f"{'P95' if figure == 'p95' else figure} engagement time (s)")
    ax.set_yscale("log")
    plain_log_ticks(ax.yaxis)
    handles, labels = ax.get_legend_handles_labels()
    if uncovered:
        xs = [r for r, _ in uncovered]
        ax.plot(xs, [1.0] * len(xs), "v", color=NOT_COVERED_COLOR, ms=5,
                transform=ax.get_xaxis_transform(), clip_on=False)
        for r, fam in uncovered:
            ax.annotate(fam, (r, 1.0), xycoords=ax.get_xaxis_transform(), xytext=(0, -9),
                        textcoords="offset points", ha="center", va="top",
                        color=NOT_COVERED_COLOR)
        handles.append(not_covered_handle())
        labels.append("not covered by t_max")
    legend_outside(ax, handles=handles, labels=labels)
    if title:
        ax.set_title(title)
    return ax


def plot_bench_vs_field(bench_times_s: np.ndarray, field_times_s: np.ndarray, *, ax,
                        label: str = ""):
    """Bench engagement times against the chapter-3 prediction for the same offsets."""
    b = np.asarray(bench_times_s, float)
    f = np.asarray(field_times_s, float)
    ok = np.isfinite(b) & np.isfinite(f)
    ax.plot(f[ok], b[ok], ".", ms=2, alpha=0.5, label=label)
    top = float(np.nanmax(np.concatenate([b[ok], f[ok]]))) if ok.any() else 1.0
    ax.plot([0, top], [0, top], "k:", lw=0.8)
    ax.set_xlabel("chapter-3 first-hit time (s)")
    ax.set_ylabel("bench search time (s)")
    return ax
