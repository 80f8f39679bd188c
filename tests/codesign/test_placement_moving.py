"""The co-design's placements (issue 23): the rest placement by a θ2 scan against IPOPT,
the θ4 invariance it rests on, and the hole turned about the base axis for a design's own
table velocities (the rotation identity checked against the model at the rotated arm)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from pegvib_opt.codesign import placement as placement_mod
from pegvib_opt.codesign.moving_placement import choose_rotation, rotation_scan
from pegvib_opt.codesign.placement import rest_placement
from pegvib_opt.codesign.problem import (
    CoDesignProblem,
    paper_design,
    search_outcome,
    worst_case_impact,
)
from pegvib_opt.codesign.search_space import SolverSettings
from pegvib_opt.codesign.space import PlacementPoint, evaluate_point
from pegvib_opt.impact.placement import inverse_kinematics
from pegvib_opt.units import DEG

P = CoDesignProblem(n_phi=24)
S = SolverSettings(placement_n_starts=1)


def _velocities(problem, d):
    so = search_outcome(problem, d.alpha_rad, d.chamfer_width_m, d.omega_rad_s, d.k,
                        d.theta_rad)
    return so.hole_velocities_m_s, so.contact_dirs_rad


@pytest.mark.parametrize("spread", [180.0, 30.0])
def test_rotation_identity_against_the_model_at_the_turned_arm(spread):
    """rotation_scan turns the velocities by −δ at the given configuration; the same
    worst case from worst_case_impact at the arm actually turned by δ (θ1 + δ, its own
    affine response): the two agree to 1e-9 for every δ."""
    p = P.replace(contact_spread_deg=spread)
    d = paper_design()
    V, dirs = _velocities(p, d)
    t1, t2 = inverse_kinematics(d.hole_x_m, d.hole_y_m, p.cond.params, branch=d.elbow)
    q = (float(t1), float(t2), p.d3_m, d.theta4_rad)
    deltas = np.array([0.0, 0.4, -1.1, 2.5])
    sc = rotation_scan(p, d.alpha_rad, q, V, dirs, deltas)
    for i, dl in enumerate(deltas):
        w = worst_case_impact(p, d.alpha_rad, [q[0] + dl, q[1], q[2], q[3]], V, dirs)
        assert sc["worst_Pn_Ns"][i] == pytest.approx(w.worst_Pn_Ns, rel=1e-9)
        assert sc["worst_gamma_rad"][i] == pytest.approx(w.worst_gamma_rad, rel=1e-9)
        assert int(sc["n_invalid"][i]) == w.n_invalid


def test_chosen_rotation_is_never_worse_than_the_rest_position_and_stays_on_the_table():
    """The hole turned for the design's velocities: on the same circle, inside the
    rectangle, and its moving-hole worst Pn no worse than at the given position (δ = 0 is
    a candidate); here strictly better (the table's velocities are not isotropic)."""
    d = paper_design()
    V, dirs = _velocities(P, d)
    x, y, el = choose_rotation(P, d.alpha_rad, 0.64, 0.0, 1, 0.0, V, dirs)
    assert math.hypot(x, y) == pytest.approx(0.64, rel=1e-12)
    assert P.x_range_m[0] <= x <= P.x_range_m[1] and P.y_range_m[0] <= y <= P.y_range_m[1]
    kw = dict(alpha_deg=45.0, chamfer_width_mm=2.2, k=1.1, theta_deg=0.0,
              omega_rad_s=d.omega_rad_s)
    rest = evaluate_point(P, PlacementPoint(0.64, 0.0, 1, 0.0), **kw)
    turned = evaluate_point(P, PlacementPoint(x, y, el, 0.0), **kw)
    assert turned.impact.worst_Pn_Ns <= rest.impact.worst_Pn_Ns * (1 + 1e-12)
    assert turned.impact.worst_Pn_Ns < rest.impact.worst_Pn_Ns * (1 - 1e-3)


def test_rotation_is_a_no_op_with_the_hole_at_rest():
    d = paper_design()
    p = P.replace(moving_hole=False)
    V, dirs = _velocities(p, d)
    assert choose_rotation(p, d.alpha_rad, 0.64, 0.0, 1, 0.0, V, dirs) == (0.64, 0.0, 1)


def test_rest_placement_invariance_to_theta1_and_theta4_holds_on_axis():
    """What the θ2 scan rests on: the worst case over φ at rest is the same at any θ4
    (contact on the peg's axis) — measured here at the placement found."""
    from pegvib_opt.impact.phi_worst import verified_worst

    pl = rest_placement(P, S, 45.0)
    pp = placement_mod._problems(P, S, 45 * DEG)
    _, t2 = inverse_kinematics(pl.hole_x_m, pl.hole_y_m, P.cond.params, branch=pl.elbow)
    vals = [verified_worst(pp, float(t2), t4).objective for t4 in (-2.0, 0.3, 1.7)]
    assert max(vals) - min(vals) <= 1e-9 * abs(vals[0])
    assert pl.worst_objective == pytest.approx(vals[0], rel=1e-9)


def test_off_axis_contact_falls_back_to_ipopt(monkeypatch):
    """With the contact off the peg's axis (dx ≠ 0) θ4 matters: the scan is refused and
    the α goes to IPOPT (optimal_placement)."""
    p = P.replace(cond=replace(P.cond, dx_m=0.01))
    called = []

    def fake(problem, alpha_rad, settings):
        called.append(alpha_rad)
        from pegvib_opt.codesign.search_space import Placement
        return Placement(alpha_rad, 0.6, 0.1, 1, 0.5, 0.7, 0.0)

    monkeypatch.setattr(placement_mod, "optimal_placement", fake)
    pl = rest_placement(p, S, 45.0)
    assert called and pl.hole_x_m == 0.6 and pl.objective == S.placement_objective


@pytest.mark.slow
@pytest.mark.parametrize("alpha_deg", [20.0, 45.0, 70.0])
def test_rest_placement_matches_ipopt(alpha_deg):
    """Oracle: the θ2 scan + Brent placement is no worse than the IPOPT min-max of
    optimise_placement (2 random starts per branch, exchange refinement) beyond 1e-4
    relative in the verified worst case (the scan minimises the worst case over 72 φ,
    IPOPT the continuous one by the exchange method: measured gap <= 2.2e-5)."""
    from pegvib_opt.codesign.solve import optimal_placement

    pl = rest_placement(P, SolverSettings(), alpha_deg)
    ip = optimal_placement(P, alpha_deg * DEG, SolverSettings())
    assert pl.worst_objective <= ip.worst_objective * (1 + 1e-4)


def test_k_scan_holds_the_small_denominator_ratios_and_an_even_grid():
    from fractions import Fraction

    from pegvib_opt.codesign.polish import k_scan_fractions

    f = k_scan_fractions(0.5, 1.5, 8)
    k = 0.5 + f
    assert (np.diff(f) > 0).all() and f[0] == 0.0 and f[-1] == 1.0
    for r in (Fraction(4, 5), Fraction(2, 3), Fraction(5, 4), Fraction(7, 6)):
        assert np.isclose(k, float(r), atol=1e-12).any(), r
    assert np.isclose(k, 0.5 + np.linspace(0, 1, 8)[3], atol=1e-12).any()
    assert not np.isclose(k, 0.55, atol=1e-6).any()  # 11/20: denominator > 6
    assert k_scan_fractions(0.5, 1.5, 0).size == 0
