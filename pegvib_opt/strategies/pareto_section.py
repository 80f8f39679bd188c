"""The Pareto section of ``make study-strategies`` (private to the workflow; was
``workflows/strategies._section_multi`` before issue 18): P95 against a second figure,
one two-objective Optuna study per family."""

from __future__ import annotations

import pandas as pd

from .._figures import legend_outside, new_figure, save_figure
from .._tables import write_csv
from ..errors import ParameterError
from ..runs.optuna_storage import shared_storage as _storage
from .evaluate import StrategyObjective, optimise_strategy
from .figure_section import limits_caption
from .plots import family_style
from .rows import params_text
from .tables import csv_ready

__all__ = ["section_multi"]


def section_multi(ctx) -> pd.DataFrame | None:
    """Two-objective Optuna studies (``[optuna] multi_objective``: P95 against the mean
    time or the peak lateral speed) of the spiral and raster families at the main ratio
    under the first limit set → ``pareto.csv`` and ``pareto.png`` (none when the key is
    empty)."""
    spec = ctx.cfg["optuna"]["multi_objective"]
    if not spec:
        return None
    if spec not in ("p95-mean", "p95-peak_speed"):
        raise ParameterError(f"optuna.multi_objective must be '', 'p95-mean' or "
                             f"'p95-peak_speed' (got {spec!r})")
    second = spec.split("-", 1)[1]
    limits = next(iter(ctx.limits))
    scene = ctx.scene(ctx.main_ratio, limits)
    rows = []
    for fam in [f for f in ctx.families if f in ("spiral", "raster")]:
        obj = StrategyObjective(fam, scene, objective="p95", second=second, t_max_s=ctx.t_max,
                                target_fraction=ctx.q, resolution_m=ctx.res)
        name = f"{fam}-{limits}-ratio{ctx.main_ratio:g}-{spec}-seed{ctx.seed}"
        opt = optimise_strategy(obj, n_trials=int(ctx.cfg["optuna"]["n_trials"]),
                                seed=ctx.seed, storage=_storage(ctx.storage), study_name=name)
        for params, vals in opt.pareto:
            rows.append({"family": fam, "limits": limits, "ratio_u_over_t": ctx.main_ratio,
                         "study_name": name, "params": params_text(params),
                         "p95_s": vals[0],
                         ("mean_s" if second == "mean" else "peak_speed_mm_s"):
                             vals[1] if second == "mean" else vals[1] * 1e3})
    df = pd.DataFrame(rows)
    write_csv(csv_ready(df), ctx.out, "pareto")
    if len(df):
        fig, ax = new_figure(width="two", aspect=0.4)
        col = "mean_s" if second == "mean" else "peak_speed_mm_s"
        for fam, g in df.groupby("family"):
            g = g.sort_values("p95_s")
            ax.plot(g["p95_s"], g[col], ms=3, label=fam, **family_style(fam))
        ax.set_xlabel("P95 engagement time (s)")
        ax.set_ylabel("mean engagement time (s)" if second == "mean"
                      else "peak lateral speed (mm/s)")
        fig.suptitle(f"Pareto front of P95 against "
                     f"{'mean time' if second == 'mean' else 'peak lateral speed'}, U/T = "
                     f"{ctx.main_ratio:g}, offsets uniform over U;\n"
                     f"{limits_caption(ctx, limits)}")
        legend_outside(ax)
        save_figure(fig, ctx.out, "pareto")
    return df
