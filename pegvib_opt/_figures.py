"""Figure output helpers (private): the house style, print sizes and PNG + PDF saving.

The style is the matplotlib style file ``styles/pegvib.mplstyle`` shipped with the
package: 3.5 in (one column) or 7 in (two columns) wide, fonts of at least 8 pt at
that size, TrueType (Type 42) fonts in PDF, constrained layout. Helpers here give
one colour-map family with a "not covered" colour that cannot be mistaken for
data, plain-number log ticks and legends placed outside the data.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402

STYLE_FILE = Path(__file__).resolve().parent / "styles" / "pegvib.mplstyle"
ONE_COLUMN_IN = 3.5
TWO_COLUMN_IN = 7.0
CMAP = "viridis"
NOT_COVERED_COLOR = "#d62728"
"""Red: outside viridis (purple-blue-green-yellow), so "not covered" never reads as data."""
NOT_COVERED_LABEL = "not covered"
STYLE = str(STYLE_FILE)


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
    with plt.style.context(STYLE):
        fig, ax = plt.subplots(nrows, ncols, figsize=size, **kw)
    return fig, ax


def colormap(name: str = CMAP):
    """The house colour map with non-finite cells (``inf``/``nan`` = not covered) drawn
    in :data:`NOT_COVERED_COLOR`."""
    cmap = matplotlib.colormaps[name].copy()
    cmap.set_bad(NOT_COVERED_COLOR)
    return cmap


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


def save_figure(fig, out_dir: str | Path, stem: str) -> list[Path]:
    """Save ``fig`` as ``<stem>.png`` and ``<stem>.pdf`` in ``out_dir``; close it."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    with plt.style.context(STYLE):
        for ext in ("png", "pdf"):
            p = out / f"{stem}.{ext}"
            fig.savefig(p)
            paths.append(p)
    plt.close(fig)
    return paths
