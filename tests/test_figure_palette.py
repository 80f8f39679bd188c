"""Figures every reader can tell apart (issue 24): a colour-blind-safe palette, series that
differ in more than colour, and no text cut by the axes or the figure edge.

Colour-vision deficiency is simulated with Machado, Oliveira and Fernandes (2009), as
implemented in colour-science (``colour.matrix_cvd_Machado2009``, severity 1 = dichromacy
for protan and deutan), applied to linear sRGB; colours are then compared by CIEDE2000 in
CIE L*a*b* (D65). Ten CIEDE2000 units is a clearly visible difference; the matplotlib
default tab10 palette falls to about 1.3 (tab:orange against tab:green, protanopia) — the
defect the issue measured — which the last test checks, so the check can fail.
"""

import itertools
import warnings

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

colour = pytest.importorskip("colour")

from matplotlib.colors import to_rgb  # noqa: E402

from pegvib_opt import _figures  # noqa: E402
from pegvib_opt.engagement.plots import CHANNEL_COLORS, OUTCOME_COLORS  # noqa: E402
from pegvib_opt.strategies.plots import FAMILY_STYLES, family_style  # noqa: E402

MIN_DELTA_E = 10.0
VISIONS = ("normal", "Deuteranomaly", "Protanomaly", "Tritanomaly")


def _lab_of(hexes, vision):
    rgb = np.array([to_rgb(h) for h in hexes])
    lin = colour.cctf_decoding(rgb, function="sRGB")
    if vision != "normal":
        with warnings.catch_warnings():  # tritan matrices are an approximation (documented)
            warnings.simplefilter("ignore")
            m = colour.matrix_cvd_Machado2009(vision, 1.0)
        lin = np.clip(lin @ m.T, 0.0, 1.0)
    xyz = colour.RGB_to_XYZ(lin, colour.RGB_COLOURSPACES["sRGB"], apply_cctf_decoding=False)
    return colour.XYZ_to_Lab(xyz)


def min_delta_e(hexes):
    """Smallest CIEDE2000 difference between any two colours, over every vision type,
    with the vision and the pair."""
    worst = (np.inf, None, None)
    for vision in VISIONS:
        lab = _lab_of(hexes, vision)
        for i, j in itertools.combinations(range(len(hexes)), 2):
            d = float(colour.delta_E(lab[i], lab[j], method="CIE 2000"))
            if d < worst[0]:
                worst = (d, vision, (hexes[i], hexes[j]))
    return worst


@pytest.mark.parametrize("name, colours", [
    ("palette", list(_figures.PALETTE)),
    ("families", [st["color"] for st in FAMILY_STYLES.values()]
     + [family_style("a user family")["color"], _figures.NOT_COVERED_COLOR]),
    ("outcomes", list(OUTCOME_COLORS.values())),
    ("force channels", list(CHANNEL_COLORS)),
])
def test_categorical_colours_stay_apart_under_colour_blindness(name, colours):
    d, vision, pair = min_delta_e(colours)
    assert d >= MIN_DELTA_E, f"{name}: {pair} only {d:.1f} CIEDE2000 apart under {vision}"


def test_the_default_matplotlib_palette_fails_the_same_check():
    tab10 = [f"C{i}" for i in range(10)]
    with matplotlib.rc_context({"axes.prop_cycle": matplotlib.rcParamsDefault["axes.prop_cycle"]}):
        hexes = [matplotlib.colors.to_hex(c) for c in tab10]
    d, vision, _ = min_delta_e(hexes)
    assert d < 2.0 and vision != "normal"


def test_style_file_cycles_the_palette_with_line_styles():
    import matplotlib.style

    with matplotlib.style.context(_figures.STYLE):
        cyc = matplotlib.rcParams["axes.prop_cycle"].by_key()
    assert [matplotlib.colors.to_hex(c).upper() for c in cyc["color"]] == \
        [c.upper() for c in _figures.PALETTE]
    assert len(set(map(str, cyc["linestyle"]))) == len(_figures.PALETTE)
    styles = [_figures.series_style(i) for i in range(len(_figures.PALETTE))]
    for key in ("color", "ls", "marker"):
        assert len({str(s[key]) for s in styles}) == len(styles), key


def test_families_differ_in_line_style_and_marker_too():
    st = list(FAMILY_STYLES.values()) + [family_style("a user family")]
    for key in ("ls", "marker"):
        assert len({str(s[key]) for s in st}) == len(st), key
    assert "marker" not in family_style("spiral", marker=False)


def test_clipped_text_detector_finds_a_cut_label():
    fig, ax = _figures.new_figure()
    ax.plot([0, 1], [0, 1])
    ax.text(0.98, 0.5, "a long label past the edge", transform=ax.transAxes, clip_on=True)
    assert [t.get_text() for t in _figures.clipped_texts(fig)] == ["a long label past the edge"]
    fig2, ax2 = _figures.new_figure()
    ax2.plot([0, 1], [0, 1])
    ax2.set_title("inside")
    assert _figures.clipped_texts(fig2) == []


@pytest.mark.parametrize("seed", range(8))
def test_contour_maps_have_no_cut_labels(seed):
    """Random smooth fields, shaped like the chapter-2 maps (Figs 2.9-2.26): a contour
    label is never cut by the axes edge (the defect seen in fig2_09/fig2_10)."""
    from pegvib_opt.impact.plots import plot_map

    rng = np.random.default_rng(seed)
    x = np.linspace(rng.uniform(0, 1), rng.uniform(2, 5), int(rng.integers(5, 30)))
    y = np.linspace(rng.uniform(0, 1), rng.uniform(2, 5), int(rng.integers(5, 30)))
    a, b, c = rng.normal(size=3)
    z = a * np.add.outer(y, 0 * x) ** 2 + b * np.sin(np.add.outer(0 * y, x) * rng.uniform(0.5, 3)) \
        + c * np.outer(y, x)
    ax = plot_map(x, y, z, xlabel="chamfer angle α (°)", ylabel="restitution e",
                  zlabel="Pn (N·s)", title="Normal impulse Pn (Fig 2.9)\nheld fixed: μ = 0.2",
                  energy_gain=z > np.quantile(z, 0.9) if seed % 2 else None)
    cut = _figures.clipped_texts(ax.figure)
    assert cut == [], [t.get_text() for t in cut]
    labels = [t for t in ax.texts if t.get_text().strip()]
    assert labels, "no contour label left at all"
