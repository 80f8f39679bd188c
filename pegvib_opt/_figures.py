"""Figure output helpers (private): a consistent style and PNG + PDF saving.

Files are written atomically (temporary file in the same folder, then
:func:`os.replace`) and PDFs carry no creation date, so equal figures give equal
bytes. A figure saved with a ``data_key`` (anything hashable by joblib: the arrays
and labels it is drawn from) is skipped when its files and the key recorded beside
them (``.figures/<stem>.json``) are unchanged — a warm rerun does not redraw it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

STYLE = {
    "figure.dpi": 100,
    "savefig.dpi": 200,
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "figure.constrained_layout.use": True,
}


def new_figure(nrows: int = 1, ncols: int = 1, *, size: tuple[float, float] = (5.0, 3.6), **kw):
    """A figure and axes with the project's style (a bare ``Figure``, not registered
    with pyplot, so pyplot and its GUI backends are never imported)."""
    from matplotlib.figure import Figure

    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=size)
        ax = fig.subplots(nrows, ncols, **kw)
    return fig, ax


def _close(fig) -> None:
    import sys

    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close(fig)


_EXTS = ("png", "pdf")
_SAVE_KW = {"png": {}, "pdf": {"metadata": {"CreationDate": None}}}


def _key_path(out: Path, stem: str) -> Path:
    return out / ".figures" / f"{stem}.json"


def _figure_key(stem: str, data_key: Any) -> str:
    from .identity import key

    return key("figure", stem, data_key, STYLE, matplotlib.__version__)


def figure_is_current(out_dir: str | Path, stem: str, data_key: Any) -> bool:
    """Whether ``<stem>.png``/``.pdf`` in ``out_dir`` were drawn from ``data_key`` by the
    current code and are unchanged since; if so they are recorded as outputs of this run."""
    from . import _io

    out = Path(out_dir)
    kp = _key_path(out, stem)
    try:
        rec = json.loads(kp.read_text())
    except (OSError, ValueError):
        return False
    if rec.get("key") != _figure_key(stem, data_key):
        return False
    for ext in _EXTS:
        p = out / f"{stem}.{ext}"
        if not p.is_file() or _io.sha256(p) != rec.get("sha256", {}).get(ext):
            return False
    for ext in _EXTS:
        _io.record(out / f"{stem}.{ext}")
    return True


def save_figure(fig, out_dir: str | Path, stem: str, *, data_key: Any = None) -> list[Path]:
    """Save ``fig`` as ``<stem>.png`` and ``<stem>.pdf`` in ``out_dir``; close it.

    With ``data_key`` (the data the figure is drawn from), files already drawn from the
    same data by the same code are kept as they are instead of being redrawn.
    """
    from . import _io

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}.{ext}" for ext in _EXTS]
    if data_key is not None and figure_is_current(out, stem, data_key):
        _close(fig)
        return paths
    with matplotlib.rc_context(STYLE):
        for ext, p in zip(_EXTS, paths, strict=True):
            _io.atomic_write(p, lambda tmp, ext=ext: fig.savefig(tmp, format=ext,
                                                                 **_SAVE_KW[ext]))
    _close(fig)
    if data_key is not None:
        rec = {"key": _figure_key(stem, data_key),
               "sha256": {ext: _io.sha256(p) for ext, p in zip(_EXTS, paths, strict=True)}}
        kp = _key_path(out, stem)
        kp.parent.mkdir(exist_ok=True)
        _io.atomic_write(kp, lambda tmp: tmp.write_text(json.dumps(rec)))
        _io.unrecord(kp)
    return paths
