"""Search strategies judged by the time that matters: engagement-time figures of any
path family from the exact first-hit field, with guaranteed brackets, as ratios to
the physical lower bound, and their Optuna tuning.

Figures and their brackets
--------------------------
For a path c(t), :func:`~pegvib_opt.search.coverage.first_hit_times` gives the
exact first-hit time F at the centres of an n_x × n_y grid of cells of U (for the
sampled families: exact for the polyline through samples dt apart). Let ε bound
the distance between the path and that polyline at any time (``chord_error_m``:
max|c̈| dt²/8; 0 for the analytic Lissajous field) and h the cell sides. For every
offset p in a cell with centre z:

    F_grown(z) ≤ F(p) ≤ F_shrunk(z),

with the box grown / shrunk by h/2 + ε per axis (a box whose centre is within
h/2 + ε of the true one covers p if the shrunk one covers z, and a box covering p
contains z once grown). With cell probabilities w (exact cell masses of the offset
model, :class:`OffsetModel`):

* mean: Σ w F_grown ≤ E[F] ≤ Σ w F_shrunk;
* q-quantile (median, P95, the time to cover a fraction q): the smallest t with
  Σ_{F_shrunk ≤ t} w ≥ q is an upper bound, the same with F_grown a lower one
  (for q = 1 the centres' own F is a lower bound too: they are points of U).

The estimate is the same statistic of the full-box F. ``inf`` = not reached by
``t_max_s``. Every figure is also given as a ratio to
:func:`~pegvib_opt.search.strategy_bound.lower_bound` (the start-up from rest is
counted for paths that start from rest, not for the Lissajous sweep, which — as in
the paper — starts at full speed).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..paths.base import Scene
from ..paths.families import FAMILIES, design
from ..paths.lissajous import LissajousTrajectory
from ..paths.trajectories import SampledPath
from ..runs.optuna_storage import recover_interrupted
from ..search.coverage import bracket_precise, first_hit_times
from .bound import LowerBound, bound_key, lower_bound
from .capture_stats import capture_figures, capture_fraction
from .field import polyline_first_hit
from .offsets import OffsetModel
from .verify import VerifiedOptimum, verify_optimum

__all__ = ["Bracket", "StrategyFigures", "evaluate_path", "first_hit_field", "OffsetModel",
           "LowerBound", "lower_bound", "StrategyObjective", "StrategyOptimum",
           "optimise_strategy", "OBJECTIVES", "capture_fraction", "VerifiedOptimum",
           "verify_optimum"]

#: Figures a study may minimise. The plain names are *given complete coverage*: a path
#: that leaves part of U unsearched within t_max (``fraction_searched`` < 1) is
#: infeasible for them. The ``*_partial`` ones are the conditional figures of the
#: field as it is (unsearched offsets count as never engaged, so a P95 is finite while
#: up to 5 % of U is never searched), named as such.
OBJECTIVES = ("p95", "mean", "median", "coverage", "p95_partial", "median_partial")
FIGURES = ("mean", "median", "p95", "coverage")


@dataclass(frozen=True)
class Bracket:
    """An estimate (s) with a guaranteed ``lower`` ≤ true ≤ ``upper``."""

    estimate: float
    lower: float
    upper: float


@dataclass(frozen=True)
class StrategyFigures:
    """Engagement-time figures (s) of one path for one offset model."""

    mean: Bracket
    median: Bracket
    p95: Bracket
    coverage: Bracket
    target_fraction: float
    fraction_engaged: float
    t_max_s: float
    resolution_m: float
    chord_error_m: float
    offsets: str
    bound: LowerBound | None = None
    field: tuple = field(default=(), repr=False, compare=False)
    capture_fraction: float = math.nan
    captured_fraction: float = math.nan
    capture_median_s: float = math.nan
    capture_p95_s: float = math.nan

    @property
    def fraction_searched(self) -> float:
        """Fraction of U (by offset weight) the path ever searches within t_max_s."""
        return self.fraction_engaged

    @property
    def complete(self) -> bool:
        """Whether every cell of U is searched within t_max_s."""
        return self.fraction_engaged >= 1.0 - 1e-9

    def get(self, name: str) -> Bracket:
        """The figure ``name`` (one of :data:`OBJECTIVES`): a plain figure is ``inf`` (all
        three ends) unless the search is complete; ``<figure>_partial`` is the
        conditional figure of the field as it is."""
        if name not in OBJECTIVES:
            raise ParameterError(f"objective must be one of {OBJECTIVES} (got {name!r})")
        if name.endswith("_partial"):
            return getattr(self, name[: -len("_partial")])
        if not self.complete:
            return Bracket(math.inf, math.inf, math.inf)
        return getattr(self, name)

    def ratio(self, name: str) -> float:
        """Estimate of ``name`` over its lower bound (``inf`` if not covered)."""
        if self.bound is None:
            return math.nan
        lb = {"mean": self.bound.mean_s, "median": self.bound.median_s,
              "p95": self.bound.p95_s, "coverage": self.bound.coverage_s}[
                  name.removesuffix("_partial")]
        est = self.get(name).estimate
        return est / lb if lb > 0 else math.inf

    def to_dict(self) -> dict[str, float]:
        """Every figure given complete coverage (``inf`` if U is not all searched) with
        its bracket and ratio to the bound, the conditional P95 (``p95_partial_s``),
        and ``fraction_searched``."""
        out: dict[str, float] = {}
        for name in FIGURES:
            b = self.get(name)
            out[f"{name}_s"] = b.estimate
            out[f"{name}_lower_s"] = b.lower
            out[f"{name}_upper_s"] = b.upper
            out[f"{name}_over_bound"] = self.ratio(name)
        out["p95_partial_s"] = self.p95.estimate
        out["target_fraction"] = self.target_fraction
        out["fraction_engaged"] = self.fraction_engaged
        out["fraction_searched"] = self.fraction_searched
        out["capture_fraction"] = self.capture_fraction
        out["captured_fraction"] = self.captured_fraction
        out["capture_median_s"] = self.capture_median_s
        out["capture_p95_s"] = self.capture_p95_s
        if self.bound is not None:
            out.update(self.bound.to_dict())
        return out


class _Sorted:
    """A field sorted once, for any number of weighted quantiles; for uniform weights
    and known quantiles ``qs`` only partitioned at their ranks (the same values, O(N))."""

    def __init__(self, f: np.ndarray, w: np.ndarray, uniform: bool, qs=None) -> None:
        if uniform:
            if qs is not None:
                ranks = sorted({self._rank(q, f.size) for q in qs})
                self.fs = np.partition(f, ranks)
            else:
                self.fs = np.sort(f)
            self.cw = None
        else:
            order = np.argsort(f, kind="stable")
            self.fs = f[order]
            self.cw = np.cumsum(w[order])

    @staticmethod
    def _rank(q: float, n: int) -> int:
        return min(max(0, math.ceil(q * n - 1e-9) - 1), n - 1)

    def quantile(self, q: float) -> float:
        """Smallest t with weight(F <= t) >= q (uniform: the ceil(qN)-th smallest)."""
        n = self.fs.size
        if self.cw is None:
            i = self._rank(q, n)
        else:
            i = int(np.searchsorted(self.cw, q - 1e-12, side="left"))
        return float(self.fs[min(i, n - 1)])


def _mean(f: np.ndarray, w: np.ndarray, all_positive: bool = False) -> float:
    if all_positive:  # the same sum without the mask (inf · w > 0 stays inf)
        return float(np.sum(f * w))
    pos = w > 0
    if np.any(~np.isfinite(f[pos])):
        return math.inf
    return float(np.sum(f[pos] * w[pos]))


def _sampled_form(path, t_max: float, dt_s: float | None):
    """(path for the field, chord error, horizon) — analytic for Lissajous."""
    if isinstance(path, LissajousTrajectory):
        return path.path, 0.0, t_max
    dt = path.default_dt_s() if dt_s is None else _v.positive("dt_s", dt_s)
    horizon = min(t_max, path.duration_s) if math.isfinite(path.duration_s) else t_max
    return path.sampled(horizon, dt), path.chord_error_m(dt), horizon


def _field(src, scene, t_max, resolution_m, grow_m, engine):
    if engine == "fast" and isinstance(src, SampledPath):
        if resolution_m is not None:
            _v.positive("resolution_m", resolution_m)
        return polyline_first_hit(src, scene.tolerance, scene.uncertainty, t_max_s=t_max,
                                  resolution_m=resolution_m, grow_m=(grow_m, grow_m))
    return first_hit_times(src, scene.tolerance, scene.uncertainty, t_max_s=t_max,
                           resolution_m=resolution_m, grow_m=(grow_m, grow_m))


def first_hit_field(path, scene: Scene, *, t_max_s: float = 60.0, resolution_m=None,
                    dt_s: float | None = None, grow_m: float = 0.0, engine: str = "fast"):
    """``(xs, ys, F, chord_error_m)`` of any path of :mod:`pegvib_opt.paths` (analytic
    for Lissajous, the sampled polyline otherwise), first over one pass of a finite
    path and, if some cell is not reached, over the path run back and forth up to
    ``t_max_s``. ``engine``: "fast" (:mod:`.strategy_field`, equal to rounding) or
    "coverage" (:func:`~pegvib_opt.search.coverage.first_hit_times`) for polylines."""
    if engine not in ("fast", "coverage"):
        raise ParameterError(f"engine must be 'fast' or 'coverage' (got {engine!r})")
    t_max = _v.positive("t_max_s", t_max_s)
    src, eps, horizon = _sampled_form(path, t_max, dt_s)
    xs, ys, f = _field(src, scene, horizon, resolution_m, grow_m, engine)
    if horizon < t_max and not np.all(np.isfinite(f)):
        src = path.sampled(t_max, dt_s or path.default_dt_s())
        xs, ys, f = _field(src, scene, t_max, resolution_m, grow_m, engine)
    return xs, ys, f, eps


def evaluate_path(path, scene: Scene, *, offsets: OffsetModel | None = None,
                  t_max_s: float = 60.0, target_fraction: float = 0.999,
                  resolution_m: float | None = None, dt_s: float | None = None,
                  bracket: bool = True, bound: LowerBound | None = None,
                  keep_field: bool = False, rtol: float | None = None, atol_s: float = 0.0,
                  max_cells: int = 4_000_000, capture: bool | None = None) -> StrategyFigures:
    """Mean, median, P95 and time to cover ``target_fraction`` of the engagement time
    (see the module docstring), each with its bracket (``bracket=False``: the
    estimate in all three places, a third of the work). ``capture`` (default: with the
    bracket) adds the figures of the bench's stop rule (:func:`capture_figures`).

    With ``rtol`` (and ``atol_s``) and a bracket, the cell side is halved until the
    median, P95 and coverage brackets are each within max(atol_s, rtol × midpoint) or
    the next grid would pass ``max_cells`` cells (the figures' ``resolution_m`` says
    where it stopped). The refinement here is uniform; the adaptive one is
    :func:`~pegvib_opt.search.coverage.coverage_time`'s."""
    if rtol is not None and bracket:
        rt, at = _v.nonnegative("rtol", rtol), _v.nonnegative("atol_s", atol_s)
        res = resolution_m if resolution_m is not None else min(
            scene.tolerance.tx_m, scene.tolerance.ty_m) / 40.0
        kw = dict(offsets=offsets, t_max_s=t_max_s, target_fraction=target_fraction,
                  dt_s=dt_s, bound=bound, keep_field=keep_field, capture=capture)
        while True:
            fig = _evaluate_once(path, scene, resolution_m=res, bracket=True, **kw)
            if all(bracket_precise(b.lower, b.upper, rt, at)
                   for b in (fig.median, fig.p95, fig.coverage)):
                return fig
            cells = scene.uncertainty.width_m * scene.uncertainty.height_m / (res / 2) ** 2
            if cells > max_cells:
                return fig
            res /= 2.0
    return _evaluate_once(path, scene, offsets=offsets, t_max_s=t_max_s,
                          target_fraction=target_fraction, resolution_m=resolution_m,
                          dt_s=dt_s, bracket=bracket, bound=bound, keep_field=keep_field,
                          capture=capture)


def _evaluate_once(path, scene: Scene, *, offsets, t_max_s, target_fraction, resolution_m,
                   dt_s, bracket, bound, keep_field, capture=None) -> StrategyFigures:
    capture = bracket if capture is None else bool(capture)
    off = offsets or OffsetModel()
    q = _v.in_range("target_fraction", target_fraction, 0.0, 1.0, lo_open=True)
    t_max = _v.positive("t_max_s", t_max_s)
    xs, ys, f, eps = first_hit_field(path, scene, t_max_s=t_max, resolution_m=resolution_m,
                                     dt_s=dt_s)
    hx = xs[1] - xs[0] if xs.size > 1 else scene.uncertainty.width_m
    hy = ys[1] - ys[0] if ys.size > 1 else scene.uncertainty.height_m
    w = off.cell_weights(xs, ys, hx, hy).ravel()
    fe = f.ravel()
    if bracket:
        # padded by 1e-9 relative so that a tie (an offset reached by the box's very
        # edge, as with the Eq 3.3 amplitudes) always rounds to the safe side
        g = (max(hx, hy) / 2.0 + eps) * (1.0 + 1e-9)
        _, _, f_lo, _ = first_hit_field(path, scene, t_max_s=t_max, resolution_m=resolution_m,
                                        dt_s=dt_s, grow_m=g)
        if min(scene.tolerance.tx_m, scene.tolerance.ty_m) / 2.0 - g <= 0:
            raise ParameterError("resolution_m or dt_s is too coarse for a bracket")
        _, _, f_up, _ = first_hit_field(path, scene, t_max_s=t_max, resolution_m=resolution_m,
                                        dt_s=dt_s, grow_m=-g)
        f_lo, f_up = f_lo.ravel(), f_up.ravel()
    else:
        f_lo = f_up = fe

    uni = off.kind == "uniform"
    qs = (0.5, 0.95, q)
    s_e = _Sorted(fe, w, uni, qs)
    s_lo = _Sorted(f_lo, w, uni, qs) if bracket else s_e
    s_up = _Sorted(f_up, w, uni, qs) if bracket else s_e
    wpos = uni or bool(np.all(w > 0))

    def quant(qq):
        lo = s_lo.quantile(qq)
        if qq >= 1.0:
            lo = max(lo, s_e.quantile(qq))
        return Bracket(s_e.quantile(qq), lo, s_up.quantile(qq))

    capture = capture_figures(path, scene, xs, ys, w, t_max_s=t_max) if capture \
        else (math.nan,) * 4
    if bound is None:
        rest, start = bound_key(path)
        bound = lower_bound(scene, offsets=off, target_fraction=q, from_rest=rest,
                            start_m=start)
    res = resolution_m if resolution_m is not None else min(scene.tolerance.tx_m,
                                                           scene.tolerance.ty_m) / 40.0
    return StrategyFigures(
        mean=Bracket(m_e := _mean(fe, w, wpos), *((_mean(f_lo, w, wpos), _mean(f_up, w, wpos))
                                                  if bracket else (m_e,) * 2)),
        median=quant(0.5), p95=quant(0.95), coverage=quant(q), target_fraction=q,
        fraction_engaged=float(np.sum(w[np.isfinite(fe)])), t_max_s=t_max, resolution_m=res,
        chord_error_m=eps, offsets=off.label, bound=bound,
        field=(xs, ys, f) if keep_field else (), capture_fraction=capture[0],
        captured_fraction=capture[1], capture_median_s=capture[2], capture_p95_s=capture[3])


# ----------------------------------------------------------------------------- Optuna
class StrategyObjective:
    """Optuna objective: a family's figure (``objective`` in :data:`OBJECTIVES`; default
    P95 given complete coverage) at the trial's parameters; with ``second`` ("mean" or
    "peak_speed") a two-objective study. A design the limits refuse over the whole
    trial [0, t_max_s] scores 2·t_max_s (``feasible`` False, ``reason`` the refusal);
    a search that leaves part of U unsearched (a plain objective) or whose figure is
    not reached by ``t_max_s`` scores ``t_max_s·(2 − fraction_searched)``
    (``covered`` False), so the sampler keeps a finite landscape and such a design never
    wins over a complete one."""

    def __init__(self, family: str, scene: Scene, *, objective: str = "p95",
                 second: str | None = None, offsets: OffsetModel | None = None,
                 t_max_s: float = 60.0, target_fraction: float = 0.999,
                 resolution_m: float | None = None, fixed: Mapping[str, Any] | None = None,
                 space=None, rtol: float | None = None, atol_s: float = 0.0) -> None:
        if family not in FAMILIES:
            raise ParameterError(f"family must be one of {sorted(FAMILIES)} (got {family!r})")
        if objective not in OBJECTIVES:
            raise ParameterError(f"objective must be one of {OBJECTIVES} (got {objective!r})")
        if second not in (None, "mean", "peak_speed"):
            raise ParameterError(f"second must be None, 'mean' or 'peak_speed' (got {second!r})")
        self.family = family
        self.t_max_s = _v.positive("t_max_s", t_max_s)
        if scene.trial_s != self.t_max_s:  # paths are designed and checked for this trial
            scene = replace(scene, trial_s=self.t_max_s)
        self.scene = scene
        self.objective = objective
        self.second = second
        self.offsets = offsets or OffsetModel()
        self.q = target_fraction
        self.resolution_m = resolution_m
        self.rtol, self.atol_s = rtol, atol_s  # precision of the bracketed evaluations
        self.fixed = dict(fixed or {})
        specs = space if space is not None else FAMILIES[family].space(scene)
        self.space = [s for s in specs if s.name not in self.fixed]
        self._bounds: dict[bool, LowerBound] = {}

    def params(self, trial) -> dict[str, Any]:
        return {**self.fixed, **{s.name: s.suggest(trial) for s in self.space}}

    def evaluate(self, params: Mapping[str, Any], *, bracket: bool = False):
        """(path, figures) at ``params`` (merged over ``fixed``); raises ParameterError if
        the limits refuse it."""
        path = design(self.family, {**self.fixed, **params}).build(self.scene)
        self.scene.limits.check(path, t_end_s=self.t_max_s)
        key = bound_key(path)
        if key not in self._bounds:
            self._bounds[key] = lower_bound(self.scene, offsets=self.offsets,
                                            target_fraction=self.q, from_rest=key[0],
                                            start_m=key[1])
        fig = evaluate_path(path, self.scene, offsets=self.offsets, t_max_s=self.t_max_s,
                            target_fraction=self.q, resolution_m=self.resolution_m,
                            bracket=bracket, bound=self._bounds[key], rtol=self.rtol,
                            atol_s=self.atol_s)
        return path, fig

    def __call__(self, trial):
        params = self.params(trial)
        penalty = 2.0 * self.t_max_s
        try:
            path, fig = self.evaluate(params)
        except ParameterError as exc:
            trial.set_user_attr("feasible", False)
            trial.set_user_attr("reason", str(exc)[:300])
            return penalty if self.second is None else (penalty, penalty)
        trial.set_user_attr("feasible", True)
        value = fig.get(self.objective).estimate
        covered = math.isfinite(value)
        trial.set_user_attr("covered", covered)
        trial.set_user_attr("fraction_searched", fig.fraction_searched)
        if not covered:
            value = self.t_max_s * (2.0 - fig.fraction_searched)
        if self.second is None:
            return value
        if self.second == "mean":
            m = fig.mean.estimate
            return value, m if math.isfinite(m) else self.t_max_s * (2.0 - fig.fraction_engaged)
        rep = self.scene.limits.report(path, t_end_s=self.t_max_s)
        return value, rep.peak_speed_m_s


@dataclass(frozen=True)
class StrategyOptimum:
    """Best parameters of a family (``params``, SI) with their figures (bracketed);
    ``pareto`` the non-dominated trials' (params, values) of a two-objective study."""

    family: str
    params: dict
    value: float
    figures: StrategyFigures | None
    n_trials: int
    study_name: str
    pareto: tuple = ()
    path: Any = field(default=None, repr=False, compare=False)


def _definition_key(objective: StrategyObjective, seed, n_startup_trials, enqueue) -> str:
    """Key of everything that determines a strategy study's trials, with the code hash."""
    from ..runs.identity import key

    state = {k: v for k, v in vars(objective).items() if not k.startswith("_")}
    return key("strategy-study", sorted(state.items()), int(seed), int(n_startup_trials),
               [sorted(dict(p).items()) for p in enqueue])


def optimise_strategy(objective: StrategyObjective, *, n_trials: int = 60, seed: int = 0,
                      storage=None, study_name: str | None = None, n_startup_trials: int = 15,
                      enqueue: Sequence[Mapping[str, Any]] = ()) -> StrategyOptimum:
    """Tune ``objective.family`` with a seeded TPE sampler on ``storage`` (any Optuna
    storage or URL; ``None`` in memory). The study is created or loaded by name and
    run until it holds ``n_trials`` completed trials, so a rerun resumes it; the
    sampler seed is ``seed`` + the number already completed. ``enqueue`` adds starting
    points (e.g. a practitioner's default) before the sampler's own."""
    import optuna
    from optuna.trial import TrialState

    n = _v.positive_int("n_trials", n_trials)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
        raise ParameterError(f"seed must be an integer (got {seed!r})")
    base = study_name or f"strategy-{objective.family}-{objective.objective}-seed{seed}"
    # the study is named by its whole definition and the package's code hash: a rerun after
    # any change (limits, ranges, a code edit) starts a new study instead of returning trials
    # of the old one
    name = f"{base}-{_definition_key(objective, seed, n_startup_trials, enqueue)[:12]}"
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    st = optuna.storages.get_storage(storage)
    dirs = ["minimize"] if objective.second is None else ["minimize", "minimize"]
    probe = optuna.create_study(study_name=name, storage=st, directions=dirs, load_if_exists=True)
    recover_interrupted(probe)
    done = len(probe.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    fresh = done == 0 and not probe.get_trials(deepcopy=False)
    sampler = optuna.samplers.TPESampler(seed=int(seed) + done, n_startup_trials=n_startup_trials,
                                         multivariate=True)
    callbacks = []
    if fresh and not isinstance(st, optuna.storages.InMemoryStorage):
        # a new study on a database runs in memory and writes each finished trial through
        # to the database (the same trials, the sampler reads no database in its loop; an
        # interrupted run leaves its finished trials there, and a rerun resumes from them)
        study = optuna.create_study(study_name=name, directions=dirs, sampler=sampler)
        callbacks.append(lambda _study, frozen: probe.add_trial(frozen))
    else:
        study = optuna.load_study(study_name=name, storage=st, sampler=sampler)
    if fresh:
        for p in enqueue:
            study.enqueue_trial({k: v for k, v in p.items()
                                 if k in {s.name for s in objective.space}})
    if n - done > 0:
        study.optimize(objective, n_trials=n - done, gc_after_trial=False, callbacks=callbacks)
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    feasible = [t for t in complete if t.user_attrs.get("feasible", True)]
    pool = feasible or complete
    if objective.second is None:
        best = min(pool, key=lambda t: (t.value, t.number))
        pareto = ()
        val = best.value
    else:
        front = [t for t in study.best_trials if t.user_attrs.get("feasible", True)] or pool
        best = min(front, key=lambda t: (t.values[0], t.number))
        pareto = tuple((dict(t.params), tuple(t.values)) for t in
                       sorted(front, key=lambda t: t.values[0]))
        val = best.values[0]
    params = {**objective.fixed, **best.params}
    figs, path = None, None
    if best.user_attrs.get("feasible", True):
        path, figs = objective.evaluate(params, bracket=True)
    return StrategyOptimum(objective.family, params, float(val), figs, len(complete), name,
                           pareto, path)
