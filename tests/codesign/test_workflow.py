"""The co-design study end to end on a reduced configuration (slow: IPOPT placements)."""

import json
import math

import pandas as pd
import pytest

from pegvib_opt.claims import COLUMNS, VERDICTS
from pegvib_opt.codesign import Design, evaluate_design
from pegvib_opt.workflows.codesign import problem_from_config, run

from ..output_checks import assert_outputs_publishable

CFG = {
    "parts": {"alpha_deg": [70.0, 75.0]},
    "impact": {"n_phi": 24},
    "optuna": {"n_trials": 24, "population_size": 8, "polish_trials": 3, "polish_restarts": 1,
               "polish_nm_evals": 5, "seed": 3, "alpha_step_deg": 5.0, "n_sample": 8,
               "polish_k_scan": 3},
    "placement": {"n_starts": 1},
    "verify": {"grid_width_levels": 2, "grid_k": [1.0], "grid_u": [0.0, 1.0], "n_sobol": 8,
               "n_random_placement": 4},
    "bench": {"n_trials": 4, "n_knees": 1, "batch": 2},
    "law": {"n_points": 2, "polish_nm_evals": 2},
    "run": {"n_jobs": 1},
}


@pytest.mark.slow
def test_study_outputs_resume_and_reevaluation(tmp_path):
    res = run(CFG, tmp_path, progress=False)
    for stem in ("pareto_front", "trials", "knee_designs", "paper_design", "verification",
                 "verification_front", "hypervolume", "bench", "impact_sensitivity", "claims",
                 "placements", "law_comparison", "placement_moving_hole"):
        assert (tmp_path / f"{stem}.csv").is_file(), stem
    for fig in ("front_2d", "front_pairwise"):
        assert (tmp_path / f"{fig}.png").is_file() and (tmp_path / f"{fig}.pdf").is_file()
    assert (tmp_path / "optuna.journal").is_file()
    front = pd.read_csv(tmp_path / "pareto_front.csv")
    assert len(front) >= 1 and front.feasible.all()
    # every front row re-evaluated from its variables in the CSV gives the same objectives
    problem = problem_from_config(CFG)
    for r in front.itertuples():
        d = Design.from_units(alpha_deg=r.alpha_deg, chamfer_width_mm=r.chamfer_width_mm,
                              omega_rad_s=r.omega_rad_s, k=r.k, theta_deg=r.theta_deg,
                              hole_x_m=r.hole_x_m, hole_y_m=r.hole_y_m, elbow=int(r.elbow),
                              theta4_deg=r.theta4_deg)
        obj = evaluate_design(problem, d).objectives
        for v, c in zip(obj, problem.objective_columns, strict=True):
            assert v == pytest.approx(getattr(r, c), rel=1e-9), c
    claims = pd.read_csv(tmp_path / "claims.csv", keep_default_na=False)  # "n/a" is a verdict
    assert list(claims.columns) == list(COLUMNS)
    assert claims.claim.str.contains("Pareto-optimal").any()
    ver = pd.read_csv(tmp_path / "verification.csv")
    assert len(ver) == len(front) and (ver.margin_rel >= 0).all()
    bench = pd.read_csv(tmp_path / "bench.csv")
    assert list(bench.design) == ["paper", "knee"] and (bench.bench_n_trials == 4).all()
    assert set(claims.verdict) <= set(VERDICTS)
    law = pd.read_csv(tmp_path / "law_comparison.csv")
    assert {"worst_Pn_Ns_paper", "worst_Pn_Ns_stronge", "feasible_stronge"} <= set(law.columns)
    assert claims.claim.str.contains("under stronge's law").any()
    assert "sample" in set(res["trials"].stage)
    assert_outputs_publishable(tmp_path)
    prov = json.loads((tmp_path / "provenance.json").read_text())
    n1 = prov["parameters"]["n_trials_complete"]
    # resume: the same file again adds no trials; a larger budget adds only the rest
    again = run(CFG, tmp_path, progress=False)
    assert len(again["trials"]) == len(res["trials"]) == n1
    pd.testing.assert_frame_equal(again["front"], res["front"])
    assert math.isfinite(res["paper"].objectives[0])
