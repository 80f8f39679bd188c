"""The engines part of ``make study-engagement`` (issue 19.4, private): the bench on
both engines (:func:`pegvib_opt.engagement.engines.engine_comparison`) written as
``engines.csv``/``.md`` and ``engines.png``/``.pdf``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .._figures import new_figure, save_figure
from .._tables import write_csv

__all__ = ["run_engines", "plot_engines"]


def plot_engines(table: pd.DataFrame, *, ax=None, title: str = ""):
    """Relative difference MuJoCo vs ours per (scenario, quantity), a horizontal bar
    each, the ±10 % band shaded. Returns ``ax``."""
    if ax is None:
        _, ax = new_figure(width="two", aspect=0.6)
    t = table[np.isfinite(table["rel_diff"])]
    y = np.arange(len(t))
    ax.axvspan(-10, 10, color="0.9", zorder=0)
    ax.barh(y, 100 * t["rel_diff"].to_numpy(float), color="C0")
    ax.set_yticks(y, [f"{s}: {q}" for s, q in zip(t["scenario"], t["quantity"], strict=True)],
                  fontsize=6)
    ax.invert_yaxis()
    ax.axvline(0, color="k", lw=0.6)
    ax.set_xlabel("(MuJoCo − ours) / |ours| (%)")
    if title:
        ax.set_title(title, fontsize=8)
    return ax


def run_engines(s, strategy, out: Path) -> pd.DataFrame | None:
    """Run the comparison when ``[engines] run`` and write its table and figure."""
    from ..engagement.engines import engine_comparison

    if not s.engines.run:
        return None
    u = s.uncertainty
    table = engine_comparison(
        s.bench_params, s.path, strategy, uncertainty_half_m=(u.ux2_m, u.uy2_m), seed=s.seed,
        n_trials=s.engines.n_trials, t_max_s=s.t_max_s,
        approach_offsets_mm=s.engines.approach_offsets_mm,
        sweep_amplitudes_mm=s.engines.sweep_amplitudes_mm, sweep_duration_s=s.engines.sweep_duration_s,
        sweep_depth_mm=s.contact_depth_mm, n_points=s.engines.n_points,
        n_jobs=s.n_jobs)
    write_csv(table, out, "engines", markdown=True)
    fig, ax = new_figure(width="two", aspect=0.9)
    plot_engines(table, ax=ax, title="The bench on MuJoCo against the quasi-static bench\n"
                 f"(same scenarios and seeds; {s.engines.n_trials} Monte Carlo trials)")
    save_figure(fig, out, "engines")
    return table
