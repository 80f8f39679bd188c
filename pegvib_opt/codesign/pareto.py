"""Pareto dominance of objective rows (all minimised): the non-dominated mask and the
front of a trials table. Shared by the solver, the polish, the verification and the
grid check, so none of them imports another for it."""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["pareto_mask", "front_of"]


def pareto_mask(F: np.ndarray) -> np.ndarray:
    """Rows of ``F`` (n × m, minimised) not dominated by any other row (≤ everywhere,
    < somewhere); of identical rows only the first is kept."""
    F = np.asarray(F, float)
    n = F.shape[0]
    keep = np.ones(n, bool)
    for i in range(n):
        le = np.all(F <= F[i], axis=1)
        lt = np.any(F < F[i], axis=1)
        dom = le & lt
        same = np.all(F == F[i], axis=1)
        same[i:] = False
        keep[i] = not (dom.any() or same.any())
    return keep


def front_of(trials: pd.DataFrame, columns) -> pd.DataFrame:
    """The non-dominated feasible rows of ``trials`` on ``columns``, sorted by the first
    column; empty (same columns) when no row is feasible."""
    cols = list(columns)
    feas = trials[trials["feasible"]] if "feasible" in trials else trials.iloc[:0]
    if feas.empty:
        return feas.reset_index(drop=True)
    F = feas[cols].to_numpy(float)
    ok = np.all(np.isfinite(F), axis=1)
    feas, F = feas[ok], F[ok]
    return feas[pareto_mask(F)].sort_values(cols).reset_index(drop=True)
