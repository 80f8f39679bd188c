"""Plots for the engagement study (analogues of Figs 4.6–4.18 and App. A).

Every function draws on ``ax`` (a new figure's axes when omitted) and returns it.
Inputs are plain arrays / DataFrames produced by the workflow; no computation here.
"""

from __future__ import annotations

import numpy as np

from .._figures import new_figure
from .protocol import Event

__all__ = [
    "plot_forces",
    "plot_moments",
    "plot_contact_force",
    "plot_points",
    "plot_outcomes",
    "plot_search_times",
    "plot_offsets",
]


def _ax(ax):
    if ax is None:
        _, ax = new_figure()
    return ax


_EVENT_COLORS = {Event.START_TABLE: "tab:green", Event.STOP_TABLE: "tab:red",
                 Event.OUTCOME: "k"}


def _mark_events(ax, events):
    """Dotted lines at the events of a trial's ``event_log`` (:class:`TrialEvent`)."""
    for ev in events or ():
        for kind in ev.events:
            if kind in _EVENT_COLORS:
                ax.axvline(ev.t_s, color=_EVENT_COLORS[kind], lw=0.6, ls=":")


def _plot_channels(samples, cols, names, ylabel, events, title, ax):
    ax = _ax(ax)
    for col, name in zip(cols, names, strict=True):
        ax.plot(samples[:, 0], samples[:, col], lw=0.9, label=name, marker=".", ms=2)
    _mark_events(ax, events)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="upper right")
    return ax


def plot_forces(samples: np.ndarray, *, events=(), title: str = "", ax=None):
    """Sensor forces fx, fy, fz (N) against time; ``events`` a trial's ``event_log``;
    dotted lines: table start (green), stop command (red), insertion (black)."""
    return _plot_channels(samples, (1, 2, 3), ("fx", "fy", "fz"), "force (N)", events, title, ax)


def plot_moments(samples: np.ndarray, *, events=(), title: str = "", ax=None):
    """Sensor moments mx, my, mz (N·m) against time."""
    return _plot_channels(samples, (4, 5, 6), ("mx", "my", "mz"), "moment (N·m)", events, title,
                          ax)


def plot_contact_force(samples: np.ndarray, *, title: str = "", ax=None):
    """fx, fy, fz of the open-loop contact-force experiment (Figs 4.13–4.18)."""
    ax = _ax(ax)
    for col, name in zip((1, 2, 3), ("fx", "fy", "fz"), strict=True):
        ax.plot(samples[:, 0], samples[:, col], lw=0.8, label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force (N)")
    ax.set_title(title)
    ax.legend(loc="upper right", ncol=3)
    return ax


def plot_points(points_mm: np.ndarray, *, path_xy_mm: np.ndarray | None = None,
                uncertainty_half_mm: float, capture_radius_mm: float, ax=None):
    """The initial contact points (Fig 4.6 analogue) in the uncertainty square, with
    the sweep path of the hole centre relative to its start and the capture circle."""
    ax = _ax(ax)
    h = uncertainty_half_mm
    ax.plot([-h, h, h, -h, -h], [-h, -h, h, h, -h], "k-", lw=1, label="uncertainty U")
    if path_xy_mm is not None:
        ax.plot(path_xy_mm[:, 0], path_xy_mm[:, 1], color="0.7", lw=0.5, label="sweep path")
    th = np.linspace(0, 2 * np.pi, 100)
    ax.plot(capture_radius_mm * np.cos(th), capture_radius_mm * np.sin(th), "b--", lw=0.8,
            label="capture circle (T1)")
    ax.plot(points_mm[:, 0], points_mm[:, 1], "ro")
    for i, (x, y) in enumerate(points_mm, 1):
        ax.annotate(str(i), (x, y), textcoords="offset points", xytext=(4, 4))
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="lower right", fontsize=7)
    return ax


def plot_outcomes(df, *, ax=None):
    """Stacked bars of trial outcomes per strategy variant (columns: variant and one
    column per outcome holding fractions)."""
    ax = _ax(ax)
    outcomes = [c for c in ("engaged", "false_insert", "shutdown", "timeout") if c in df]
    bottom = np.zeros(len(df))
    colors = {"engaged": "tab:green", "false_insert": "tab:orange", "shutdown": "tab:red",
              "timeout": "tab:gray"}
    for o in outcomes:
        vals = df[o].to_numpy(float)
        ax.bar(df["variant"], vals, bottom=bottom, label=o, color=colors[o])
        bottom += vals
    ax.set_ylabel("fraction of trials")
    ax.set_ylim(0, 1)
    ax.legend(loc="lower right", fontsize=7)
    return ax


def plot_search_times(times_s: np.ndarray, *, predicted_s: float | None = None,
                      paper_s: float | None = None, ax=None):
    """Histogram of search times of successful trials with the predicted sweep times."""
    ax = _ax(ax)
    t = np.asarray(times_s, float)
    t = t[np.isfinite(t)]
    ax.hist(t, bins=60, color="tab:blue", alpha=0.8)
    if predicted_s is not None and np.isfinite(predicted_s):
        ax.axvline(predicted_s, color="k", ls="--", label=f"predicted (ours) {predicted_s:.2f} s")
    if paper_s is not None:
        ax.axvline(paper_s, color="tab:red", ls=":", label=f"paper {paper_s:.2f} s")
    ax.set_xlabel("search time (s)")
    ax.set_ylabel("trials")
    ax.legend(loc="upper right")
    return ax


def plot_offsets(trials, *, ax=None):
    """Initial offsets of Monte Carlo trials (columns offset_x_mm, offset_y_mm,
    outcome), coloured by outcome."""
    ax = _ax(ax)
    for o, c in (("engaged", "tab:green"), ("false_insert", "tab:orange"),
                 ("shutdown", "tab:red"), ("timeout", "k")):
        sel = trials[trials["outcome"] == o]
        ax.plot(sel["offset_x_mm"], sel["offset_y_mm"], ".", color=c, ms=3, label=o)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="upper right", fontsize=7)
    return ax
