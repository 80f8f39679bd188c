"""The co-design evaluation against the chapter-2 and chapter-3 entry points, and its errors."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pegvib_opt.codesign import CoDesignProblem, Design, evaluate_design, paper_design
from pegvib_opt.codesign.check import phase_field, search_grid_chunk
from pegvib_opt.codesign.solve import front_of, knee_designs, pareto_mask
from pegvib_opt.errors import ParameterError
from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.impact.scara import ScaraImpact, ScaraState
from pegvib_opt.paths.trajectories import LissajousPath
from pegvib_opt.search.coverage import engagement_time_stats
from pegvib_opt.search.vibration import amplitudes, frequency_limits
from pegvib_opt.units import DEG, MM

BASE = Path("/tmp/baseline")


def _chapter2_worst(problem, alpha, t1, t2, t4):
    """Worst case over φ recomputed one impact at a time with ScaraImpact.evaluate."""
    c = problem.cond
    vals = []
    for phi in problem.phis:
        r = ScaraImpact(params=c.params, state=ScaraState(theta1_rad=t1, theta2_rad=t2,
                                                          d3_m=problem.d3_m, theta4_rad=t4,
                                                          d3_dot_m_s=c.insertion_speed_m_s),
                        alpha_rad=alpha, phi_rad=phi, e=c.e, mu=c.mu, mu_prime=c.mu_prime,
                        dx_m=c.dx_m, dy_m=c.dy_m).evaluate()
        vals.append((r.Pn_Ns, r.gamma_rad))
    v = np.array(vals)
    return v[:, 0].max(), v[:, 1].max()


def test_paper_design_matches_chapter_entry_points():
    p = CoDesignProblem()
    r = evaluate_design(p, paper_design())
    # chapter 3: the same numbers from the library's own entry points
    ph = PegHole()  # Table 3.1: w = h = 2.2 mm
    tol = ph.tolerance_box()
    U = Uncertainty.symmetric_mm(5.59)
    amp = amplitudes(U, tol)
    s = engagement_time_stats(LissajousPath(amp.a_m, amp.b_m, 4.0, 1.1, 0.0), tol, U,
                              t_max_s=60.0, resolution_m=tol.tx_m / 40,
                              rtol=None)  # the co-design's uniform field, not refined
    assert r.search == s
    lim = frequency_limits(a_m=amp.a_m, b_m=amp.b_m, k=1.1, delay_s=0.19,
                           insertion_speed_m_s=0.05, chamfer=ph.chamfer, peg_hole=ph)
    assert r.limits.delay_rad_s == pytest.approx(lim.delay_rad_s, rel=1e-14)
    assert r.limits.chamfer_rad_s == pytest.approx(lim.chamfer_rad_s, rel=1e-14)
    # chapter 2 with the hole at rest: nominal point of Table 2.2 (θ2 = 90°, φ = 45°) and
    # the worst case over φ (the moving hole's own oracle: tests/codesign/test_moving_hole.py)
    r0 = evaluate_design(p.replace(moving_hole=False), paper_design())
    nom = ScaraImpact().evaluate()
    assert r0.impact.Pn_nominal_Ns == pytest.approx(nom.Pn_Ns, rel=1e-12)
    assert r0.impact.gamma_nominal_rad == pytest.approx(nom.gamma_rad, rel=1e-12)
    wP, wg = _chapter2_worst(p, 45 * DEG, r.theta1_rad, r.theta2_rad, 0.0)
    for im in (r0.impact.worst_Pn_Ns, r.impact.worst_Pn_at_rest_Ns):
        assert im == pytest.approx(wP, rel=1e-12)
    assert r0.impact.worst_gamma_rad == pytest.approx(wg, rel=1e-12)
    assert r.impact.worst_gamma_at_rest_rad == pytest.approx(wg, rel=1e-12)
    assert r.impact.worst_Pn_Ns > wP  # the table's motion at first contact adds to it


@pytest.mark.skipif(not (BASE / "frequency_ratio" / "engagement_time.csv").is_file(),
                    reason="baseline outputs of the existing studies not present")
def test_paper_design_matches_existing_study_outputs():
    r = evaluate_design(CoDesignProblem(), paper_design())
    e = pd.read_csv(BASE / "frequency_ratio" / "engagement_time.csv").iloc[0]
    assert (e.k, e.theta_deg, e.omega_rad_s) == (1.1, 0.0, 4.0)
    for col, val in (("mean_s", r.search.mean_s), ("median_s", r.search.median_s),
                     ("p95_s", r.search.p95_s)):
        assert val == pytest.approx(e[col], rel=1e-12), col
    # the baseline's "worst_s" was the largest time over the cell centres; the worst case
    # is now a bracket whose lower end is at least that (search helper, issue 9 item 5)
    if "worst_s" in e:
        assert r.search.worst_lower_s >= e.worst_s * (1 - 1e-12)
    imp = pd.read_csv(BASE / "impact" / "fig2_09_10.csv")
    row = imp[np.isclose(imp.e, 0.3) & np.isclose(imp.alpha_deg, 45.0)].iloc[0]
    assert r.impact.Pn_nominal_Ns == pytest.approx(row.Pn_Ns, rel=1e-12)
    assert r.impact.gamma_nominal_rad / DEG == pytest.approx(row.gamma_deg, rel=1e-12)
    # placement study: its Pn optimum on axis is at θ2 = 90° (the paper's configuration);
    # our worst case over 24 and 720 φ at its placement equals the study's
    pl = pd.read_csv(BASE / "placement" / "placement_optima.csv")
    o = pl[(pl.scenario == "on_axis") & (pl.objective == "Pn")].iloc[0]
    assert o.theta2_deg == pytest.approx(90.0, abs=1e-6)
    d = Design.from_units(alpha_deg=45.0, chamfer_width_mm=2.2, omega_rad_s=4.0, k=1.1,
                          theta_deg=0.0, hole_x_m=o.x_m, hole_y_m=o.y_m, elbow=int(o.branch),
                          theta4_deg=o.theta4_deg)
    for n, col in ((24, "worst_Pn_Ns"), (720, "worst_over_720_phi")):
        rn = evaluate_design(CoDesignProblem(n_phi=n), d)
        assert rn.impact.worst_Pn_Ns == pytest.approx(o[col], rel=1e-9), n


def test_paper_design_omega_against_eq_3_7():
    r = evaluate_design(CoDesignProblem(), paper_design())
    g = dict(r.constraints)
    # ω = 4 rad/s is 0.4 % above Eq 3.7's 3.984 rad/s: reported, not raised
    assert r.limits.binding == "delay (Eq 3.7)"
    assert 0 < g["omega_over_limit_rel"] < 0.01
    assert not r.feasible and r.violations[0].startswith("omega_over_limit_rel")
    # at the largest feasible ω the ω constraint holds (with the hole at rest the design
    # is then feasible; moving, its worst γ breaks the escape criterion, test_moving_hole)
    r2 = evaluate_design(CoDesignProblem(moving_hole=False), paper_design(omega_rad_s=None))
    assert r2.feasible and r2.design.omega_rad_s == r.limits.upper_rad_s


@pytest.mark.parametrize("kw, match", [
    ({"alpha_deg": 0.0}, "alpha_deg"), ({"alpha_deg": 90.0}, "alpha_deg"),
    ({"alpha_deg": -5.0}, "alpha_deg"), ({"alpha_deg": 120.0}, "alpha_deg"),
    ({"chamfer_width_mm": 0.0}, "chamfer_width_mm"), ({"chamfer_width_mm": -1.0}, "chamfer_width_mm"),
    ({"omega_rad_s": 0.0}, "omega_rad_s"), ({"k": 0.0}, "k must be"),
    ({"elbow": 0}, "elbow"), ({"alpha_deg": math.nan}, "alpha_deg"),
])
def test_bad_designs_are_parameter_errors(kw, match):
    base = dict(alpha_deg=45.0, chamfer_width_mm=2.2, omega_rad_s=4.0, k=1.1, theta_deg=0.0,
                hole_x_m=0.5, hole_y_m=0.4)
    with pytest.raises(ParameterError, match=match):
        Design.from_units(**{**base, **kw})


def test_infeasible_omega_range_and_unreachable_hole_are_errors():
    p = CoDesignProblem(omega_range_rad_s=(10.0, 20.0))  # Eq 3.7 gives 3.98 < 10
    with pytest.raises(ParameterError, match="infeasible omega range"):
        evaluate_design(p, paper_design(omega_rad_s=None))
    with pytest.raises(ParameterError, match="reachable annulus"):
        evaluate_design(CoDesignProblem(), Design(45 * DEG, 2.2 * MM, 4.0, 1.1, 0.0, 2.0, 0.0))
    with pytest.raises(ParameterError, match="alpha_range_rad"):
        CoDesignProblem(alpha_range_rad=(0.0, 60 * DEG))
    with pytest.raises(ParameterError, match="chamfer_width_range_m"):
        CoDesignProblem(chamfer_width_range_m=(-1e-3, 2e-3))


def test_constraints_flag_part_limits_and_escape():
    p = CoDesignProblem()
    # α = 70°, w = 3 mm: h = 8.2 mm > 4 mm; α = 20°: worst γ > 90° (rebound up the slope)
    r = evaluate_design(p, Design(70 * DEG, 3 * MM, None, 1.1, 0.0, 0.5, 0.4))
    g = dict(r.constraints)
    assert g["chamfer_height_over_max_mm"] == pytest.approx(3 * math.tan(70 * DEG) - 4.0)
    assert not r.feasible
    r = evaluate_design(p, Design(20 * DEG, 2 * MM, None, 1.1, 0.0, 0.5, 0.4))
    assert r.impact.worst_gamma_rad > 90 * DEG
    assert "gamma_over_escape_deg" in r.violations[0]
    # a wider chamfer: larger T, smaller amplitudes, higher Eq 3.7 limit (analytic)
    a = evaluate_design(p, Design(45 * DEG, 2.2 * MM, None, 1.1, 0.0, 0.5, 0.4))
    b = evaluate_design(p, Design(45 * DEG, 3.0 * MM, None, 1.1, 0.0, 0.5, 0.4))
    assert b.tolerance_side_m == pytest.approx(2 * (3.0e-3 + 0.05e-3) / math.sqrt(2))
    assert b.a_m == pytest.approx(5.59e-3 - b.tolerance_side_m / 2)
    assert b.limits.delay_rad_s > a.limits.delay_rad_s


def test_strict_json_of_cli(capsys):
    import json

    from pegvib_opt.cli import main

    rc = main(["codesign-eval", "--alpha-deg", "30", "--chamfer-width-mm", "3",
               "--hole-x-m", "0.5", "--hole-y-m", "0.4", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(c))
    # Eq 3.10 applies by default: ω_n = √(k/m) of the mount
    assert out["omega_limit_resonance_eq3_10_rad_s"] == pytest.approx(math.sqrt(40_000 / 5) / 2)
    assert out["chamfer_height_mm"] == pytest.approx(3 * math.tan(30 * DEG))
    assert out["omega_binding"] == "chamfer escape (Eq 3.9)"
    assert main(["codesign-eval", "--alpha-deg", "95", "--json"]) == 2
    assert main(["codesign-eval", "--chamfer-width-mm", "0", "--json"]) == 2


def test_pareto_mask_matches_brute_force():
    rng = np.random.default_rng(3)
    F = rng.integers(0, 5, size=(60, 3)).astype(float)
    m = pareto_mask(F)
    for i in range(len(F)):
        dominated = any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(len(F)))
        first = not any(np.all(F[j] == F[i]) for j in range(i))
        assert m[i] == (not dominated and first)


def test_empty_feasible_set_gives_empty_front():
    df = pd.DataFrame({"a": [1.0, 2.0], "b": [2.0, 1.0], "c": [0.0, 0.0], "feasible": [False, False]})
    assert front_of(df, ["a", "b", "c"]).empty
    assert knee_designs(front_of(df, ["a", "b", "c"]), ["a", "b", "c"]).empty


def test_scaled_phase_field_equals_direct_evaluation():
    p = CoDesignProblem()
    g = search_grid_chunk(p, 2.5, [30.0, 45.0, 60.0], [0.9, 1.2], [0.0, 60.0])
    assert len(g) > 0
    from pegvib_opt.codesign.problem import search_statistics
    for r in g.itertuples():
        s = search_statistics(p, r.alpha_deg * DEG, r.chamfer_width_mm * MM, r.omega_rad_s,
                              r.k, r.theta_deg * DEG)
        assert s.p95_s == r.time_s
    f, fu = phase_field(p, 2.5e-3, 1.2, 0.0, 60.0 * 5)
    assert np.isfinite(f).any() and fu is None


def test_worst_statistic_grid_uses_the_guaranteed_upper_bound():
    """statistic = worst: the grid's time is worst_upper_s of the direct evaluation (a grid
    maximum would sit below it; without the shrunk field every point would be inf). With
    safety factor 1 the corners of U are never engaged (worst = inf everywhere), so the
    amplitudes get a margin here."""
    from dataclasses import replace

    from pegvib_opt.codesign.problem import search_statistics
    p = replace(CoDesignProblem(), statistic="worst", safety_factor=1.3)
    g = search_grid_chunk(p, 2.5, [30.0, 45.0, 60.0], [0.9, 1.2], [0.0, 60.0])
    assert len(g) > 0
    for r in g.itertuples():
        s = search_statistics(p, r.alpha_deg * DEG, r.chamfer_width_mm * MM, r.omega_rad_s,
                              r.k, r.theta_deg * DEG)
        assert math.isfinite(s.worst_upper_s)
        assert r.time_s == pytest.approx(s.worst_upper_s, rel=1e-12)
        assert r.time_s >= s.worst_lower_s


def _per_phi(problem, alpha, t1, t2, t4):
    """(Pn, K_pre, K_post) of every φ sample, one ScaraImpact at a time, gains allowed."""
    c = problem.cond
    out = []
    for phi in problem.phis:
        r = ScaraImpact(params=c.params, state=ScaraState(theta1_rad=t1, theta2_rad=t2,
                                                          d3_m=problem.d3_m, theta4_rad=t4,
                                                          d3_dot_m_s=c.insertion_speed_m_s),
                        alpha_rad=alpha, phi_rad=phi, e=c.e, mu=c.mu, mu_prime=c.mu_prime,
                        allow_energy_gain=True).evaluate()
        out.append((r.Pn_Ns, r.kinetic_energy_pre_J, r.kinetic_energy_post_J))
    return np.array(out)


@pytest.mark.parametrize("alpha_deg", [45.0, 75.0])
def test_friction_law_decides_energy_gaining_phi_samples(alpha_deg):
    """High friction and e = 1 make the paper's friction law add kinetic energy at some φ:
    strict (default) counts those samples invalid and the design infeasible; allowed keeps
    them, and the worst Pn is the maximum over every φ of the one-at-a-time evaluation."""
    from dataclasses import replace

    from pegvib_opt.impact.placement import ImpactConditions
    d = replace(paper_design(), alpha_rad=alpha_deg * DEG)
    res = {}
    for allow in (False, True):
        p = CoDesignProblem(cond=ImpactConditions(e=1.0, mu=1.5, allow_energy_gain=allow),
                            moving_hole=False)
        res[allow] = (p, evaluate_design(p, d))
    p, strict = res[False]
    v = _per_phi(p, d.alpha_rad, strict.theta1_rad, strict.theta2_rad, d.theta4_rad)
    n_gain = int((v[:, 2] > v[:, 1] * (1 + 1e-9)).sum())
    assert 0 < n_gain
    assert strict.impact.n_energy_gain == n_gain == strict.impact.n_invalid
    assert not strict.feasible
    assert any(x.startswith("impact_invalid_phi_samples") for x in strict.violations)
    assert "invalid" in strict.to_row()["friction_law"]
    _, kept = res[True]
    assert kept.impact.n_invalid == 0 and kept.impact.n_energy_gain == n_gain
    assert kept.impact.worst_Pn_Ns == pytest.approx(v[:, 0].max(), rel=1e-9)
    assert "kept" in kept.to_row()["friction_law"]


def test_csv_form_writes_not_covered_as_empty_cell_and_flag():
    from pegvib_opt.workflows.codesign import csv_form
    p = CoDesignProblem(t_max_s=0.5)  # too short to engage everything: p95, worst are inf
    row = evaluate_design(p, paper_design()).to_row()
    assert math.isinf(row["worst_engagement_time_s"])
    df = csv_form(pd.DataFrame([row]))
    assert not df["worst_engagement_time_covered"].iloc[0]
    assert pd.isna(df["worst_engagement_time_s"].iloc[0])
    assert df["omega_limit_resonance_given"].iloc[0]  # Eq 3.10 from the mount by default
    assert not df["p95_engagement_time_upper_covered"].iloc[0]
    num = df.select_dtypes("number").to_numpy(float)
    assert not np.isinf(num).any()
    full = csv_form(pd.DataFrame([evaluate_design(CoDesignProblem(), paper_design()).to_row()]))
    assert full["p95_engagement_time_covered"].iloc[0]
    # safety factor 1: the corners of U are never engaged, the worst case is unbounded
    assert not full["worst_engagement_time_covered"].iloc[0]
    assert pd.isna(full["worst_engagement_time_lower_s"].iloc[0])
