"""Placement and configuration optimisation: each IPOPT optimum is no worse than the best
point of a dense grid of the same objective, constraints hold, IK is consistent."""

import math

import numpy as np
import pytest

from pegvib_opt.errors import ModelError, ParameterError
from pegvib_opt.impact.placement import (
    ConfigurationBounds,
    ImpactConditions,
    PlacementProblem,
    configuration_grid,
    inverse_kinematics,
    optimise_configuration,
    optimise_placement,
    pareto_front,
    placement_grid,
)
from pegvib_opt.impact.scara import ScaraParameters, scara_manipulator

DEG = math.pi / 180


def test_inverse_kinematics_both_branches_match_forward_kinematics():
    robot = scara_manipulator()
    rng = np.random.default_rng(0)
    for _ in range(20):
        r, th = rng.uniform(0.15, 0.85), rng.uniform(-math.pi, math.pi)
        x, y = r * math.cos(th), r * math.sin(th)
        for b in (1, -1):
            t1, t2 = inverse_kinematics(x, y, branch=b)
            T = robot.forward_kinematics([t1, t2, 0.2, 0.4])
            assert np.allclose(T[:2, 3], [x, y], atol=1e-12)
            assert np.sign(t2) == b
    with pytest.raises(ParameterError, match="annulus"):
        inverse_kinematics(1.0, 0.0)


@pytest.mark.parametrize("objective", ["Pn", "gamma", "weighted"])
def test_configuration_optimum_no_worse_than_dense_grid(objective):
    cond = ImpactConditions(phi_rad=30 * DEG)
    bounds = ConfigurationBounds(theta2_deg=(20, 160), alpha_deg=(20, 70))
    opt = optimise_configuration(cond, bounds, objective=objective, weight=0.5, n_starts=4,
                                 Pn_ref_Ns=0.6, gamma_ref_rad=0.8)
    g = configuration_grid(cond, bounds, n=21)
    vals = {"Pn": g.Pn_Ns, "gamma": g.gamma_deg * DEG,
            "weighted": 0.5 * g.Pn_Ns / 0.6 + 0.5 * g.gamma_deg * DEG / 0.8}[objective]
    assert opt.objective_value <= vals.min() * (1 + 1e-9)
    assert 20 * DEG - 1e-9 <= abs(opt.theta2_rad) <= 160 * DEG + 1e-9
    assert 20 * DEG - 1e-9 <= opt.alpha_rad <= 70 * DEG + 1e-9


def test_epsilon_constraint_and_pareto_front():
    cond = ImpactConditions(phi_rad=30 * DEG)
    bounds = ConfigurationBounds(theta2_deg=(20, 160), alpha_deg=(20, 70))
    g = configuration_grid(cond, bounds, n=15)
    eps = float(np.quantile(g.gamma_deg, 0.3)) * DEG
    o = optimise_configuration(cond, bounds, objective="Pn", gamma_max_rad=eps, n_starts=3)
    assert o.gamma_rad <= eps + 1e-7
    feas = g[g.gamma_deg * DEG <= eps]
    assert o.Pn_Ns <= feas.Pn_Ns.min() * (1 + 1e-9)
    gmin = optimise_configuration(cond, bounds, objective="gamma", n_starts=3)
    with pytest.raises(ModelError, match="no feasible"):
        optimise_configuration(cond, bounds, objective="Pn", gamma_max_rad=0.5 * gmin.gamma_rad, n_starts=2)
    front = pareto_front(cond, bounds, n_points=5, n_starts=2)
    assert len(front) >= 1
    assert np.all(np.diff(front.gamma_deg) > 0) and np.all(np.diff(front.Pn_Ns) < 0)


@pytest.mark.parametrize("dx,objective", [(0.0, "Pn"), (0.03, "Pn"), (0.03, "gamma")])
def test_placement_optimum_no_worse_than_dense_grid(dx, objective):
    prob = PlacementProblem(cond=ImpactConditions(dx_m=dx), n_phi=12, objective=objective)
    opt = optimise_placement(prob, n_starts=3, seed=1, refine=False)
    grid = placement_grid(prob, n_xy=25, n_theta4=16)
    # same φ samples on both sides: the NLP is no worse than the dense grid
    assert opt.sampled_worst_objective <= grid.worst_objective.min() * (1 + 1e-9)
    assert opt.n_phi_used == 12 and opt.worst_objective >= opt.sampled_worst_objective
    # the optimum is feasible: inside the rectangle, |θ2| within the margin
    assert prob.x_range_m[0] - 1e-9 <= opt.x_m <= prob.x_range_m[1] + 1e-9
    assert prob.y_range_m[0] - 1e-9 <= opt.y_m <= prob.y_range_m[1] + 1e-9
    assert 15 * DEG - 1e-7 <= abs(opt.theta2_rad) <= 165 * DEG + 1e-7


def test_refinement_lowers_the_continuous_worst_case():
    from pegvib_opt.impact.placement import _worst, refine_placement

    prob = PlacementProblem(cond=ImpactConditions(dx_m=0.03), n_phi=8, objective="gamma")
    opt = optimise_placement(prob, n_starts=2, seed=0, refine=False)
    dense = np.arange(180) * 2 * math.pi / 180
    before, _, _ = _worst(prob, np.array([opt.theta2_rad]), np.array([opt.theta4_rad]), dense)
    ref = refine_placement(prob, opt, n_check=180)
    after, _, _ = _worst(prob, np.array([ref.theta2_rad]), np.array([ref.theta4_rad]), dense)
    assert ref.n_phi_used > 8
    assert after[0] <= before[0] * (1 + 1e-9)
    assert opt.sampled_worst_objective <= before[0]  # sampling underestimates the continuous worst case
    assert opt.worst_objective >= before[0] * (1 - 1e-12)  # the verified one does not


@pytest.mark.parametrize("dx,objective", [(0.0, "Pn"), (0.03, "gamma"), (0.03, "weighted")])
def test_returned_worst_case_is_verified_against_3600_angles(dx, objective):
    """The API's worst case is within 1e-6 (relative) of a dense 3,600-angle evaluation
    and never below it; the sampled epigraph value alone is not."""
    prob = PlacementProblem(cond=ImpactConditions(dx_m=dx), n_phi=8, objective=objective)
    opt = optimise_placement(prob, n_starts=2, seed=0, max_refine=2, n_check=360)
    dense = np.arange(3600) * 2 * math.pi / 3600
    w3600, wP, _ = _worst_dense(prob, opt, dense)
    assert w3600 * (1 - 1e-12) <= opt.worst_objective <= w3600 * (1 + 1e-6)
    assert opt.worst_Pn_Ns == pytest.approx(wP, rel=1e-6)
    assert opt.sampled_worst_objective <= opt.worst_objective * (1 + 1e-12)
    assert math.isfinite(opt.worst_phi_rad) and opt.n_phi_checked > 360


def _worst_dense(prob, opt, dense):
    from pegvib_opt.impact.placement import worst_over_phi

    w, wP, wg = worst_over_phi(prob, np.array([opt.theta2_rad]), np.array([opt.theta4_rad]), dense)
    return float(w[0]), float(wP[0]), float(wg[0])


def test_unreachable_region_fails_fast_and_redraws_are_bounded():
    far = PlacementProblem(x_range_m=(2.0, 3.0), y_range_m=(2.0, 3.0))
    with pytest.raises(ParameterError, match="unreachable"):
        optimise_placement(far, n_starts=1)
    hole = PlacementProblem(x_range_m=(-0.05, 0.05), y_range_m=(-0.05, 0.05))  # inside the inner radius
    with pytest.raises(ParameterError, match="unreachable"):
        optimise_placement(hole, n_starts=1)
    # reachable only in a sliver: the start draws are capped and the failure names the cap
    sliver = PlacementProblem(x_range_m=(0.0, 0.8875), y_range_m=(-0.0001, 0.0001), theta2_min_deg=15.0)
    with pytest.raises(ModelError, match="draws"):
        optimise_placement(sliver, n_starts=2, max_draws=1)
    with pytest.raises(ParameterError, match="extra_starts"):
        optimise_placement(PlacementProblem(), n_starts=1, extra_starts=[(0.5, 0.0, 0.0, 2)])


def test_strict_friction_law_keeps_placement_physical():
    """Default conditions refuse energy gains: the optimum's every φ is a physical impact."""
    prob = PlacementProblem(cond=ImpactConditions(mu=0.6, alpha_rad=20 * DEG), n_phi=8)
    opt = optimise_placement(prob, n_starts=2, seed=0, max_refine=3, n_check=180)
    assert not opt.energy_gain
    paper = PlacementProblem(cond=ImpactConditions(mu=0.6, alpha_rad=20 * DEG, allow_energy_gain=True), n_phi=8)
    grid = placement_grid(paper, n_xy=9, n_theta4=4)
    assert "energy_gain" in grid and grid.energy_gain.dtype == bool


def test_on_axis_worst_case_depends_only_on_radius():
    """d_x = d_y = 0: Pn depends on φ only through φ - θ4 + const, so the worst case over
    the φ samples is unchanged by θ1 and by θ4 shifts of one sample spacing, and over a
    fine φ sampling it hardly depends on θ4 at all."""
    from pegvib_opt.impact.placement import _worst

    prob = PlacementProblem(n_phi=12)
    t2 = np.array([0.7, 0.7, 0.7])
    t4 = np.array([0.1, 0.1 + 2 * math.pi / 12, 0.1 - 4 * math.pi / 12])
    w, _, _ = _worst(prob, t2, t4)
    assert np.ptp(w) < 1e-12 * w[0]
    fine = PlacementProblem(n_phi=360)
    wf, _, _ = _worst(fine, np.full(5, 0.7), np.linspace(0, 1, 5))
    wc, _, _ = _worst(prob, np.full(5, 0.7), np.linspace(0, 1, 5))
    assert np.ptp(wf) < 0.05 * np.ptp(wc)


@pytest.mark.parametrize("kw,word", [({"objective": "foo"}, "objective"), ({"n_phi": 2}, "n_phi"),
                                     ({"x_range_m": (1.0, 0.5)}, "x_range_m"),
                                     ({"theta2_min_deg": 0.0}, "theta2_min_deg")])
def test_bad_placement_problem(kw, word):
    with pytest.raises(ParameterError, match=word):
        PlacementProblem(**kw)


def test_bad_conditions_and_bounds():
    with pytest.raises(ParameterError, match="e"):
        ImpactConditions(e=2.0)
    with pytest.raises(ParameterError, match="alpha"):
        ImpactConditions(alpha_rad=math.pi / 2)
    with pytest.raises(ParameterError, match="theta2_deg"):
        ConfigurationBounds(theta2_deg=(0.0, 90.0))
    with pytest.raises(ParameterError, match="mu"):
        ImpactConditions(mu=-0.1, params=ScaraParameters())
