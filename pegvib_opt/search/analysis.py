"""Analyses of sweep-time maps (paper 3.6): best and near-optimal k, the symmetry of a
k-θ map, the repeat (closure) time of a path, the robust k over uncertainty ratios and
the convergence of a search history. Pure functions of explicit arrays (times in s,
``inf`` = not covered within t_max); the frequency-ratio workflow and the tests call
them directly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from fractions import Fraction

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .frequency_search import RobustK, robust_k

__all__ = [
    "MapBest",
    "TieSet",
    "QUANTUM_REL",
    "tie_set",
    "tie_sets_by_side",
    "RobustKStudy",
    "best_point",
    "best_by_side",
    "near_optimal_k",
    "mirror_symmetry",
    "best_theta_at_best_k",
    "closure_time",
    "optuna_vs_grid",
    "nearest_repeat",
    "robust_k_study",
    "robust_k_rows",
    "example_readings",
    "trials_to_within",
]


@dataclass(frozen=True)
class MapBest:
    """The smallest sweep time of a k-θ map: at ``k``, ``theta_deg`` (deg), ``time_s`` (s)."""

    k: float
    theta_deg: float
    time_s: float


def _times_2d(times: np.ndarray, k: np.ndarray, theta_deg: np.ndarray) -> np.ndarray:
    t = np.asarray(times, dtype=float)
    if t.shape != (np.size(k), np.size(theta_deg)):
        raise ParameterError(
            f"times must have shape (len(k), len(theta_deg)) = ({np.size(k)}, "
            f"{np.size(theta_deg)}) (got {t.shape})"
        )
    if np.isnan(t).any():
        raise ParameterError("times must not contain NaN (inf = not covered)")
    return t


def _argbest(t: np.ndarray) -> tuple[int, int] | None:
    """Index of the smallest finite time (first in C order on ties); None if none is finite."""
    f = np.where(np.isfinite(t), t, np.nan)
    if np.all(np.isnan(f)):
        return None
    i, j = np.unravel_index(np.nanargmin(f), f.shape)
    return int(i), int(j)


def best_point(k, theta_deg, times) -> MapBest | None:
    """Best (k, θ) of the map ``times[i_k, i_θ]``; None when no cell is covered."""
    k = np.asarray(k, dtype=float).ravel()
    th = np.asarray(theta_deg, dtype=float).ravel()
    t = _times_2d(times, k, th)
    ij = _argbest(t)
    if ij is None:
        return None
    return MapBest(k[ij[0]], th[ij[1]], t[ij])


#: relative tolerance of a tie under the paper criterion: its sweep times are crossing
#: times of x = A sin ωt with the lines, the same for every k and θ, so two cells either
#: share one exactly or differ by a whole crossing interval; 1e-9 only absorbs rounding
QUANTUM_REL = 1e-9


@dataclass(frozen=True)
class TieSet:
    """Every grid point whose time is within the tolerance of the map's minimum: a "best"
    over a quantised map is a set, not a point. ``k``/``theta_deg``/``times_s`` list the
    members (C order of the map); ``tolerance_s`` is the absolute tolerance used,
    ``rule`` says how it was chosen."""

    time_s: float
    tolerance_s: float
    rule: str
    k: np.ndarray
    theta_deg: np.ndarray
    times_s: np.ndarray

    @property
    def count(self) -> int:
        return int(self.k.size)

    @property
    def k_range(self) -> tuple[float, float]:
        return float(self.k.min()), float(self.k.max())

    @property
    def theta_range_deg(self) -> tuple[float, float]:
        return float(self.theta_deg.min()), float(self.theta_deg.max())

    @property
    def k_values(self) -> np.ndarray:
        return np.unique(self.k)

    def contains(self, k: float | None = None, theta_deg: float | None = None, *,
                 atol: float = 1e-9) -> bool:
        """Whether a member has this k (and/or θ), to ``atol``."""
        sel = np.ones(self.count, dtype=bool)
        if k is not None:
            sel &= np.abs(self.k - k) <= atol
        if theta_deg is not None:
            sel &= np.abs(self.theta_deg - theta_deg) <= atol
        return bool(sel.any())

    def share_in_k_range(self, lo: float, hi: float) -> float:
        """Fraction of the members with k in [lo, hi]."""
        return float(np.mean((self.k >= lo - 1e-9) & (self.k <= hi + 1e-9)))

    def describe(self, nd: int = 3) -> str:
        """"N tied at T s (rule): k a–b, θ c–d°" in words."""
        (k0, k1), (t0, t1) = self.k_range, self.theta_range_deg
        return (f"{self.count} grid point{'s' if self.count > 1 else ''} tied at "
                f"{self.time_s:.2f} s ({self.rule}): k {k0:.{nd}f}–{k1:.{nd}f}, "
                f"θ {t0:g}–{t1:g}°")


def tie_set(k, theta_deg, times, *, rel_tol: float = QUANTUM_REL,
            abs_tol_s: float = 0.0) -> TieSet | None:
    """The points of the map ``times[i_k, i_θ]`` within max(``abs_tol_s``, ``rel_tol`` ×
    minimum) of its minimum; None when no cell is covered. The default is the paper
    criterion's quantum (:data:`QUANTUM_REL`, exact ties to rounding); for a map of
    estimates give their precision (e.g. ``rel_tol=0.01`` for 1 % brackets)."""
    k = np.asarray(k, dtype=float).ravel()
    th = np.asarray(theta_deg, dtype=float).ravel()
    t = _times_2d(times, k, th)
    rt = _v.nonnegative("rel_tol", rel_tol)
    at = _v.nonnegative("abs_tol_s", abs_tol_s)
    fin = np.isfinite(t)
    if not fin.any():
        return None
    best = float(t[fin].min())
    tol = max(at, rt * abs(best))
    ii, jj = np.nonzero(fin & (t <= best + tol))
    rule = (f"within {rt:g} of the minimum" if rt >= at / max(abs(best), 1e-300)
            else f"within {at:g} s of the minimum")
    if rt == QUANTUM_REL and at == 0.0:
        rule = "exact ties of the criterion's quantised times"
    return TieSet(best, tol, rule, k[ii], th[jj], t[ii, jj])


def tie_sets_by_side(k, theta_deg, times, *, pivot: float = 1.0,
                     **tol) -> dict[str, TieSet]:
    """:func:`tie_set` among k < ``pivot`` (``"lt"``) and among k > ``pivot`` (``"gt"``);
    a side with no covered cell is absent."""
    k = np.asarray(k, dtype=float).ravel()
    th = np.asarray(theta_deg, dtype=float).ravel()
    t = _times_2d(times, k, th)
    out: dict[str, TieSet] = {}
    for key, sel in (("gt", k > pivot), ("lt", k < pivot)):
        if sel.any():
            ts = tie_set(k[sel], th, t[sel], **tol)
            if ts is not None:
                out[key] = ts
    return out


def best_by_side(k, theta_deg, times, *, pivot: float = 1.0) -> dict[str, MapBest]:
    """Best point among k < ``pivot`` (key ``"lt"``) and among k > ``pivot`` (``"gt"``).

    The paper's optima come in pairs about k = 1 (0.810 and 1.19 in Example 2); a side
    with no k, or with no covered cell, is absent from the result.
    """
    k = np.asarray(k, dtype=float).ravel()
    th = np.asarray(theta_deg, dtype=float).ravel()
    t = _times_2d(times, k, th)
    out: dict[str, MapBest] = {}
    for key, sel in (("gt", k > pivot), ("lt", k < pivot)):
        if sel.any():
            b = best_point(k[sel], th, t[sel])
            if b is not None:
                out[key] = b
    return out


def near_optimal_k(k, times, *, tol_rel: float = 0.02) -> tuple[float, float]:
    """Smallest and largest k whose best time over θ is within ``tol_rel`` of the map's best.

    (The k values in between need not all qualify; the paper's "range" is read this way.)
    """
    k = np.asarray(k, dtype=float).ravel()
    t = np.asarray(times, dtype=float)
    if t.ndim != 2 or t.shape[0] != k.size:
        raise ParameterError(f"times must have shape (len(k), n_theta) (got {t.shape})")
    tol = _v.nonnegative("tol_rel", tol_rel)
    row_best = np.min(t, axis=1)
    best = np.min(row_best)
    if not math.isfinite(best):
        raise ParameterError("no cell of the map is covered: near-optimal k is undefined")
    sel = k[row_best <= best * (1 + tol)]
    return float(sel.min()), float(sel.max())


def _agree(a: np.ndarray, b: np.ndarray, tol_rel: float) -> np.ndarray:
    both_inf = np.isinf(a) & np.isinf(b)
    with np.errstate(invalid="ignore"):
        close = np.abs(a - b) <= tol_rel * np.minimum(a, b)
    return both_inf | (np.isfinite(a) & np.isfinite(b) & close)


def mirror_symmetry(k, theta_deg, times, *, tol_rel: float = 0.1) -> tuple[float, float]:
    """Share of cells whose mirror has a sweep time within ``tol_rel`` (relative to the
    smaller of the two; both uncovered counts as agreeing), for the mirrors k → 2 − k and
    θ → 180° − θ. NaN for a mirror the grid does not contain (the axis is not symmetric).
    """
    k = np.asarray(k, dtype=float).ravel()
    th = np.asarray(theta_deg, dtype=float).ravel()
    t = _times_2d(times, k, th)
    tol = _v.nonnegative("tol_rel", tol_rel)
    sk = float(_agree(t, t[::-1, :], tol).mean()) if np.isclose(k[::-1], 2 - k).all() \
        else math.nan
    st = float(_agree(t, t[:, ::-1], tol).mean()) if np.allclose(th[::-1], 180 - th) \
        else math.nan
    return sk, st


def best_theta_at_best_k(k, theta_deg, times) -> tuple[MapBest, float]:
    """At the k whose best time over θ is smallest: the best θ there and the time at the
    first θ of the axis (θ = 0 in the paper's maps), s."""
    k = np.asarray(k, dtype=float).ravel()
    th = np.asarray(theta_deg, dtype=float).ravel()
    t = _times_2d(times, k, th)
    i = int(np.argmin(np.min(t, axis=1)))
    j = int(np.argmin(t[i]))
    return MapBest(k[i], th[j], t[i, j]), float(t[i, 0])


def closure_time(k: float, omega_rad_s: float, *, max_den: int = 50) -> float:
    """Time (s) after which the Lissajous path repeats: 2πq/ω for k = p/q in lowest terms
    with q ≤ ``max_den``; ``inf`` when k is no such fraction (to 1e-9)."""
    kk = _v.positive("k", k)
    w = _v.positive("omega_rad_s", omega_rad_s)
    fr = Fraction(kk).limit_denominator(_v.positive_int("max_den", max_den))
    if abs(float(fr) - kk) > 1e-9:
        return math.inf
    return 2 * math.pi * fr.denominator / w


def nearest_repeat(ks: Sequence[float], repeat_times_s: Sequence[float],
                   target_s: float) -> tuple[float, float] | None:
    """(k, repeat time) of the finite repeat time nearest to ``target_s``; the first such
    k on ties; None when no repeat time is finite."""
    k = np.asarray(ks, dtype=float).ravel()
    r = np.asarray(repeat_times_s, dtype=float).ravel()
    if k.size != r.size:
        raise ParameterError("ks and repeat_times_s must have the same length")
    fin = np.nonzero(np.isfinite(r))[0]
    if fin.size == 0:
        return None
    i = fin[int(np.argmin(np.abs(r[fin] - target_s)))]
    return float(k[i]), float(r[i])


@dataclass(frozen=True)
class RobustKStudy:
    """Robust k over the selected ratios: within ``k_range`` (``in_range``) and over the
    whole k axis (``overall``); ``regret_at`` is the worst regret of the overall study at
    the k of the axis nearest to the one asked for."""

    in_range: RobustK
    overall: RobustK
    k_range: tuple[float, float]
    n_ratios: int

    def regret_at(self, k: float) -> float:
        ks = self.overall.k_values
        return float(self.overall.regret[np.argmin(np.abs(ks - k))])


def robust_k_study(times, k, ratios, selected_ratios, *, k_range: tuple[float, float],
                   theta_rad: float = 0.0) -> RobustKStudy:
    """Apply :func:`robust_k` to ``times[i_k, i_ratio]`` restricted to the ratios listed in
    ``selected_ratios``, once within ``k_range`` (inclusive) and once over all k."""
    k = np.asarray(k, dtype=float).ravel()
    ratios = np.asarray(ratios, dtype=float).ravel()
    t = np.asarray(times, dtype=float)
    if t.shape != (k.size, ratios.size):
        raise ParameterError("times must have shape (len(k), len(ratios))")
    lo, hi = (float(x) for x in k_range)
    sel_k = (k >= lo) & (k <= hi)
    sel_r = np.isin(ratios, np.asarray(selected_ratios, dtype=float))
    if not sel_k.any() or not sel_r.any():
        raise ParameterError(
            f"robust k needs at least one k in k_range {[lo, hi]} and one selected ratio"
        )
    rk = robust_k(t[np.ix_(sel_k, sel_r)], k[sel_k], theta_rad=theta_rad)
    rk_all = robust_k(t[:, sel_r], k, theta_rad=theta_rad)
    return RobustKStudy(rk, rk_all, (lo, hi), int(sel_r.sum()))


def trials_to_within(values: Sequence[float], reference: float, *,
                     rel: float = 0.01) -> int | None:
    """Number of trials of a search history (objective values in order) until the running
    best is within ``rel`` of ``reference`` (e.g. a dense grid's best); None if never (an
    uncovered reference, ``inf``, is never approached)."""
    v = np.asarray(values, dtype=float).ravel()
    tol = _v.nonnegative("rel", rel)
    if v.size == 0 or not math.isfinite(reference):
        return None
    run_best = np.minimum.accumulate(v)
    within = np.nonzero(run_best <= reference * (1 + tol))[0]
    return int(within[0]) + 1 if within.size else None


def optuna_vs_grid(opt, k, theta_deg, grid, values: Sequence[float]) -> dict:
    """Optuna's best (``opt``, a :class:`~pegvib_opt.search.optuna_search.KThetaOptimum`
    whose completed trials gave ``values``) against the best of the dense grid ``grid``
    over ``k`` × ``theta_deg``: both points (the grid's first in C order, and how many
    grid points tie with it, ``grid_tie_count``), the relative gap and the trials needed to
    come within 1 % of the grid's best (None: never). One table row; grid fields are
    NaN (time ``inf``) when no grid point is covered."""
    gb = best_point(k, theta_deg, grid)
    ties = tie_set(k, theta_deg, grid)
    g_best = gb.time_s if gb else math.inf
    return {
        "n_trials": opt.n_trials, "optuna_k": opt.k,
        "optuna_theta_deg": math.degrees(opt.theta_rad), "optuna_time_s": opt.time_s,
        "optuna_tie_count": len(opt.tied_trials()),
        "grid_k": gb.k if gb else math.nan, "grid_theta_deg": gb.theta_deg if gb else math.nan,
        "grid_time_s": g_best, "grid_evaluations": int(np.size(grid)),
        "grid_tie_count": ties.count if ties else 0,
        "optuna_minus_grid_rel": (opt.time_s - g_best) / g_best if gb else math.nan,
        "trials_to_within_1pct": trials_to_within(values, g_best, rel=0.01),
    }


def robust_k_rows(study: RobustKStudy, k, selected_ratios, *, k_range: tuple[float, float],
                  theta_rad: float) -> list[dict]:
    """The robust-k table of ``study`` (from :func:`robust_k_study` over the k grid
    ``k``): minimax- and mean-regret k, first within ``k_range``, then over the whole
    grid; one dict per row (regret ``inf`` = a ratio left uncovered)."""
    sel = np.asarray(selected_ratios, dtype=float)
    k = np.asarray(k, dtype=float)
    rows = []
    for (k_lo, k_hi), rk in ((tuple(k_range), study.in_range),
                             ((float(k.min()), float(k.max())), study.overall)):
        base = {"k_min": k_lo, "k_max": k_hi, "n_ratios": study.n_ratios,
                "ratio_min": float(sel.min()), "ratio_max": float(sel.max()),
                "theta_deg": math.degrees(theta_rad)}
        rows += [{**base, "criterion": "minimax regret", "k": rk.k_minimax,
                  "regret": rk.worst_regret_minimax, "regret_is": "worst over the ratios"},
                 {**base, "criterion": "mean regret", "k": rk.k_mean,
                  "regret": rk.mean_regret_at_k_mean, "regret_is": "mean over the ratios"}]
    return rows


def example_readings(problem, tolerance, k: float, theta_rad: float, *, t_max_s: float,
                     resolution_m: float, exact_safety_factor: float,
                     rtol: float | None = 0.01) -> list[dict]:
    """The sweep time of one worked example (paper 3.5) under every reading: the paper's
    line criterion for each layout/boundary reading, then the exact time to cover
    fractions q of U (with and without ``exact_safety_factor`` on the amplitudes). One
    dict per reading, with its bracket (``inf`` = not covered within ``t_max_s``);
    coverage rows carry the amplitudes they used (``a_mm``, ``b_mm``) and the precision of
    their bracket (``rtol``, refined as :func:`~pegvib_opt.search.coverage.coverage_time`
    does; ``precision_met``, ``status``: covered / not covered / undecided)."""
    from .coverage import coverage_time
    from .sweep import PaperReading, paper_sweep_time

    rows = []
    for lay in ("centered", "aligned"):
        for bd in ("path", "uncertainty"):
            r = paper_sweep_time(problem.path(k, theta_rad), tolerance, t_max_s=t_max_s,
                                 reading=PaperReading(lay, bd))
            rows.append({"criterion": "paper", "reading": f"{lay}/{bd}",
                         "n_lines": r.n_lines, "sweep_time_s": r.time_s,
                         "time_lower_s": r.time_s, "time_upper_s": r.time_s})
    sf = exact_safety_factor
    for q, factor in ((1.0, 1.0), (0.999, 1.0), (0.99, 1.0), (1.0, sf), (0.999, sf)):
        pr = (replace(problem, safety_factor=factor) if factor != problem.safety_factor
              else problem)
        c = coverage_time(pr.path(k, theta_rad), tolerance, problem.uncertainty,
                          t_max_s=t_max_s, target_fraction=q, resolution_m=resolution_m,
                          rtol=rtol)
        rows.append({"a_mm": pr.amplitudes_m[0] * 1e3, "b_mm": pr.amplitudes_m[1] * 1e3,
                     "criterion": "coverage",
                     "reading": f"q={q:g}" + (f", safety {factor:g}" if factor != 1 else ""),
                     "n_lines": 0, "sweep_time_s": c.estimate_s,
                     "time_lower_s": c.time_lower_s, "time_upper_s": c.time_s,
                     "rtol": rtol, "precision_met": c.precision_met, "status": c.status})
    return rows
