"""Co-design figures: house sizes, paper's design marked and labelled, legends outside."""

import matplotlib

matplotlib.use("Agg")

import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from pegvib_opt.codesign.plots import plot_front_2d, plot_front_pairwise  # noqa: E402

COLS = ("p95_engagement_time_s", "worst_Pn_Ns", "worst_gamma_deg")
FRONT = pd.DataFrame({COLS[0]: [2.0, 4.0, 9.0], COLS[1]: [0.7, 0.6, 0.5],
                      COLS[2]: [60.0, 55.0, 50.0]})
KNEES = FRONT.iloc[[1]].assign(role="knee")
PAPER = (5.0, 0.65, 57.0)


@pytest.mark.parametrize("fn, width", [(plot_front_2d, 3.5), (plot_front_pairwise, 7.0)])
def test_front_figures(fn, width):
    fig = fn(FRONT, COLS, paper=PAPER, knees=KNEES, grid=FRONT)
    assert fig.get_size_inches()[0] == pytest.approx(width)
    fig.canvas.draw()
    data_axes = [a for a in fig.axes if a.axison and a.collections and a.get_label() != "<colorbar>"]
    assert data_axes
    for ax in data_axes:
        assert any(t.get_text() == "paper" for t in ax.texts)  # the star is labelled
        labels = ax.get_legend_handles_labels()[1]
        assert "paper's design" in labels
    legends = [leg for a in fig.axes if (leg := a.get_legend()) is not None] + fig.legends
    assert legends
    for leg in legends:
        box = leg.get_window_extent()
        assert not any(box.overlaps(a.get_window_extent()) for a in data_axes)
    texts = [t for a in fig.axes for t in (a.title, a.xaxis.label, a.yaxis.label)]
    assert min(t.get_fontsize() for t in texts if t.get_text()) >= 8
