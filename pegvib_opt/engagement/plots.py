"""Plots for the engagement study (Figs 4.6–4.18 and App. A of the paper, on our bench).

Every function draws on ``ax`` (a new house-style figure's axes when omitted) and
returns it; :func:`plot_contact_force_grid` draws on an array of axes and returns
it. Inputs are plain arrays / DataFrames produced by the workflow; no computation
here. Legends sit outside the data (:func:`~pegvib_opt._figures.legend_outside`);
event lines are grey/black/purple with their own legend entries, never in the
colours of the force or moment channels. Each function draws inside the house
style (``styles/pegvib.mplstyle``), so titles, legends and lines added here get its
fonts and sizes even when the caller has not activated it; pass titles as
``title=`` rather than setting them afterwards.
"""

from __future__ import annotations

import functools

import matplotlib.style
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from .._figures import OKABE_ITO, STYLE, legend_outside, new_figure
from .protocol import Event

__all__ = [
    "CHANNEL_COLORS",
    "EVENT_STYLES",
    "OUTCOME_COLORS",
    "OUTCOME_LABELS",
    "VARIANT_LABELS",
    "plot_forces",
    "plot_moments",
    "plot_convergence",
    "plot_contact_force",
    "plot_contact_force_grid",
    "plot_points",
    "plot_outcomes",
    "plot_search_times",
    "plot_offsets",
]

#: x, y, z channel colours (forces and moments alike).
CHANNEL_COLORS = (OKABE_ITO["blue"], OKABE_ITO["vermilion"], OKABE_ITO["green"])

#: Line style and legend label of each event drawn on a trial's time history.
EVENT_STYLES = {
    Event.START_TABLE: {"color": "0.45", "ls": "--", "label": "table start/resume (Step 5)"},
    Event.STOP_TABLE: {"color": OKABE_ITO["reddish_purple"], "ls": ":", "label": "table stop command (Step 7)"},
    Event.OUTCOME: {"color": "k", "ls": "-.", "label": "insertion (Step 10)"},
}

OUTCOME_LABELS = {"engaged": "engaged", "false_insert": "false insertion",
                  "shutdown": "shutdown", "timeout": "timeout"}
OUTCOME_COLORS = {"engaged": OKABE_ITO["green"], "false_insert": OKABE_ITO["orange"],
                  "shutdown": OKABE_ITO["vermilion"], "timeout": "0.6"}
"""Okabe-Ito colours of the outcomes (colour-blind safe; timeout grey)."""

#: Words for the ablation variants (keys of ``experiments.ablation_variants``).
VARIANT_LABELS = {
    "full": "full strategy",
    "no_move_up": "no move-up (Step 4)",
    "no_h2_check": "no h2 check (Steps 8-9)",
    "neither": "neither",
    "full_mount_c33": "full, mount c33 in Eq 4.3",
}


def _styled(fn):
    """Run a plot function inside the house style (rcParams are read when an artist
    is made, not when the figure is saved)."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with matplotlib.style.context(STYLE):
            return fn(*args, **kwargs)
    return wrapper


def _legend_below(ax, ncols: int = 2):
    """The axes' legend below everything else in its figure (a figure legend placed
    by constrained layout, so it never meets the x label); for figures of one axes."""
    handles, labels = ax.get_legend_handles_labels()
    return ax.figure.legend(handles, labels, loc="outside lower center", ncols=ncols)


def _ax(ax, **kw):
    if ax is None:
        _, ax = new_figure(**kw)
    return ax


def _mark_events(ax, events) -> list:
    """Lines at the events of a trial's ``event_log`` (:class:`TrialEvent`); returns
    one legend handle per kind of event drawn."""
    seen = {}
    for ev in events or ():
        for kind in ev.events:
            st = EVENT_STYLES.get(kind)
            if st is not None:
                ax.axvline(ev.t_s, color=st["color"], ls=st["ls"], lw=0.7)
                seen.setdefault(kind, Line2D([], [], color=st["color"], ls=st["ls"], lw=0.7,
                                             label=st["label"]))
    return [seen[k] for k in EVENT_STYLES if k in seen]


def _plot_channels(samples, cols, names, ylabel, events, title, ax, legend):
    ax = _ax(ax, width="two", aspect=0.38)
    for col, name, c in zip(cols, names, CHANNEL_COLORS, strict=True):
        ax.plot(samples[:, 0], samples[:, col], lw=0.9, color=c, label=name, marker=".", ms=2)
    ev_handles = _mark_events(ax, events)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if legend:
        handles, _ = ax.get_legend_handles_labels()
        legend_outside(ax, where="right", handles=handles + ev_handles)
    return ax


@_styled
def plot_forces(samples: np.ndarray, *, events=(), title: str = "", ax=None,
                legend: bool = True):
    """Sensor forces fx, fy, fz (N) against time; ``events`` a trial's ``event_log``,
    drawn as labelled lines (table start, stop command, insertion)."""
    return _plot_channels(samples, (1, 2, 3), ("fx", "fy", "fz"), "force (N)", events, title,
                          ax, legend)


@_styled
def plot_moments(samples: np.ndarray, *, events=(), title: str = "", ax=None,
                 legend: bool = True):
    """Sensor moments mx, my, mz (N·m) against time, events as in :func:`plot_forces`."""
    return _plot_channels(samples, (4, 5, 6), ("mx", "my", "mz"), "moment (N·m)", events,
                          title, ax, legend)


@_styled
def plot_contact_force(samples: np.ndarray, *, title: str = "", ax=None, legend: bool = True):
    """fx, fy, fz of the open-loop contact-force experiment (Figs 4.13–4.18)."""
    ax = _ax(ax)
    for col, name, c in zip((1, 2, 3), ("fx", "fy", "fz"), CHANNEL_COLORS, strict=True):
        ax.plot(samples[:, 0], samples[:, col], lw=0.8, color=c, label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force (N)")
    ax.set_title(title)
    if legend:
        legend_outside(ax, where="right")
    return ax


@_styled
def plot_contact_force_grid(records: dict, amplitudes_mm, omegas_rad_s, *, title: str = "",
                            axes=None):
    """The contact-force records ``records[(i, j)]`` (amplitude i, ω j) on a grid of
    axes (rows: amplitude, columns: ω) with one legend for the figure, below the
    panels. Returns the axes array."""
    amps, oms = list(amplitudes_mm), list(omegas_rad_s)
    if axes is None:
        _, axes = new_figure(len(amps), len(oms), width="two", aspect=0.7, squeeze=False,
                             sharex=True, sharey=True)
    for (i, j), rec in records.items():
        ax = plot_contact_force(rec.samples, ax=axes[i][j], legend=False,
                                title=f"A = B = {amps[i]:g} mm, ω = {oms[j]:g} rad/s")
        if i < len(amps) - 1:
            ax.set_xlabel("")
        if j > 0:
            ax.set_ylabel("")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig = axes[0][0].figure
    fig.legend(handles, labels, loc="outside lower center", ncols=3)
    if title:
        fig.suptitle(title)
    return axes


@_styled
def plot_points(points_mm: np.ndarray, *, path_xy_mm: np.ndarray | None = None,
                uncertainty_half_mm: float, capture_radius_mm: float, title: str = "",
                ax=None):
    """The initial contact points (the lost Fig 4.6) in the uncertainty square, with
    the sweep path of the hole centre relative to its start and the capture circle."""
    ax = _ax(ax, aspect=1.2)
    h = uncertainty_half_mm
    ax.plot([-h, h, h, -h, -h], [-h, -h, h, h, -h], "k-", lw=1, label="uncertainty square U")
    if path_xy_mm is not None:
        ax.plot(path_xy_mm[:, 0], path_xy_mm[:, 1], color="0.7", lw=0.4, label="sweep path")
    th = np.linspace(0, 2 * np.pi, 100)
    ax.plot(capture_radius_mm * np.cos(th), capture_radius_mm * np.sin(th), color=OKABE_ITO["blue"],
            ls="--", lw=0.8, label="capture circle w + cR (T1)")
    ax.plot(points_mm[:, 0], points_mm[:, 1], "o", color=OKABE_ITO["vermilion"], ms=4, label="start points")
    for i, (x, y) in enumerate(points_mm, 1):
        ax.annotate(str(i), (x, y), textcoords="offset points", xytext=(3, 3))
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title)
    _legend_below(ax)
    return ax


@_styled
def plot_outcomes(df, *, title: str = "", ax=None):
    """Horizontal stacked bars of trial outcomes per strategy variant (columns:
    ``variant``, one column per outcome holding fractions, and — when present —
    ``success_ci95_lo``/``success_ci95_hi``, drawn as the 95 % Wilson interval of
    the success rate at the end of the "engaged" bar). Variants are labelled in
    words (:data:`VARIANT_LABELS`), the first at the top."""
    ax = _ax(ax, width="two", aspect=0.36)
    outcomes = [c for c in OUTCOME_LABELS if c in df]
    y = np.arange(len(df))[::-1]
    left = np.zeros(len(df))
    for o in outcomes:
        vals = df[o].to_numpy(float)
        ax.barh(y, vals, left=left, height=0.7, label=OUTCOME_LABELS[o],
                color=OUTCOME_COLORS[o])
        left += vals
    if {"success_ci95_lo", "success_ci95_hi"} <= set(df) and "engaged" in df:
        x = df["engaged"].to_numpy(float)
        err = np.vstack([x - df["success_ci95_lo"].to_numpy(float),
                         df["success_ci95_hi"].to_numpy(float) - x])
        ax.errorbar(x, y, xerr=err, fmt="none", ecolor="k", elinewidth=0.9, capsize=2.5,
                    label="95 % Wilson interval of success")
    ax.set_yticks(y, [VARIANT_LABELS.get(v, str(v)) for v in df["variant"]])
    ax.set_xlabel("fraction of trials")
    ax.set_xlim(0, 1)
    ax.grid(axis="y", visible=False)
    ax.set_title(title)
    legend_outside(ax, where="right")
    return ax


@_styled
def plot_search_times(times_s: np.ndarray, *, predicted_s: float | None = None,
                      paper_s: float | None = None, title: str = "", ax=None):
    """Histogram of search times of successful trials with the predicted sweep times."""
    ax = _ax(ax)
    t = np.asarray(times_s, float)
    t = t[np.isfinite(t)]
    ax.hist(t, bins=min(60, max(10, len(t) // 10)), color=OKABE_ITO["blue"], alpha=0.8,
            label="successful trials")
    if predicted_s is not None and np.isfinite(predicted_s):
        ax.axvline(predicted_s, color="k", ls="--", label=f"our prediction {predicted_s:.2f} s")
    if paper_s is not None:
        ax.axvline(paper_s, color=OKABE_ITO["reddish_purple"], ls=":", label=f"paper's prediction {paper_s:.2f} s")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("search time (s)")
    ax.set_ylabel("trials")
    ax.set_title(title)
    _legend_below(ax)
    return ax


@_styled
def plot_offsets(trials, *, uncertainty_half_mm: float | None = None, title: str = "",
                 ax=None):
    """Initial offsets of Monte Carlo trials (columns offset_x_mm, offset_y_mm,
    outcome), coloured by outcome (legend: counts), inside the uncertainty square
    (black outline) when given."""
    ax = _ax(ax, aspect=1.25)
    if uncertainty_half_mm is not None:
        h = uncertainty_half_mm
        ax.plot([-h, h, h, -h, -h], [-h, -h, h, h, -h], "k-", lw=0.8)
    for o, label in OUTCOME_LABELS.items():
        sel = trials[trials["outcome"] == o]
        ax.plot(sel["offset_x_mm"], sel["offset_y_mm"], ".", color=OUTCOME_COLORS[o], ms=3,
                label=f"{label} ({len(sel)})")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title)
    _legend_below(ax)
    return ax


@_styled
def plot_convergence(conv, *, title: str = "", ax=None):
    """Success rate (95 % Wilson interval) against the physics step (ms, log axis);
    columns of :func:`~.experiments.convergence`."""
    ax = _ax(ax)
    x = conv["max_step_ms"].to_numpy(float)
    y = conv["success_rate"].to_numpy(float)
    err = np.vstack([y - conv["success_ci95_lo"].to_numpy(float),
                     conv["success_ci95_hi"].to_numpy(float) - y])
    ax.errorbar(x, y, yerr=err, fmt="o-", capsize=3, label="success (95 % Wilson)")
    ax.set_xscale("log")
    ax.set_xticks(x, [f"{v:g}" for v in x])
    ax.minorticks_off()
    ax.set_xlabel("physics step (ms)")
    ax.set_ylabel("fraction of trials engaged")
    ax.set_title(title)
    _legend_below(ax)  # outside the data: the error bars span the whole height
    return ax
