"""Figure output helpers (private): the house style, print sizes and PNG + PDF saving.

The style is the matplotlib style file ``styles/pegvib.mplstyle`` shipped with the
package: 3.5 in (one column) or 7 in (two columns) wide, fonts of at least 8 pt at
that size, TrueType (Type 42) fonts in PDF, constrained layout. Helpers here give
one colour-map family with a "not covered" colour that cannot be mistaken for
data, plain-number log ticks and legends placed outside the data.

Files are written atomically (temporary file in the same folder, then
:func:`os.replace`) and PDFs carry no creation date, so equal figures give equal
bytes. A figure saved with a ``data_key`` (anything hashable by joblib: the arrays
and labels it is drawn from) is skipped when its files and the key recorded beside
them (``.figures/<stem>.json``) are unchanged — a warm rerun does not redraw it.
Figures are bare :class:`matplotlib.figure.Figure` objects: pyplot is never imported.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
from typing import Any

import matplotlib

STYLE_FILE = Path(__file__).resolve().parent / "styles" / "pegvib.mplstyle"
ONE_COLUMN_IN = 3.5
TWO_COLUMN_IN = 7.0
CMAP = "viridis"
NOT_COVERED_COLOR = "#d62728"
"""Red: outside viridis (purple-blue-green-yellow), so "not covered" never reads as data."""
NOT_COVERED_LABEL = "not covered"
STYLE = str(STYLE_FILE)

OKABE_ITO = {"blue": "#0072B2", "vermilion": "#D55E00", "green": "#009E73",
             "orange": "#E69F00", "sky_blue": "#56B4E9", "reddish_purple": "#CC79A7",
             "yellow": "#F0E442", "black": "#000000"}
"""Okabe & Ito's colour-blind-safe palette (Okabe and Ito, *Color Universal Design*, 2008)."""
PALETTE = tuple(OKABE_ITO.values())
"""Colours of categorical series, in order (also the style file's ``axes.prop_cycle``):
any two stay at least 10 CIEDE2000 units apart for normal, deuteranopic, protanopic and
tritanopic vision (Machado et al. 2009 simulation; ``tests/test_figure_palette.py``)."""
LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)), (0, (1, 1)),
              (0, (5, 2, 1, 2)))
"""Line styles paired with :data:`PALETTE` (the style file cycles both together), so
series differ in more than colour."""
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
"""Markers paired with :data:`PALETTE` for series drawn with markers."""


def series_style(i: int, *, marker: bool = True) -> dict[str, Any]:
    """Colour, line style and (``marker=True``) marker of the ``i``-th categorical
    series: ``ax.plot(x, y, **series_style(i))``. Series are told apart by all three."""
    n = len(PALETTE)
    st: dict[str, Any] = {"color": PALETTE[i % n], "ls": LINESTYLES[i % n]}
    if marker:
        st["marker"] = MARKERS[i % n]
    return st


def clipped_texts(fig) -> list:
    """The visible, non-empty texts of ``fig`` that are cut when it is drawn: partly
    outside the figure, or partly outside the box they are clipped to (their axes).
    Draws the figure on an Agg canvas to lay it out."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.text import Text

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    fig_box = fig.bbox
    hidden = set()  # labels of ticks outside the view interval are not drawn
    for a in fig.axes:
        for axis in (a.xaxis, a.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            tol = 1e-9 * max(1.0, abs(hi - lo))
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo - tol <= tick.get_loc() <= hi + tol:
                    hidden.update((id(tick.label1), id(tick.label2)))
    cut = []
    for t in fig.findobj(Text):
        if (not t.get_visible() or not t.get_text().strip() or t.figure is None
                or id(t) in hidden):
            continue
        bb = t.get_window_extent(renderer)
        if bb.width == 0 or bb.height == 0:
            continue
        boxes = [fig_box]
        if t.get_clip_on() and t.get_clip_box() is not None:
            boxes.append(t.get_clip_box())
        tol = 0.5  # pixels
        if any(bb.x0 < b.x0 - tol or bb.y0 < b.y0 - tol or bb.x1 > b.x1 + tol
               or bb.y1 > b.y1 + tol for b in boxes):
            cut.append(t)
    return cut


def house_style():
    """The house style as a context manager and decorator (``with house_style():`` or
    ``@house_style()``): text made after :func:`new_figure` (titles, colour bars,
    legends) takes its sizes only while the style is active."""
    import matplotlib.style

    return matplotlib.style.context(STYLE)


def _width(width: str | float) -> float:
    if width == "one":
        return ONE_COLUMN_IN
    if width == "two":
        return TWO_COLUMN_IN
    return float(width)


def new_figure(nrows: int = 1, ncols: int = 1, *, width: str | float = "one",
               aspect: float = 0.75, size: tuple[float, float] | None = None, **kw):
    """A figure and axes in the house style: ``width`` is ``"one"`` (3.5 in),
    ``"two"`` (7 in) or inches; height = width × ``aspect`` × rows / columns.
    ``size`` (inches) overrides both."""
    if size is None:
        w = _width(width)
        size = (w, w * aspect * nrows / ncols)
    import matplotlib.style
    from matplotlib.figure import Figure

    with matplotlib.style.context(STYLE):
        fig = Figure(figsize=size)
        ax = fig.subplots(nrows, ncols, **kw)
    return fig, ax


def _close(fig) -> None:
    import sys

    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close(fig)


def colormap(name: str = CMAP):
    """The house colour map with non-finite cells (``inf``/``nan`` = not covered) drawn
    in :data:`NOT_COVERED_COLOR`."""
    return matplotlib.colormaps[name].with_extremes(bad=NOT_COVERED_COLOR)


def not_covered_handle():
    """A legend patch for the "not covered" colour."""
    from matplotlib.patches import Patch

    return Patch(facecolor=NOT_COVERED_COLOR, edgecolor="none", label=NOT_COVERED_LABEL)


def plain_log_ticks(axis) -> None:
    """Label a log axis (an ``Axis``, e.g. ``ax.yaxis`` or ``cbar.ax.yaxis``) with plain
    numbers (0.5, 2, 20) instead of 5×10⁻¹, 2×10¹."""
    from matplotlib.ticker import FuncFormatter, LogLocator

    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))


def legend_outside(ax, *, where: str = "right", **kw):
    """A legend outside the data: right of the axes (``where="right"``) or below them
    (``"below"``); constrained layout makes room for it."""
    if where == "right":
        return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **kw)
    if where == "below":
        return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), borderaxespad=0.0,
                         ncols=kw.pop("ncols", 3), **kw)
    raise ValueError(f"where must be 'right' or 'below' (got {where!r})")


_EXTS = ("png", "pdf")
# zlib level 3 instead of PIL's 6: the same pixels, ~6 % larger files, ~20 % less CPU per PNG
_SAVE_KW = {"png": {"pil_kwargs": {"compress_level": 3}},
            "pdf": {"metadata": {"CreationDate": None}}}


def _paths(out: str | Path, stem: str) -> list[Path]:
    """``<stem>.png`` and ``<stem>.pdf`` in ``out``, named through the one path layer."""
    from .runs import _io

    return [_io.output_path(out, stem, f".{ext}") for ext in _EXTS]


def _key_path(out: Path, stem: str) -> Path:
    from .runs import _io

    return _io.output_path(Path(out) / ".figures", stem, ".json")


def _figure_key(stem: str, data_key: Any) -> str:
    from .runs.identity import key

    return key("figure", stem, data_key, STYLE, matplotlib.__version__)


def figure_is_current(out_dir: str | Path, stem: str, data_key: Any) -> bool:
    """Whether ``<stem>.png``/``.pdf`` in ``out_dir`` were drawn from ``data_key`` by the
    current code and are unchanged since; if so they are recorded as outputs of this run."""
    from .runs import _io

    out = Path(out_dir)
    kp = _key_path(out, stem)
    try:
        rec = json.loads(kp.read_text())
    except (OSError, ValueError):
        return False
    if rec.get("key") != _figure_key(stem, data_key):
        return False
    sha, fps = rec.get("sha256", {}), rec.get("stat", {})
    paths = _paths(out, stem)
    for ext, p in zip(_EXTS, paths, strict=True):
        if not _io.unchanged(p, sha.get(ext), fps.get(ext)):
            return False
    for p in paths:
        _io.record(p)
    return True


def draw_figure(out_dir: str | Path, stem: str, data_key: Any, draw) -> list[Path]:
    """``save_figure(draw(), out_dir, stem, data_key=data_key)`` in the house style, with
    ``draw`` (no arguments, returns the figure) not even called when the files are
    current: a warm rerun neither draws nor saves the figure."""
    out = Path(out_dir)
    if figure_is_current(out, stem, data_key):
        return _paths(out, stem)
    with house_style():
        return _write_figure(draw(), out, stem, data_key)


_LAYOUT_TABLES = ("GSUB", "GPOS", "GDEF", "MATH", "BASE", "JSTF")


@contextlib.contextmanager
def _lean_font_subsets():
    """While saving: font subsets embedded in PDFs leave out the OpenType layout tables.

    Matplotlib places every glyph itself (kerning from the font's ``kern`` table, read
    through FreeType), so a PDF viewer never uses GSUB/GPOS, and subsetting those tables
    is most of the cost of embedding DejaVu Sans (about 0.1 s per font and file). The
    fonts stay TrueType (Type 42) with the same glyph outlines and metrics; this only
    adds the tables to the subsetter's ``drop_tables`` (matplotlib keeps it otherwise
    untouched) and is a no-op if matplotlib stops using :func:`fontTools.subset.load_font`.
    """
    from fontTools import subset

    original = subset.load_font

    def load_font(font_file, options, *args, **kwargs):
        options.drop_tables += [t for t in _LAYOUT_TABLES if t not in options.drop_tables]
        return original(font_file, options, *args, **kwargs)

    subset.load_font = load_font
    try:
        yield
    finally:
        subset.load_font = original


def _freeze_layout(fig) -> None:
    """Keep the axes where the layout engine put them for the first file: the next
    file is drawn without running constrained layout again (positions are in figure
    fractions, text sizes in points, so the layout does not depend on the dpi)."""
    if fig.get_layout_engine() is not None:
        fig.set_layout_engine("none")


def save_figure(fig, out_dir: str | Path, stem: str, *, data_key: Any = None) -> list[Path]:
    """Save ``fig`` as ``<stem>.png`` and ``<stem>.pdf`` in ``out_dir``; close it.

    With ``data_key`` (the data the figure is drawn from), files already drawn from the
    same data by the same code are kept as they are instead of being redrawn.
    """
    if data_key is not None and figure_is_current(out_dir, stem, data_key):
        _close(fig)
        return _paths(out_dir, stem)
    return _write_figure(fig, out_dir, stem, data_key)


def _write_figure(fig, out_dir: str | Path, stem: str, data_key: Any) -> list[Path]:
    """Write both files of ``fig`` (and, with ``data_key``, the key they were drawn
    from), then close it; no check of the files already there."""
    from .runs import _io

    out = Path(out_dir)
    paths = _paths(out, stem)
    out.mkdir(parents=True, exist_ok=True)
    import matplotlib.style

    with matplotlib.style.context(STYLE), _lean_font_subsets():
        # PEGVIB_OPT_CHECK_FIGURES (tests/conftest.py sets it): no text may be cut; "list"
        # prints each cut figure to stderr instead of raising (to survey a whole study)
        if os.environ.get("PEGVIB_OPT_CHECK_FIGURES"):
            cut = clipped_texts(fig)
            if cut and os.environ["PEGVIB_OPT_CHECK_FIGURES"] == "list":
                import sys

                print(f"CUT {stem}: " + " | ".join(repr(t.get_text()) for t in cut), file=sys.stderr)
            elif cut:
                _close(fig)
                raise AssertionError(f"{stem}: text cut at the figure's or axes' edge: "
                                     + "; ".join(repr(t.get_text()[:60]) for t in cut))
        for i, (ext, p) in enumerate(zip(_EXTS, paths, strict=True)):
            if i:  # the layout of the first file holds for the next (it is in inches)
                _freeze_layout(fig)
            _io.atomic_write(p, lambda tmp, ext=ext: fig.savefig(tmp, format=ext,
                                                                 **_SAVE_KW[ext]))
    _close(fig)
    if data_key is not None:
        rec = {"key": _figure_key(stem, data_key),
               "sha256": {ext: _io.sha256(p) for ext, p in zip(_EXTS, paths, strict=True)},
               "stat": {ext: _io.fingerprint(p) for ext, p in zip(_EXTS, paths, strict=True)}}
        kp = _key_path(out, stem)
        kp.parent.mkdir(exist_ok=True)
        _io.atomic_write(kp, lambda tmp: tmp.write_text(json.dumps(rec)))
        _io.unrecord(kp)
    return paths
