"""Chapter-2 figure text: titles say what is shown and what is held fixed (issue 13)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from pegvib_opt.impact.plots import plot_map, plot_workspace_map  # noqa: E402
from pegvib_opt.workflows.impact import DEFAULT_CONFIG, FIGURES, map_title  # noqa: E402

_NOMINAL_SYMBOL = {"alpha_deg": "α", "e": "e", "mu": "μ", "speed_m_s": "ḋ3",
                   "theta2_deg": "θ2", "phi_deg": "φ"}


@pytest.mark.parametrize("stem", sorted(FIGURES))
def test_map_titles_name_the_swept_and_the_fixed_inputs(stem):
    xv, yv = FIGURES[stem]
    num = int(stem[5:7])
    t = map_title("Normal impulse Pn", xv, yv, DEFAULT_CONFIG["nominal"], num)
    lines = t.split("\n")
    assert f"(Fig 2.{num})" in lines[0] and "analogue" not in t
    assert all(len(line) <= 50 for line in lines), lines
    fixed = " ".join(lines[1:]).replace("\u00a0", " ")
    assert fixed.startswith("held fixed: ")
    for var, sym in _NOMINAL_SYMBOL.items():
        # swept inputs are not "held fixed"; every other listed input is, with its value
        assert (f"{sym} = " in fixed) == (var not in (xv, yv)), (var, fixed)
    assert "_" not in t  # no config keys


def test_maps_are_one_column_with_house_fonts():
    x, y = np.linspace(0, 1, 5), np.linspace(0, 2, 4)
    ax = plot_map(x, y, np.add.outer(y, x), zlabel="z", title="t\nsecond line")
    fig = ax.figure
    assert fig.get_size_inches()[0] == pytest.approx(3.5)
    cbar_ax = [a for a in fig.axes if a is not ax][0]
    sizes = {t.get_fontsize() for t in (ax.title, ax.xaxis.label, cbar_ax.yaxis.label,
                                        *cbar_ax.get_yticklabels())}
    assert min(sizes) >= 8
    ax2 = plot_workspace_map(x, y, np.add.outer(y, x), optimum=(0.5, 1.0), r_out=1.0)
    fig2 = ax2.figure
    fig2.canvas.draw()
    leg = ax2.get_legend().get_window_extent()
    assert not leg.overlaps(ax2.get_window_extent())  # legend outside the data
    assert fig2.get_size_inches()[0] == pytest.approx(3.5)


def test_energy_gain_points_are_hatched_with_a_legend_entry_outside():
    from pegvib_opt.impact.plots import ENERGY_GAIN_LABEL
    x, y = np.linspace(0, 1, 6), np.linspace(0, 1, 5)
    z = np.add.outer(y, x)
    assert plot_map(x, y, z, energy_gain=np.zeros_like(z, bool)).get_legend() is None
    ax = plot_map(x, y, z, energy_gain=z > 1.5)
    ax.figure.canvas.draw()
    leg = ax.get_legend()
    assert [t.get_text() for t in leg.get_texts()] == [ENERGY_GAIN_LABEL]
    assert not leg.get_window_extent().overlaps(ax.get_window_extent())
    assert any(list(getattr(c, "hatches", None) or []) == ["////"] for c in ax.collections)
