"""The solver: front re-evaluated from scratch, empty feasible set, resume, the (at-rest)
grid check of issue 11."""

import math

import numpy as np
import pandas as pd
import pytest

from pegvib_opt.codesign import CoDesignProblem, evaluate_design, paper_design
from pegvib_opt.codesign.check import dominance_check
from pegvib_opt.codesign.report import claims_table, paper_position
from pegvib_opt.codesign.solve import Placement, SolverSettings, optimise_codesign
from pegvib_opt.geometry import PegHole
from pegvib_opt.impact.scara import ScaraImpact, ScaraState
from pegvib_opt.paths.trajectories import LissajousPath
from pegvib_opt.search.coverage import engagement_time_stats
from pegvib_opt.search.vibration import amplitudes, frequency_limits
from pegvib_opt.units import DEG, MM

# the paper's configuration as the placement of both α (no IPOPT: keeps the test fast);
# steep chamfers, where slow designs keep γ ≤ 90° with the hole moving
PROBLEM = CoDesignProblem(alpha_range_rad=(70 * DEG, 75 * DEG), n_phi=24)
TABLE = {a: Placement(a * DEG, 0.5, 0.4, 1, 0.0, math.nan, 0.0) for a in (70.0, 75.0)}
SETTINGS = SolverSettings(n_trials=24, population_size=8, seed=1, alpha_step_deg=5.0,
                          polish_trials=4, polish_restarts=1, polish_nm_evals=6)


@pytest.fixture(scope="module")
def run():
    return optimise_codesign(PROBLEM, TABLE, SETTINGS)


def test_front_reevaluated_from_scratch_equals_table(run):
    """Every front row re-evaluated from its design variables alone, and its pieces from
    the chapters' own entry points (time estimate, limits, impact at rest)."""
    from pegvib_opt.codesign import Design

    assert not run.empty and len(run.front) >= 1
    p = PROBLEM
    cols = list(p.objective_columns)
    for r in run.front.itertuples():
        a, w = r.alpha_deg * DEG, r.chamfer_width_mm * MM
        d = Design(a, w, r.omega_rad_s, r.k, r.theta_deg * DEG, r.hole_x_m, r.hole_y_m,
                   int(r.elbow), r.theta4_deg * DEG)
        again = evaluate_design(p, d)
        assert again.feasible
        assert again.objectives == pytest.approx(tuple(getattr(r, c) for c in cols), rel=1e-12)
        ph = PegHole(12.7 * MM, 12.65 * MM, w, w * math.tan(a))
        tol = ph.tolerance_box()
        amp = amplitudes(p.uncertainty, tol)
        lim = frequency_limits(a_m=amp.a_m, b_m=amp.b_m, k=r.k, delay_s=0.19,
                               insertion_speed_m_s=0.05, chamfer=ph.chamfer, peg_hole=ph,
                               natural_frequency_rad_s=p.omega_n_rad_s)
        assert p.omega_range_rad_s[0] * (1 - 1e-12) <= r.omega_rad_s \
            <= min(lim.omega_rad_s, 20.0) * (1 + 1e-12)
        s = engagement_time_stats(LissajousPath(amp.a_m, amp.b_m, r.omega_rad_s, r.k,
                                                r.theta_deg * DEG), tol, p.uncertainty,
                                  t_max_s=60.0, resolution_m=tol.tx_m / 40,
                                  rtol=None)  # the co-design's uniform field
        assert r.p95_engagement_time_s == pytest.approx(s.p95_s, rel=1e-12)
        assert r.p95_engagement_time_upper_s >= s.p95_s
        Pn = []
        for phi in p.phis:
            im = ScaraImpact(state=ScaraState(theta1_rad=r.theta1_deg * DEG,
                                              theta2_rad=r.theta2_deg * DEG,
                                              theta4_rad=r.theta4_deg * DEG),
                             alpha_rad=a, phi_rad=phi).evaluate()
            Pn.append(im.Pn_Ns)
        assert r.worst_Pn_at_rest_Ns == pytest.approx(max(Pn), rel=1e-12)
        assert r.worst_Pn_Ns >= r.worst_Pn_at_rest_Ns * (1 - 1e-12)


def test_front_is_nondominated_and_feasible(run):
    cols = list(PROBLEM.objective_columns)
    F = run.front[cols].to_numpy(float)
    T = run.trials[run.trials.feasible][cols].to_numpy(float)
    for f in F:
        assert not np.any(np.all(T <= f, axis=1) & np.any(T < f, axis=1))


def test_empty_feasible_set_is_reported_not_a_front():
    p = PROBLEM.replace(chamfer_height_max_m=0.1 * MM)  # h = w tan α >= 0.5 mm
    r = optimise_codesign(p, TABLE, SolverSettings(n_trials=8, population_size=4, seed=0,
                                                   alpha_step_deg=5.0, polish_trials=2))
    assert r.empty and r.front.empty and r.n_feasible == 0
    pr = evaluate_design(p, paper_design())
    c = claims_table(p, r, pr, pd.DataFrame(), pd.DataFrame(), hv={}, bench=pd.DataFrame(),
                     sens=pd.DataFrame(), n_verify=0)
    row = c[c.claim.str.contains("feasible co-design")].iloc[0]
    assert row.verdict == "contradicted" and "empty" in row.ours


def test_resume_counts_completed_trials(tmp_path):
    j = tmp_path / "optuna.journal"
    s = SolverSettings(n_trials=6, population_size=4, seed=2, alpha_step_deg=5.0, polish_trials=0)
    a = optimise_codesign(PROBLEM, TABLE, s, storage=str(j))
    b = optimise_codesign(PROBLEM, TABLE, SolverSettings(**{**s.__dict__, "n_trials": 9}),
                          storage=str(j))
    c = optimise_codesign(PROBLEM, TABLE, SolverSettings(**{**s.__dict__, "n_trials": 9}),
                          storage=str(j))
    assert (len(a.trials), len(b.trials), len(c.trials)) == (6, 9, 9)
    assert a.study_name == b.study_name
    pd.testing.assert_frame_equal(a.trials, b.trials.iloc[:6])


def test_grid_check_flags_a_dominated_point(run):
    cols = list(PROBLEM.objective_columns)
    f = run.front.iloc[[0]].copy()
    search = pd.DataFrame({"alpha_deg": [f.alpha_deg.iloc[0]], "time_s": [f[cols[0]].iloc[0] * 0.5],
                           "chamfer_width_mm": [1.0], "k": [1.0], "theta_deg": [0.0],
                           "omega_rad_s": [1.0], "chamfer_height_mm": [1.0]})
    impact = pd.DataFrame({"alpha_deg": [f.alpha_deg.iloc[0]], "x_m": [0.5], "y_m": [0.4],
                           "branch": [1], "theta4_deg": [0.0],
                           "worst_Pn_Ns": [f[cols[1]].iloc[0]], "worst_gamma_deg": [f[cols[2]].iloc[0]]})
    chk = dominance_check(f, cols, search, impact, rtol=0.02)
    assert bool(chk.dominated_beyond_rtol.iloc[0])
    assert chk.grid_best_gain_rel.iloc[0] == pytest.approx(0.5)
    # 1 % better in time only: not beyond a 2 % tolerance, but eps_rel says 0
    search.loc[0, "time_s"] = f[cols[0]].iloc[0] * 0.99
    chk = dominance_check(f, cols, search, impact, rtol=0.02)
    assert not bool(chk.dominated_beyond_rtol.iloc[0])
    assert chk.eps_rel.iloc[0] == pytest.approx(0.0, abs=1e-12)


def test_paper_position_by_hand():
    front = pd.DataFrame({"t": [1.0, 2.0], "p": [2.0, 1.0], "g": [1.0, 1.0]})
    pos = paper_position(front, ["t", "p", "g"], (2.0, 2.0, 2.0))
    assert pos["dominated"] and pos["n_dominating"] == 2
    assert pos["eps_rel"] == pytest.approx(0.0)  # (1,2,1) vs (2,2,2): worst relative gap 0
    pos = paper_position(front, ["t", "p", "g"], (0.5, 5.0, 5.0))
    assert not pos["dominated"]


def test_omega_search_mode_samples_omega_and_respects_the_limits():
    s = SolverSettings(n_trials=16, population_size=8, seed=4, alpha_step_deg=5.0,
                       omega_mode="search", polish_trials=0)
    r = optimise_codesign(PROBLEM, TABLE, s)
    assert r.trials.omega_rad_s.nunique() > 3
    ok = r.trials[r.trials.feasible]
    assert (ok.omega_rad_s <= ok.omega_upper_rad_s * (1 + 1e-9)).all()
    bad = r.trials[r.trials.omega_rad_s > r.trials.omega_upper_rad_s * (1 + 1e-6)]
    assert not bad.feasible.any()


def test_batched_nsga2_does_not_depend_on_n_jobs():
    """The default space asks one generation at a time and evaluates it on n_jobs
    processes: the trials (parameters, objectives, constraints) are the same on 1 and 2."""
    s = SolverSettings(n_trials=12, population_size=4, seed=5, alpha_step_deg=5.0,
                       polish_trials=0)
    one = optimise_codesign(PROBLEM, TABLE, s, n_jobs=1)
    two = optimise_codesign(PROBLEM, TABLE, s, n_jobs=2)
    pd.testing.assert_frame_equal(one.trials, two.trials)
    assert len(one.trials) == 12


def test_sample_stage_holds_the_bound_grid_disjoint_from_the_verification_grid(monkeypatch):
    """The sample stage: n_sample Sobol points + at every α the widest chamfer, θ at its
    lower end, the polish's k set (4/5 among them) and ω fractions that the
    verification grid (0, 0.5, 1) never uses."""
    import pegvib_opt.codesign.solve as solve_mod
    from pegvib_opt.codesign.polish import polish_widths
    from pegvib_opt.codesign.verify import VerifySettings

    seen = []
    monkeypatch.setattr(solve_mod, "_sample_rows",
                        lambda problem, placements, points: seen.extend(points) or [])
    s = SolverSettings(alpha_step_deg=5.0, n_sample=16, polish_k_scan=4)
    solve_mod.sample_stage(PROBLEM, TABLE, s)
    grid = [p for p in seen[16:]]
    assert len(seen) == 16 + len(grid) and len(grid) > 0
    us = {p[4] for p in grid}
    assert us.isdisjoint(set(VerifySettings().grid_u))
    for a in (70.0, 75.0):
        wh = polish_widths(PROBLEM, s, a)[1]
        assert any(p[0] == a and p[1] == pytest.approx(wh) and p[2] == pytest.approx(0.8)
                   and p[3] == 0.0 for p in grid)
