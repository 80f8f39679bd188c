"""Verification of a strategy tuner's best (:mod:`.evaluate`): an independent multi-start
compass search of the same family within the same limits, and what it found."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError

__all__ = ["VerifiedOptimum", "verify_optimum"]


@dataclass(frozen=True)
class VerifiedOptimum:
    """A tuner's best checked by an independent search of the same family within the
    same limits: ``params``/``value`` the best of both, ``tuner_value`` the tuner's,
    ``search_value`` the independent search's own best, ``gap`` = tuner / best − 1
    (≥ 0: what the tuner missed), ``residual_gap`` what a last, finer pattern search
    from the best gained (best before it / after it − 1: how far from a local optimum
    the reported design still was), ``n_evaluations`` the search's evaluations."""

    params: dict
    value: float
    tuner_value: float
    search_value: float
    gap: float
    n_evaluations: int
    found_by: str
    residual_gap: float = math.nan


def verify_optimum(objective, tuner_params: Mapping[str, Any],
                   tuner_value: float, *, n_starts: int = 12, n_local: int = 24,
                   seed: int = 0) -> VerifiedOptimum:
    """Multi-start pattern search of ``objective``'s family: ``n_starts`` seeded uniform
    (log-uniform where the spec says) designs of its space, then a compass search from
    the best of them *and* from the tuner's best (each continuous parameter stepped
    ±20 % of its range, the step halved when no move improves, categorical ones tried
    in turn), ``n_local`` evaluations each. Scores are the objective's own (refused or
    incomplete designs get its penalty). ``objective`` is a
    :class:`~pegvib_opt.strategies.evaluate.StrategyObjective`."""
    rng = np.random.default_rng(int(seed))
    specs = objective.space
    penalty = 2.0 * objective.t_max_s

    def score(p):
        try:
            _, fig = objective.evaluate(p)
        except ParameterError:
            return penalty
        v = fig.get(objective.objective).estimate
        return v if math.isfinite(v) else objective.t_max_s * (2.0 - fig.fraction_searched)

    def draw():
        out = {}
        for s in specs:
            if s.choices:
                out[s.name] = s.choices[int(rng.integers(len(s.choices)))]
            elif s.log:
                out[s.name] = float(math.exp(rng.uniform(math.log(s.low), math.log(s.high))))
            else:
                out[s.name] = float(rng.uniform(s.low, s.high))
        return out

    n_eval = 0

    def compass(start, v0, budget, frac=0.2):
        nonlocal n_eval
        best, bv = dict(start), v0
        step = {s.name: frac * (s.high - s.low) for s in specs if not s.choices}
        used = 0
        while used < budget and any(st > 1e-4 * (s.high - s.low)
                                    for s in specs if not s.choices for st in [step[s.name]]):
            improved = False
            for s in specs:
                if used >= budget:
                    break
                if s.choices:
                    cands = [c for c in s.choices if c != best[s.name]]
                else:
                    cands = [min(s.high, best[s.name] + step[s.name]),
                             max(s.low, best[s.name] - step[s.name])]
                for c in cands:
                    if used >= budget or c == best[s.name]:
                        continue
                    trial = {**best, s.name: c}
                    v = score(trial)
                    used += 1
                    n_eval += 1
                    if v < bv * (1.0 - 1e-9):
                        best, bv, improved = trial, v, True
            if not improved:
                step = {k: st / 2.0 for k, st in step.items()}
        return best, bv

    starts = []
    for _ in range(int(n_starts)):
        p = draw()
        starts.append((score(p), p))
        n_eval += 1
    starts.sort(key=lambda x: x[0])
    s_val, s_par = (starts[0] if starts else (math.inf, dict(tuner_params)))
    free = {s.name for s in specs}
    s_par, s_val = compass(s_par, s_val, n_local)
    t_start = {k: v for k, v in tuner_params.items() if k in free}
    t_par, t_val = compass(t_start, float(tuner_value), n_local)
    cands = [(float(tuner_value), dict(tuner_params), "tuner"),
             (s_val, {**objective.fixed, **s_par}, "multi-start search"),
             (t_val, {**objective.fixed, **t_par}, "pattern search from the tuner's best")]
    val, par, who = min(cands, key=lambda c: c[0])
    residual = math.nan
    if 0 < val < objective.t_max_s and n_local > 0:
        r_par, r_val = compass({k: v for k, v in par.items() if k in free}, val,
                               max(4, n_local // 2), frac=0.05)
        residual = val / r_val - 1.0
        if r_val < val:
            val, par, who = r_val, {**objective.fixed, **r_par}, who + ", refined"
    # a penalty score (>= t_max: refused or incomplete) has no gap to speak of
    gap = (float(tuner_value) / val - 1.0 if 0 < val < objective.t_max_s else math.nan)
    return VerifiedOptimum(par, val, float(tuner_value), min(s_val, t_val), gap, n_eval, who,
                           residual)
