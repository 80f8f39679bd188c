"""Engagement figures: legends outside the data, labelled event lines in colours of
their own, the ablation plot in words with its Wilson intervals, nothing clipped,
house print sizes."""

import matplotlib.colors as mcolors
import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection

from pegvib_opt.engagement import plots
from pegvib_opt.engagement.experiments import wilson_interval
from pegvib_opt.engagement.params import ContactForceRecord
from pegvib_opt.engagement.protocol import Event, TrialEvent


def _samples(n=200, dt=0.04):
    t = np.arange(n) * dt
    return np.column_stack([t, np.sin(t), np.cos(t), 50 + 40 * np.sin(2 * t),
                            0.1 * np.sin(t), 0.2 * np.cos(t), 0.05 * t])


EVENTS = (TrialEvent(0.16, (Event.START_TABLE,), "start"),
          TrialEvent(2.0, (Event.STOP_TABLE,), "stop"),
          TrialEvent(2.4, (Event.START_TABLE,), "resume"),
          TrialEvent(6.0, (Event.STOP_TABLE,), "stop"),
          TrialEvent(7.5, (Event.INSERT, Event.OUTCOME), "insert"))


def _ablation_df():
    rows = []
    for v, k in (("full", 190), ("no_move_up", 105), ("no_h2_check", 130), ("neither", 188),
                 ("full_mount_c33", 173)):
        lo, hi = wilson_interval(k, 300)
        rows.append({"variant": v, "success_ci95_lo": lo, "success_ci95_hi": hi,
                     "engaged": k / 300, "false_insert": 0.1, "shutdown": 0.05,
                     "timeout": 1 - k / 300 - 0.15})
    return pd.DataFrame(rows)


def _trials(n=300, seed=0):
    rng = np.random.default_rng(seed)
    out = rng.choice(["engaged", "timeout", "shutdown", "false_insert"], n, p=[.6, .3, .05, .05])
    return pd.DataFrame({"offset_x_mm": rng.uniform(-5.59, 5.59, n),
                         "offset_y_mm": rng.uniform(-5.59, 5.59, n), "outcome": out,
                         "search_time_s": rng.uniform(0, 7, n)})


def _figures():
    """(name, figure, data axes) of every plot of the module."""
    out = []
    ax = plots.plot_forces(_samples(), events=EVENTS, title="forces from point 3\nfixed")
    out.append(("forces", ax.figure, [ax]))
    ax = plots.plot_moments(_samples(), events=EVENTS, title="moments")
    out.append(("moments", ax.figure, [ax]))
    recs = {(i, j): ContactForceRecord(_samples(), np.zeros(200), 1.0, 1.0, 1.0, 1.0, False)
            for i in range(2) for j in range(3)}
    axes = plots.plot_contact_force_grid(recs, [4.0, 8.0], [4.0, 5.0, 6.0], title="grid")
    out.append(("contact_force", axes[0][0].figure, list(axes.ravel())))
    ax = plots.plot_outcomes(_ablation_df(), title="Outcome of 300 random starts per variant")
    out.append(("ablation", ax.figure, [ax]))
    pts = np.array([(-4, -4), (0, -4), (4, -4), (4, 0), (4, 4), (0, 4), (-4, 4), (-4, 0)], float)
    ax = plots.plot_points(pts, path_xy_mm=pts, uncertainty_half_mm=5.59, capture_radius_mm=2.25,
                           title="The 8 start points\nand the sweep path")
    out.append(("points", ax.figure, [ax]))
    tr = _trials()
    ax = plots.plot_search_times(tr["search_time_s"].to_numpy(), predicted_s=6.7, paper_s=4.71,
                                 title="Search time\nof successful trials")
    out.append(("search_time", ax.figure, [ax]))
    ax = plots.plot_offsets(tr, uncertainty_half_mm=5.59, title="Outcome\nby start offset")
    out.append(("offsets", ax.figure, [ax]))
    return out


@pytest.fixture(scope="module")
def figures():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    figs = _figures()
    for _, fig, _ in figs:
        FigureCanvasAgg(fig).draw()  # house figures are bare Figures (no pyplot)
    return figs


def _legends(fig, axes):
    return [lg for lg in [*fig.legends, *(a.get_legend() for a in axes)] if lg is not None]


def test_every_legend_is_outside_every_data_area(figures):
    for name, fig, axes in figures:
        r = fig.canvas.get_renderer()
        legends = _legends(fig, axes)
        assert legends, name
        for lg in legends:
            lb = lg.get_window_extent(r)
            for a in axes:
                assert not lb.overlaps(a.get_window_extent(r)), name


def test_nothing_is_clipped_and_sizes_are_one_or_two_columns(figures):
    for name, fig, axes in figures:
        r = fig.canvas.get_renderer()
        fb = fig.bbox
        texts = [a.title for a in axes] + [t for lg in _legends(fig, axes) for t in lg.get_texts()]
        texts += [a.xaxis.label for a in axes] + [a.yaxis.label for a in axes]
        if fig._suptitle is not None:
            texts.append(fig._suptitle)
        for t in texts:
            b = t.get_window_extent(r)
            if b.width == 0:
                continue
            assert fb.x0 - 1 <= b.x0 and b.x1 <= fb.x1 + 1, (name, t)
            assert fb.y0 - 1 <= b.y0 and b.y1 <= fb.y1 + 1, (name, t)
        assert fig.get_figwidth() in (3.5, 7.0), name
        assert min(t.get_fontsize() for t in fig.findobj(lambda o: hasattr(o, "get_fontsize"))
                   if t.get_visible() and getattr(t, "get_text", lambda: "x")()) >= 8, name


def test_event_lines_are_labelled_and_not_in_the_channel_colours(figures):
    channel = {mcolors.to_rgba(c) for c in plots.CHANNEL_COLORS}
    for name in ("forces", "moments"):
        fig, (ax,) = next((f, a) for n, f, a in figures if n == name)
        vlines = [ln for ln in ax.get_lines() if len(set(ln.get_xdata())) == 1]
        assert len(vlines) == len(EVENTS)  # 2 starts, 2 stops, 1 insertion outcome
        assert all(mcolors.to_rgba(ln.get_color()) not in channel for ln in vlines)
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        for kind in (Event.START_TABLE, Event.STOP_TABLE, Event.OUTCOME):
            assert plots.EVENT_STYLES[kind]["label"] in labels
        assert labels[:3] in (["fx", "fy", "fz"], ["mx", "my", "mz"])


def test_ablation_plot_names_variants_in_words_and_draws_the_wilson_intervals(figures):
    fig, (ax,) = next((f, a) for n, f, a in figures if n == "ablation")
    df = _ablation_df()
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert ticks == [plots.VARIANT_LABELS[v] for v in df["variant"]]
    assert not set(ticks) & set(df["variant"]) - {"neither"}  # no raw keys
    (bars,) = [c for c in ax.collections if isinstance(c, LineCollection)
               and len(c.get_segments()) == len(df)]
    # one horizontal segment per variant, from the Wilson lower to the upper bound,
    # the first variant at the top
    segs = sorted(bars.get_segments(), key=lambda s: -s[0][1])
    for seg, (_, r) in zip(segs, df.iterrows(), strict=True):
        assert seg[0][0] == pytest.approx(r["success_ci95_lo"])
        assert seg[1][0] == pytest.approx(r["success_ci95_hi"])
    assert "95 % Wilson interval of success" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert ax.get_xlim() == (0.0, 1.0)
