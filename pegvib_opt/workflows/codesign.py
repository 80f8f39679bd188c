"""Workflow of ``make study-codesign``: chamfer, vibration and hole placement as one
design problem (issue 11) -> ``results/codesign/``.

1. the IPOPT placement of every α of the lattice (joblib, cached);
2. NSGA-II over (α, w, k, θ) with ω in closed form, on the journal ``optuna.journal``
   in the output folder (rerun = resume);
3. the Pareto front (``pareto_front.csv``), all trials (``trials.csv``), the knee
   designs spelled out (``knee_designs.csv``), the paper's design (``paper_design.csv``);
4. the verification: an independent search of the same space with the same evaluation
   (``verification.csv``: every front point, the best verification design dominating
   it and the margin; ``hypervolume.csv``; ``verification_front.csv``);
5. the chapter-4 bench for the paper's design and the knee designs (``bench.csv``);
6. figures (2-D and pairwise, paper's design marked), the impact's sensitivity to the
   pairing of contact side and hole velocity (``impact_sensitivity.csv``) and the claims.
An empty feasible set writes ``pareto_front.csv`` with no rows and says so in the claims.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._figures import save_figure
from .._tables import blank_non_finite, write_csv
from ..codesign.bench import bench_design
from ..codesign.law import law_comparison, law_summary, other_law
from ..codesign.plots import plot_front_2d, plot_front_pairwise
from ..codesign.problem import CoDesignProblem, Design, DesignResult, evaluate_design
from ..codesign.report import (
    claims_table,
    describe_design,
    moving_placement_rows,
    sensitivity_rows,
)
from ..codesign.solve import (
    SolverSettings,
    front_of,
    knee_designs,
    optimise_codesign,
    placement_table,
)
from ..codesign.verify import (
    VerifySettings,
    dominance_table,
    evaluate_points,
    hypervolumes,
    verification_points,
)
from ..impact.scara import scara_impact_model
from ..runs.provenance import Provenance, write_provenance
from ..schemas import codesign as _schema
from ..schemas import study_defaults
from ..units import DEG

__all__ = ["run", "main", "DEFAULT_CONFIG", "problem_from_config", "paper_design_from_config"]

DEFAULT_CONFIG: dict[str, Any] = study_defaults("codesign")
"""Every default (from the schema, the single source)."""


def _merge(cfg: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    return _schema.complete(cfg)


def problem_from_config(cfg: Mapping[str, Any]) -> CoDesignProblem:
    """The design problem of a (merged or partial) study file."""
    return _schema.problem(_merge(cfg))


_TIME_COLUMNS = ("p95_engagement_time_s", "mean_engagement_time_s", "median_engagement_time_s",
                 "worst_engagement_time_s") + tuple(
    f"{s}_engagement_time_upper_s" for s in ("p95", "mean", "median", "worst"))


def csv_form(df: pd.DataFrame) -> pd.DataFrame:
    """A design table as written to CSV: an ``inf`` engagement time ("not covered" within
    t_max) becomes an empty cell beside a boolean ``<quantity>_covered``; an ``inf`` Eq 3.10
    limit (no natural frequency given) an empty cell beside ``omega_limit_resonance_given``;
    the lower end of the worst-case bracket is empty when it is unbounded (some offset of U
    never engaged). The Python results keep ``inf``."""
    out = df
    if "worst_engagement_time_lower_s" in out:
        out = blank_non_finite(out, "worst_engagement_time_lower_s")
    for c in _TIME_COLUMNS:
        if c in out:
            out = blank_non_finite(out, c, c[:-2] + "_covered", beside=True)
    c = "omega_limit_resonance_eq3_10_rad_s"
    if c in out:
        out = blank_non_finite(out, c, "omega_limit_resonance_given", beside=True)
    return out.copy() if out is df else out


def settings_from_config(cfg: Mapping[str, Any]) -> SolverSettings:
    return _schema.solver_settings(_merge(cfg))


def paper_design_from_config(cfg: Mapping[str, Any]) -> Design:
    return _schema.paper_design(_merge(cfg))


def verify_settings_from_config(cfg: Mapping[str, Any]) -> VerifySettings:
    return _schema.verify_settings(_merge(cfg))


def _verification(problem, table, vs, n_jobs, memory):
    pts = verification_points(problem, [a for a, p in table.items() if p is not None], vs)
    return evaluate_points(problem, table, pts, n_jobs=n_jobs, memory=memory)


_BENCH_COLUMNS = ("alpha_deg", "chamfer_width_mm", "chamfer_height_mm", "omega_rad_s", "k",
                  "theta_deg")


def _bench_designs(paper: DesignResult, front: pd.DataFrame, n_knees: int, cols):
    """(label, row) of the paper's design and up to ``n_knees`` knee designs of the front:
    the knee of the three objectives and the knees of the two trade-offs with the time,
    (time, worst Pn) and (time, worst γ) — each the front point nearest the ideal point
    with the objectives scaled to [0, 1] over the front (duplicates dropped)."""
    out = [("paper", paper.to_row())]
    if front.empty or n_knees == 0:
        return out
    F = front[list(cols)].to_numpy(float)
    lo, hi = F.min(axis=0), F.max(axis=0)
    Z = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    seen = set()
    for label, idx in (("knee", [0, 1, 2]), ("knee time-Pn", [0, 1]), ("knee time-gamma", [0, 2])):
        i = int(np.argmin(np.sqrt((Z[:, idx] ** 2).sum(axis=1))))
        if i in seen:
            continue
        seen.add(i)
        out.append((label, front.iloc[i].to_dict()))
        if len(out) > n_knees:
            break
    return out


def _bench_table(problem, designs, b, n_jobs, cache) -> pd.DataFrame:
    rows = []
    for label, r in designs:
        if not b.n_trials:
            break
        res = bench_design(problem, r, n_trials=b.n_trials, seed=b.seed,
                           batch=b.batch, n_jobs=n_jobs, cache_dir=cache)
        rows.append({"design": label, **{c: r[c] for c in _BENCH_COLUMNS},
                     "model_p95_engagement_time_s": r["p95_engagement_time_s"],
                     "model_p95_engagement_time_upper_s": r["p95_engagement_time_upper_s"],
                     "model_worst_Pn_Ns": r["worst_Pn_Ns"],
                     "model_worst_gamma_deg": r["worst_gamma_deg"],
                     "feasible": r["feasible"], **res})
    df = pd.DataFrame(rows)
    if len(df) and "paper" in set(df.design):
        ref = df[df.design == "paper"].iloc[0]
        for c in ("bench_search_time_p95_s", "bench_search_time_median_s",
                  "model_p95_engagement_time_upper_s"):
            df[c[:-2] + "_speedup_vs_paper"] = ref[c] / df[c]
    return df


def run(config: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the co-design study into ``out_dir``; rerunning resumes the Optuna study and
    reuses the cached placements and grid chunks."""
    from ..runs import log
    from ..runs.parallel import DataCache

    t0 = time.perf_counter()
    st = _schema.settings(config)  # the schema's typed settings (frozen)
    cfg, problem, settings, paper, n_jobs = st.cfg, st.problem, st.solver, st.paper, st.n_jobs
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    memory = DataCache(out / ".cache")  # data only (.npz, no pickle), keyed by code + inputs
    log.plan(["placements", "optuna", "paper design", "verification", "bench", "law", "claims"])
    log.stage("placements")
    scara_impact_model().compile()
    cols = list(problem.objective_columns)
    table = placement_table(problem, settings, n_jobs=n_jobs, memory=memory)
    write_csv(pd.DataFrame([{"alpha_deg": a, **({} if p is None else {
        "hole_x_m": p.hole_x_m, "hole_y_m": p.hole_y_m, "elbow": p.elbow,
        "theta4_deg": p.theta4_rad / DEG, "ipopt_worst_objective": p.worst_objective,
        "solve_time_s": p.solve_time_s}), "found": p is not None} for a, p in table.items()]),
        out, "placements")
    log.stage("optuna")
    storage = st.optuna_storage(out)
    res = optimise_codesign(problem, table, settings, storage=storage, progress=progress,
                            n_jobs=n_jobs, memory=memory)
    write_csv(csv_form(res.trials), out, "trials")
    write_csv(csv_form(res.front), out, "pareto_front", markdown=True)
    knees = knee_designs(res.front, cols)
    if not knees.empty:
        knees.insert(1, "description", [describe_design(r, cols) for _, r in knees.iterrows()])
    write_csv(csv_form(knees), out, "knee_designs", markdown=True)
    log.stage("paper design")
    pr = evaluate_design(problem, paper)
    paper_row = pd.DataFrame([{"design": "paper", **pr.to_row()}])
    write_csv(csv_form(paper_row), out, "paper_design", markdown=True)
    log.stage("verification")
    vs = st.verify
    verif = _verification(problem, table, vs, n_jobs, memory)
    vfront = front_of(verif, cols)
    write_csv(csv_form(vfront), out, "verification_front")
    check = dominance_table(res.front, verif, cols, margin_target=vs.margin_target)
    write_csv(csv_form(check), out, "verification", markdown=True)
    hv = hypervolumes(res.front, verif, cols)
    write_csv(pd.DataFrame([{**hv, "n_verification_points": len(verif),
                             "n_verification_feasible": int(verif.feasible.sum())}]),
              out, "hypervolume", markdown=True)
    if not res.empty:
        for name, fn in (("front_2d", plot_front_2d), ("front_pairwise", plot_front_pairwise)):
            fig = fn(res.front, cols, paper=pr.objectives, knees=knees, grid=vfront)
            save_figure(fig, out, name)
    log.stage("bench")
    bdesigns = _bench_designs(pr, res.front, st.bench.n_knees, cols)
    bench = _bench_table(problem, bdesigns, st.bench, n_jobs, str(out / ".cache" / "bench"))
    write_csv(bench, out, "bench", markdown=True)
    sens = sensitivity_rows(problem, pr, knees)
    write_csv(csv_form(sens), out, "impact_sensitivity", markdown=True)
    moving = moving_placement_rows(problem, table, knees)
    write_csv(moving, out, "placement_moving_hole", markdown=True)
    log.stage("law")
    law, law_sum = None, None
    if st.law_n_points and not res.empty:
        law = law_comparison(problem, res.front, bdesigns, n_points=st.law_n_points,
                             polish_nm_evals=st.law_polish_nm_evals, n_jobs=n_jobs,
                             memory=memory, placements=table, settings=settings)
        write_csv(law, out, "law_comparison", markdown=True)
        law_sum = law_summary(law, problem.cond.impact_law, other_law(problem).cond.impact_law)
    log.stage("claims")
    claims = claims_table(problem, res, pr, knees, check, hv=hv, bench=bench, sens=sens,
                          n_verify=len(verif), law=law_sum, moving=moving)
    write_csv(claims, out, "claims", markdown=True)
    wall = time.perf_counter() - t0
    write_provenance(out, Provenance.stamp("study-codesign", cfg | {
        "study_name": res.study_name, "n_trials_complete": len(res.trials)},
        seeds={"optuna": int(settings.seed), "placement": int(settings.seed)}, wall_time_s=wall))
    return {"front": res.front, "trials": res.trials, "knees": knees, "paper": pr,
            "verification": check, "hypervolume": hv, "bench": bench, "claims": claims,
            "empty": res.empty, "wall_time_s": wall}


def check_config(cfg: Mapping[str, Any]) -> None:
    """Every check :func:`run` makes before its work (for ``check-config``)."""
    _schema.settings(cfg)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/codesign.py`` and ``pegvib-opt study-codesign``."""
    from ._entry import study_main

    def summary(res) -> str:
        with pd.option_context("display.width", 200, "display.max_colwidth", 90):
            return res["claims"][["claim", "verdict", "ours"]].to_string(index=False)

    return study_main(
        argv, name="study-codesign",
        description="Co-design of chamfer, vibration and hole placement: Pareto front (Optuna "
                    "NSGA-II + IPOPT), grid check, claims table.",
        default_config="studies/codesign.toml", default_out="results/codesign", run=run,
        summary=summary)
