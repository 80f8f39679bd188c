"""Solvers of the co-design problem: Optuna NSGA-II outside, closed form and IPOPT inside.

Why this split
--------------
The design vector mixes pieces of very different character, and each gets the solver
that fits it:

* **(α, w, k, θ, ω) — Optuna NSGA-II with constraints**, seeded, on a storage. The
  engagement time is a quantile of a first-hit field over U: piecewise smooth at best
  and, as a function of k, rugged (the maps of Figs 3.8–3.11 show narrow valleys), so
  gradients are useless there and a global, derivative-free multi-objective search is
  the right tool. α is sampled on the lattice of the placement table
  (``alpha_step_deg``); w is continuous (``width_step_mm = 0``, sampled as the fraction
  of the widths whose height fits at that α); ω is searched as the fraction u of its
  feasible range (``omega_mode = "range"``, :mod:`.space`): with the hole moving, a
  faster table shortens the search but raises the impact velocity, so ω is a real
  trade-off and not fixed at its upper limit (``"max_feasible"``, the closed form of
  issue 11, is kept as an option). The first trials are seeds (:func:`_seeds`).
* **Placement (x, y, elbow, θ4)** — with the hole at rest the worst case over φ
  depends on θ2 alone (θ1 turns the whole arm, θ4 the axisymmetric peg), so the rest
  min–max of every α of the lattice is a θ2 scan + Brent (:mod:`.placement`,
  :func:`placement_table`; IPOPT, :func:`optimal_placement`, where the θ4 invariance
  fails); with the hole *moving* θ1 matters, and every design turns its α's rest
  placement about the base axis for its own table velocities
  (:mod:`.moving_placement`); the polish, α continuous, uses the nearest α's.
* **Sample — Sobol points** of the same space beside NSGA-II (:func:`sample_stage`).
* **Polish — Nelder–Mead per front point** (:mod:`.polish`): every front point is a
  point of a surface, so each gets a local refinement of the achievement function
  towards designs that dominate it, then the bounds it is near are made active.

The front is the non-dominated set of the feasible trials of both stages; when no trial is feasible,
:class:`CoDesignRun` says so (``empty``) and its front is empty — never a front of
infeasible points.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd

from ..errors import ModelError, ParameterError
from ..runs.optuna_storage import recover_interrupted
from ..units import DEG, MM
from .pareto import front_of, pareto_mask
from .placement import optimal_placement
from .problem import CONSTRAINT_NAMES, FEASIBILITY_TOL, CoDesignProblem, evaluate_design
from .search_space import (  # noqa: F401  (re-exported: their home before issue 18)
    Placement,
    SolverSettings,
    _lattice,
    alpha_lattice_deg,
    design_from_search,
)

__all__ = [
    "Placement",
    "SolverSettings",
    "CoDesignRun",
    "alpha_lattice_deg",
    "optimal_placement",
    "placement_table",
    "design_from_search",
    "CoDesignObjective",
    "optimise_codesign",
    "pareto_mask",
    "front_of",
    "knee_designs",
    "problem_digest",
]


def _placement_or_none(problem, alpha_deg, settings):
    """A pure function of its arguments (for joblib): the placement, or None when IPOPT
    finds none (then every design with this α is infeasible)."""
    try:
        return optimal_placement(problem, alpha_deg * DEG, settings)
    except ModelError:
        return None


def placement_table(problem: CoDesignProblem, settings: SolverSettings, *, n_jobs: int = 1,
                    memory=None) -> dict[float, Placement | None]:
    """The rest placement of every α of the lattice (:func:`.placement.rest_placement`:
    a θ2 scan and Brent refinement, IPOPT only where the θ4 invariance fails), keyed by α
    in degrees (rounded to 1e-9), the lattice in ``n_jobs`` chunks (joblib), each cached
    on disk in ``memory`` (a :class:`pegvib_opt.runs.parallel.DataCache`: data only, keyed
    by every argument and the code hash)."""
    from joblib import Parallel, delayed

    from .placement import rest_placements

    alphas = [float(a) for a in alpha_lattice_deg(problem, settings)]
    fn = memory.cache(rest_placements) if memory is not None else rest_placements
    # only what the placement depends on keys the cache (a new trial budget reuses it)
    key = SolverSettings(seed=settings.seed, placement_objective=settings.placement_objective,
                         placement_n_phi=settings.placement_n_phi,
                         placement_n_starts=settings.placement_n_starts)
    n = max(1, min(int(n_jobs), len(alphas)))
    chunks = [tuple(alphas[i::n]) for i in range(n)]
    parts = Parallel(n_jobs=n)(delayed(fn)(problem, key, c) for c in chunks)
    out = {round(a, 9): p for c, part in zip(chunks, parts, strict=True)
           for a, p in zip(c, part, strict=True)}
    return {round(a, 9): out[round(a, 9)] for a in alphas}


_PENALTY = {"Pn": 10.0, "gamma": 180.0}


class CoDesignObjective:
    """Optuna objective over (α, w, k, θ[, ω]): three objectives, the constraints through
    ``trial.set_constraint`` (``g − FEASIBILITY_TOL``, feasible when all ≤ 0; NSGA-II
    reads them) and the whole evaluated row in the user attribute ``row``. An empty ω range or a missing placement is
    evaluated at the robot's minimum ω / marked infeasible, never raised."""

    def __init__(self, problem: CoDesignProblem, placements: Mapping[float, Placement | None],
                 settings: SolverSettings):
        self.problem, self.placements, self.settings = problem, placements, settings
        lo = round(problem.alpha_range_rad[0] / DEG, 9)
        self.alpha = (lo, float(alpha_lattice_deg(problem, settings)[-1]))
        wl, wh = (round(w / MM, 9) for w in problem.chamfer_width_range_m)
        self.width = (wl, float(_lattice("width_step_mm", wl, wh, settings.width_step_mm)[-1])
                      if settings.width_step_mm > 0 else wh)

    def __call__(self, trial) -> tuple[float, float, float]:
        p, s = self.problem, self.settings
        a = trial.suggest_float("alpha_deg", *self.alpha, step=s.alpha_step_deg)
        if s.omega_mode == "range" and s.width_step_mm == 0:
            # w as the fraction of the widths whose height h = w tan α fits at this α
            # (continuous; the widest chamfer, a boundary, is s = 1)
            from .polish import polish_widths

            wl, wh = polish_widths(p, s, a)
            sw = trial.suggest_float("width_fraction", 0.0, 1.0)
            return self._range_point(trial, a, wl + sw * max(wh - wl, 0.0))
        w = trial.suggest_float("chamfer_width_mm", *self.width,
                                step=s.width_step_mm if s.width_step_mm > 0 else None)
        if s.omega_mode == "range":
            return self._range_point(trial, a, w)
        k = trial.suggest_float("k", *p.k_range)
        th = trial.suggest_float("theta_deg", *(t / DEG for t in p.theta_range_rad))
        om = trial.suggest_float("omega_rad_s", *p.omega_range_rad_s) \
            if s.omega_mode == "search" else None
        pl = self.placements.get(round(a, 9))
        if pl is None:
            for name in CONSTRAINT_NAMES:
                trial.set_constraint(name, 1.0)
            trial.set_user_attr("row", {"feasible": False,
                                        "violations": "no placement found by IPOPT"})
            return p.t_max_s, _PENALTY["Pn"], _PENALTY["gamma"]
        d = design_from_search(p, pl, alpha_deg=a, chamfer_width_mm=w, k=k, theta_deg=th,
                               omega_rad_s=om)
        try:
            r = evaluate_design(p, d)
        except ParameterError:  # empty ω range: evaluate at the robot minimum (infeasible)
            r = evaluate_design(p, replace(d, omega_rad_s=p.omega_range_rad_s[0]))
        for name, g in r.constraints:
            trial.set_constraint(name, float(g) - FEASIBILITY_TOL)
        trial.set_user_attr("row", r.to_row())
        t, pn, g = r.objectives
        return (min(t, p.t_max_s) if math.isfinite(t) else p.t_max_s,
                pn if math.isfinite(pn) else _PENALTY["Pn"],
                g if math.isfinite(g) else _PENALTY["gamma"])


    def _range_point(self, trial, a, w):
        k, th, u = self._range_params(trial)
        return self.record(trial, _range_result(self.problem, self.placements.get(round(a, 9)),
                                                (a, w, k, th, u)))

    def _range_params(self, trial):
        p = self.problem
        k = trial.suggest_float("k", *p.k_range)
        th = trial.suggest_float("theta_deg", *(t / DEG for t in p.theta_range_rad))
        u = trial.suggest_float("omega_u", 0.0, 1.0)
        return k, th, u

    @property
    def batched(self) -> bool:
        """Whether the trials can be asked in batches and evaluated elsewhere
        (:meth:`suggest` / :func:`_range_results` / :meth:`record`): the default space."""
        return self.settings.omega_mode == "range" and self.settings.width_step_mm == 0

    def suggest(self, trial) -> tuple[float, float, float, float, float]:
        """The point (α deg, w mm, k, θ deg, u) of an asked trial (default space only)."""
        from .polish import polish_widths

        a = trial.suggest_float("alpha_deg", *self.alpha, step=self.settings.alpha_step_deg)
        wl, wh = polish_widths(self.problem, self.settings, a)
        sw = trial.suggest_float("width_fraction", 0.0, 1.0)
        return (a, wl + sw * max(wh - wl, 0.0)) + self._range_params(trial)

    def record(self, trial, res) -> tuple[float, float, float]:
        """Constraints and row of an evaluated point (:func:`_range_result`) on the trial;
        the objective values."""
        cons, row, vals = res
        for name, g in cons:
            trial.set_constraint(name, g)
        trial.set_user_attr("row", row)
        return vals


def _range_result(problem, placement, point):
    """(constraints, row, objective values) of one point (α, w, k, θ, u) of the default
    space — pure, small and picklable (for the batched NSGA-II)."""
    from .space import evaluate_point, objective_values, point_row

    a, w, k, th, u = point
    r = evaluate_point(problem, placement, alpha_deg=a, chamfer_width_mm=w, k=k, theta_deg=th,
                       u=u)
    cons = ([(name, 1.0) for name in CONSTRAINT_NAMES] if r is None else
            [(name, float(g) - FEASIBILITY_TOL) for name, g in r.constraints])
    row = {k_: v for k_, v in point_row(problem, r, "nsga2").items() if k_ != "stage"}
    return cons, row, objective_values(problem, r)


def _range_results(problem, placements, points) -> list:
    """:func:`_range_result` of a chunk of points (one joblib task)."""
    return [_range_result(problem, placements.get(round(pt[0], 9)), pt) for pt in points]


def _optimize_batched(study, objective: CoDesignObjective, n: int, n_jobs: int, bar) -> None:
    """``n`` more trials, asked one generation (``population_size``) at a time, the
    generation evaluated on ``n_jobs`` processes, then told in order — the same sampler
    calls in the same order as one process, so the result does not depend on ``n_jobs``."""
    from joblib import Parallel, delayed

    pop = objective.settings.population_size
    with Parallel(n_jobs=n_jobs) as par:
        while n > 0:
            trials = [study.ask() for _ in range(min(n, pop))]
            pts = [objective.suggest(t) for t in trials]
            need = {round(pt[0], 9) for pt in pts}
            sub = {a: objective.placements.get(a) for a in need}
            m = max(1, min(n_jobs, len(pts)))
            size = -(-len(pts) // m)
            parts = par(delayed(_range_results)(objective.problem, sub, pts[i:i + size])
                        for i in range(0, len(pts), size))
            for t, res in zip(trials, [r for part in parts for r in part], strict=True):
                study.tell(t, objective.record(t, res))
            bar.update(len(trials))
            n -= len(trials)


def _seeds(problem: CoDesignProblem, settings: SolverSettings) -> list[dict]:
    """The first trials: the paper's design and, with ``omega_mode = "range"`` and a
    continuous width, prior knowledge for every α of the lattice — the widest chamfer
    that fits (the time falls with w), θ = 0 and the paper's k = 1.1 and the best k of
    Figs 3.9–3.10, 0.81 and 1.19 (those inside ``k_range``), at ω fractions u = 0, 1/3,
    2/3, 1."""
    pa = {"alpha_deg": 45.0, "chamfer_width_mm": 2.2, "k": 1.1, "theta_deg": 0.0}
    if settings.omega_mode == "search":
        return [{**pa, "omega_rad_s": 4.0}]
    if settings.omega_mode != "range":
        return [pa]
    if settings.width_step_mm > 0:
        return [{**pa, "omega_u": 1.0}]
    from .polish import polish_widths

    out = []
    alphas = alpha_lattice_deg(problem, settings)
    wl, wh = polish_widths(problem, settings, 45.0)
    if np.isclose(alphas, 45.0).any() and wh > wl and wl <= 2.2 <= wh \
            and problem.k_range[0] <= 1.1 <= problem.k_range[1]:
        out.append({"alpha_deg": 45.0, "width_fraction": (2.2 - wl) / (wh - wl), "k": 1.1,
                    "theta_deg": 0.0, "omega_u": 1.0})
    t0, t1 = (t / DEG for t in problem.theta_range_rad)
    t0 = 0.0 if t0 <= 0.0 <= t1 else t0
    ks = [k for k in (0.81, 1.1, 1.19) if problem.k_range[0] <= k <= problem.k_range[1]]
    for a in alphas:
        for k in ks:
            for u in (0.0, 1 / 3, 2 / 3, 1.0):
                out.append({"alpha_deg": float(a), "width_fraction": 1.0, "k": k,
                            "theta_deg": t0, "omega_u": u})
    return out


def problem_digest(problem: CoDesignProblem, settings: SolverSettings) -> str:
    """A short hash of everything that defines the trials (not the trial budgets) and of
    the package's code (:func:`pegvib_opt.identity.code_hash`), so a study in a storage is
    never resumed with a different problem or after a code edit."""
    from ..runs.identity import code_hash

    d = {"problem": asdict(problem), "settings": {k: v for k, v in asdict(settings).items()
                                                  if not k.startswith("polish") and k != "n_trials"},
         "code": code_hash()}
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:12]


def _storage(storage):
    import optuna

    if storage is None:
        return optuna.storages.InMemoryStorage()
    if isinstance(storage, str) and "://" in storage:
        return optuna.storages.get_storage(storage)
    from optuna.storages.journal import JournalFileBackend

    return optuna.storages.JournalStorage(JournalFileBackend(str(storage)))


@dataclass(frozen=True)
class CoDesignRun:
    """Every completed trial (``trials``, one row each, feasible or not), the
    non-dominated feasible ones (``front``), ``empty`` when no trial is feasible."""

    study_name: str
    trials: pd.DataFrame = field(repr=False)
    front: pd.DataFrame = field(repr=False)
    n_feasible: int
    empty: bool


def optimise_codesign(problem: CoDesignProblem, placements: Mapping[float, Placement | None],
                      settings: SolverSettings = SolverSettings(), *, storage=None,
                      study_name: str | None = None, progress: bool = False, n_jobs: int = 1,
                      memory=None) -> CoDesignRun:
    """NSGA-II over (α, w, k, θ[, ω]) with constraints, seeded, on ``storage`` (a journal
    file path, an Optuna URL such as ``sqlite:///f.db``, or None for memory). The study is
    created or loaded by name (default: from :func:`problem_digest` and the seed) and run
    until it holds ``settings.n_trials`` completed trials, so rerunning resumes it. The
    sampler seed is ``seed`` + completed trials, so a resumed run is reproducible too.
    Then the per-α polish (:mod:`.polish`) on ``n_jobs`` processes, each α's result cached
    in ``memory`` (a :class:`pegvib_opt.runs.parallel.DataCache`), so it resumes too."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    name = study_name or f"codesign-{problem_digest(problem, settings)}-seed{settings.seed}"
    st = _storage(storage)
    probe = optuna.create_study(study_name=name, storage=st, directions=["minimize"] * 3,
                                load_if_exists=True)
    recover_interrupted(probe)
    done = len(probe.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    if done == 0 and settings.enqueue_paper and not probe.get_trials(deepcopy=False):
        for pa in _seeds(problem, settings):
            probe.enqueue_trial(pa)
    sampler = optuna.samplers.NSGAIISampler(population_size=settings.population_size,
                                            seed=int(settings.seed) + done)
    study = optuna.load_study(study_name=name, storage=st, sampler=sampler)
    obj = CoDesignObjective(problem, placements, settings)
    if settings.n_trials > done:
        from ..runs.log import task

        # counted in the study's one display (a readable name, not the stored one)
        with task(settings.n_trials, "optuna NSGA-II", show=progress, initial=done) as bar:
            if obj.batched:
                _optimize_batched(study, obj, settings.n_trials - done, n_jobs, bar)
            else:
                study.optimize(obj, n_trials=settings.n_trials - done, gc_after_trial=False,
                               callbacks=[lambda _s, _t: bar.update(1)])
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    rows = [{"stage": "nsga2", "trial": t.number, **t.user_attrs.get("row", {})}
            for t in complete]
    if settings.n_sample and obj.batched:
        rows += sample_stage(problem, placements, settings, n_jobs=n_jobs, memory=memory)
    if settings.polish_trials:
        from .polish import polish_all

        rows += polish_all(problem, placements, settings, rows, n_jobs=n_jobs, memory=memory)
    trials = pd.DataFrame(rows)
    if "feasible" not in trials:
        trials["feasible"] = False
    trials["feasible"] = trials["feasible"].fillna(False).astype(bool)
    front = front_of(trials, problem.objective_columns)
    n_feas = int(trials["feasible"].sum())
    return CoDesignRun(name, trials, front, n_feas, n_feas == 0)


_SAMPLE_SEED_OFFSET = 7919  # the sample's Sobol seed: settings.seed + this (not the verification's)
_SAMPLE_U = (0.15, 0.45, 0.8)


def sample_stage(problem: CoDesignProblem, placements, settings: SolverSettings, *,
                 n_jobs: int = 1, memory=None) -> list[dict]:
    """A space-filling stage of the optimiser beside NSGA-II: ``n_sample`` scrambled-Sobol
    points of the default space (α on the lattice, width fraction, k, θ, u; seed
    ``seed + 7919``, so never the verification's points), each evaluated with the rest
    placement of its α (turned for its velocities). NSGA-II's population concentrates
    where its first generations were good; the engagement time is rugged in k and u,
    and basins it never visited (e.g. k ≈ 0.8 at steep chamfers) are reached here and
    then refined by the polish. Besides, a structured grid: at every α the widest
    chamfer, θ at its lower end, every k of the polish's multi-start set
    (:func:`~.polish.k_scan_fractions`) and ω fractions 0.15, 0.45, 0.8 (disjoint from the
    verification grid's 0, 0.5, 1). Rows with ``stage = "sample"``."""
    from joblib import Parallel, delayed
    from scipy.stats import qmc

    from .polish import polish_widths

    alphas = [float(a) for a in alpha_lattice_deg(problem, settings)]
    kl, kh = problem.k_range
    tl, th = (t / DEG for t in problem.theta_range_rad)
    X = qmc.Sobol(5, seed=int(settings.seed) + _SAMPLE_SEED_OFFSET).random(int(settings.n_sample))
    pts = []
    for x in X:
        a = alphas[min(int(x[0] * len(alphas)), len(alphas) - 1)]
        wl, wh = polish_widths(problem, settings, a)
        pts.append((a, wl + x[1] * max(wh - wl, 0.0), kl + x[2] * (kh - kl),
                    tl + x[3] * (th - tl), float(x[4])))
    # the structured part: at every α the widest chamfer and θ at its lower end (bounds
    # the front often sits on) × the polish's k multi-start set (an even grid and every
    # p/q with q <= 6: the valleys of the time over k) × three ω fractions (0.15, 0.45,
    # 0.8: never the verification grid's 0, 0.5, 1, so the two stay disjoint)
    from .polish import k_scan_fractions

    for a in alphas:
        wl, wh = polish_widths(problem, settings, a)
        for zk in k_scan_fractions(kl, kh, settings.polish_k_scan):
            for u in _SAMPLE_U:
                pts.append((a, wh if wh >= wl else wl, kl + zk * (kh - kl), tl, u))
    fn = memory.cache(_sample_rows) if memory is not None else _sample_rows
    chunk = 64
    parts = Parallel(n_jobs=n_jobs)(
        delayed(fn)(problem, {round(a, 9): placements.get(round(a, 9))
                              for a in {p[0] for p in pts[i:i + chunk]}}, pts[i:i + chunk])
        for i in range(0, len(pts), chunk))
    return [r for part in parts for r in part]


def _sample_rows(problem, placements, points) -> list[dict]:
    return [{"stage": "sample", **row} for _, row, _ in _range_results(problem, placements, points)]


def knee_designs(front: pd.DataFrame, columns) -> pd.DataFrame:
    """The knee — the front point closest (Euclidean) to the ideal point after scaling
    each objective to [0, 1] over the front — and the best point of each objective.
    Column ``role`` says which; ``distance_to_ideal`` is the scaled distance."""
    cols = list(columns)
    if front.empty:
        return front.assign(role=[], distance_to_ideal=[])
    F = front[cols].to_numpy(float)
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    dist = np.sqrt((((F - lo) / span) ** 2).sum(axis=1))
    picks = [("knee", int(np.argmin(dist)))] + [(f"best {c}", int(np.argmin(F[:, j])))
                                                for j, c in enumerate(cols)]
    out = []
    for role, i in picks:
        out.append(front.iloc[[i]].assign(role=role, distance_to_ideal=dist[i]))
    df = pd.concat(out, ignore_index=True)
    return df[["role", "distance_to_ideal"] + [c for c in df.columns
                                                if c not in ("role", "distance_to_ideal")]]
