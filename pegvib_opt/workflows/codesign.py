"""Workflow of ``make study-codesign``: chamfer, vibration and hole placement as one
design problem (issue 11) -> ``results/codesign/``.

1. the IPOPT placement of every α of the lattice (joblib, cached);
2. NSGA-II over (α, w, k, θ) with ω in closed form, on the journal ``optuna.journal``
   in the output folder (rerun = resume);
3. the Pareto front (``pareto_front.csv``), all trials (``trials.csv``), the knee
   designs spelled out (``knee_designs.csv``), the paper's design (``paper_design.csv``);
4. the exhaustive check on a coarser grid (``grid_check.csv``, ``grid_front.csv``);
5. figures (2-D and pairwise, paper's design marked) and the claims table.
An empty feasible set writes ``pareto_front.csv`` with no rows and says so in the claims.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import _validate as _v
from .._figures import save_figure
from .._tables import blank_non_finite, write_csv
from ..codesign.check import dominance_check, grid_front, impact_grid_chunk, search_grid_chunk
from ..codesign.plots import plot_front_2d, plot_front_pairwise
from ..codesign.problem import CoDesignProblem, Design, evaluate_design
from ..codesign.report import claims_table, describe_design
from ..codesign.solve import SolverSettings, knee_designs, optimise_codesign, placement_table
from ..errors import ParameterError
from ..geometry import Uncertainty
from ..impact.placement import ImpactConditions
from ..impact.scara import ScaraParameters, scara_impact_model
from ..runs.provenance import Provenance, write_provenance
from ..schemas import load_study_config, study_defaults
from ..schemas._base import grid_axis as axis
from ..units import DEG, MM

__all__ = ["run", "main", "DEFAULT_CONFIG", "problem_from_config", "paper_design_from_config"]

DEFAULT_CONFIG: dict[str, Any] = study_defaults("codesign")
"""Every default (from the schema, the single source)."""


def _pair(name, v) -> tuple[float, float]:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ParameterError(f"{name} must be [low, high] (got {v!r})")
    return float(_v.finite(f"{name}[0]", v[0])), float(_v.finite(f"{name}[1]", v[1]))


def _axis(name, spec) -> np.ndarray:
    return axis(name, spec, max_points=1000, allow_scalar=False, decimals=9)


def _merge(cfg: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The whole file validated through its schema (pegvib_opt/schemas/codesign.py), every
    default filled in; robot overrides checked against ScaraParameters."""
    out = load_study_config("codesign", cfg)
    ScaraParameters().replace(**out["robot"])
    return out


def problem_from_config(cfg: Mapping[str, Any]) -> CoDesignProblem:
    """The design problem of a (merged or partial) study file."""
    c = _merge(cfg)
    pa, se, im, pl = c["parts"], c["search"], c["impact"], c["placement"]
    a = _pair("parts.alpha_deg", pa["alpha_deg"])
    w = _pair("parts.chamfer_width_mm", pa["chamfer_width_mm"])
    cond = ImpactConditions(e=im["e"], mu=im["mu"], mu_prime=im["mu_prime"], dx_m=im["dx_m"],
                            dy_m=im["dy_m"], insertion_speed_m_s=im["insertion_speed_m_s"],
                            params=ScaraParameters().replace(**c["robot"]),
                            allow_energy_gain=im["allow_energy_gain"])
    return CoDesignProblem(
        hole_radius_m=_v.positive("parts.hole_radius_mm", pa["hole_radius_mm"]) * MM,
        peg_radius_m=_v.positive("parts.peg_radius_mm", pa["peg_radius_mm"]) * MM,
        alpha_range_rad=(a[0] * DEG, a[1] * DEG), chamfer_width_range_m=(w[0] * MM, w[1] * MM),
        chamfer_height_max_m=_v.positive("parts.chamfer_height_max_mm",
                                         pa["chamfer_height_max_mm"]) * MM,
        uncertainty=Uncertainty.symmetric_mm(se["uncertainty_half_mm"]),
        k_range=_pair("search.k", se["k"]),
        theta_range_rad=tuple(x * DEG for x in _pair("search.theta_deg", se["theta_deg"])),
        omega_range_rad_s=_pair("search.omega_rad_s", se["omega_rad_s"]),
        omega_fraction=se["omega_fraction"], delay_s=se["delay_s"],
        natural_frequency_rad_s=se["natural_frequency_rad_s"], t_max_s=se["t_max_s"],
        resolution_div=se["resolution_div"], safety_factor=se["safety_factor"],
        statistic=se["statistic"], cond=cond,
        phi_nominal_rad=_v.finite("impact.phi_nominal_deg", im["phi_nominal_deg"]) * DEG,
        n_phi=im["n_phi"], gamma_escape_rad=_v.finite("impact.gamma_escape_deg",
                                                      im["gamma_escape_deg"]) * DEG,
        x_range_m=_pair("placement.x_range_m", pl["x_range_m"]),
        y_range_m=_pair("placement.y_range_m", pl["y_range_m"]),
        theta2_min_deg=pl["theta2_min_deg"])


_TIME_COLUMNS = ("p95_engagement_time_s", "mean_engagement_time_s", "median_engagement_time_s",
                 "worst_engagement_time_s")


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
    c = _merge(cfg)
    o, pl = c["optuna"], c["placement"]
    return SolverSettings(n_trials=o["n_trials"], population_size=o["population_size"],
                          seed=o["seed"], alpha_step_deg=o["alpha_step_deg"],
                          width_step_mm=o["width_step_mm"], omega_mode=o["omega_mode"],
                          placement_objective=pl["objective"], placement_n_phi=pl["n_phi"],
                          placement_n_starts=pl["n_starts"], polish_trials=o["polish_trials"],
                          polish_restarts=o["polish_restarts"], polish_nm_evals=o["polish_nm_evals"])


def paper_design_from_config(cfg: Mapping[str, Any]) -> Design:
    p = _merge(cfg)["paper"]
    return Design.from_units(**p)


def _grid(cfg, problem, out: Path, n_jobs: int, memory):
    from joblib import Parallel, delayed

    g = cfg["grid"]
    alphas = _axis("grid.alpha_deg", g["alpha_deg"])
    widths = _axis("grid.chamfer_width_mm", g["chamfer_width_mm"])
    ks = _axis("grid.k", g["k"])
    ths = _axis("grid.theta_deg", g["theta_deg"])
    sfn, ifn = memory.cache(search_grid_chunk), memory.cache(impact_grid_chunk)
    search = pd.concat(Parallel(n_jobs=n_jobs)(delayed(sfn)(problem, float(w), alphas, ks, ths)
                                               for w in widths), ignore_index=True)
    impact = pd.concat(Parallel(n_jobs=n_jobs)(delayed(ifn)(problem, float(a), n_xy=g["n_xy"],
                                                            n_theta4=g["n_theta4"])
                                               for a in alphas), ignore_index=True)
    return (search, impact, (float(g["rtol"]), float(g["tie_rtol"])),
            int(len(alphas) * len(widths) * len(ks) * len(ths)))


def run(config: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the co-design study into ``out_dir``; rerunning resumes the Optuna study and
    reuses the cached placements and grid chunks."""
    from joblib import Memory

    t0 = time.perf_counter()
    cfg = _merge(config)
    problem = problem_from_config(cfg)
    settings = settings_from_config(cfg)
    paper = paper_design_from_config(cfg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n_jobs = _v.positive_int("run.n_jobs", cfg["run"]["n_jobs"])
    memory = Memory(location=str(out / ".cache"), verbose=0)
    scara_impact_model().compile()
    cols = list(problem.objective_columns)
    table = placement_table(problem, settings, n_jobs=n_jobs, memory=memory)
    write_csv(pd.DataFrame([{"alpha_deg": a, **({} if p is None else {
        "hole_x_m": p.hole_x_m, "hole_y_m": p.hole_y_m, "elbow": p.elbow,
        "theta4_deg": p.theta4_rad / DEG, "ipopt_worst_objective": p.worst_objective,
        "solve_time_s": p.solve_time_s}), "found": p is not None} for a, p in table.items()]),
        out, "placements")
    storage = cfg["optuna"]["storage"] or str((out / "optuna.journal").resolve())
    res = optimise_codesign(problem, table, settings, storage=storage, progress=progress,
                            n_jobs=n_jobs, memory=memory)
    write_csv(csv_form(res.trials), out, "trials")
    write_csv(csv_form(res.front), out, "pareto_front", markdown=True)
    knees = knee_designs(res.front, cols)
    if not knees.empty:
        knees.insert(1, "description", [describe_design(r, cols) for _, r in knees.iterrows()])
    write_csv(csv_form(knees), out, "knee_designs", markdown=True)
    pr = evaluate_design(problem, paper)
    paper_row = pd.DataFrame([{"design": "paper", **pr.to_row()}])
    write_csv(csv_form(paper_row), out, "paper_design", markdown=True)
    search, impact, rtol, n_grid = _grid(cfg, problem, out, n_jobs, memory)
    gfront = grid_front(search, impact, cols)
    write_csv(gfront, out, "grid_front")
    check = dominance_check(res.front, cols, search, impact, rtol=rtol[0], tie_rtol=rtol[1])
    write_csv(check, out, "grid_check", markdown=True)
    if not res.empty:
        for name, fn in (("front_2d", plot_front_2d), ("front_pairwise", plot_front_pairwise)):
            fig = fn(res.front, cols, paper=pr.objectives, knees=knees, grid=gfront)
            save_figure(fig, out, name)
    claims = claims_table(problem, res, pr, knees, check, n_grid=n_grid)
    write_csv(claims, out, "claims", markdown=True)
    wall = time.perf_counter() - t0
    write_provenance(out, Provenance.stamp("study-codesign", cfg | {
        "study_name": res.study_name, "n_trials_complete": len(res.trials)},
        seeds={"optuna": int(settings.seed), "placement": int(settings.seed)}, wall_time_s=wall))
    return {"front": res.front, "trials": res.trials, "knees": knees, "paper": pr,
            "grid_check": check, "claims": claims, "empty": res.empty, "wall_time_s": wall}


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
