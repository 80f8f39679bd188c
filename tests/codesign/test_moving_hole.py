"""Co-design with the hole moving (issue 23): the worst case over the table's velocities
at first contact, the guaranteed upper bracket of the time objective, the resonance cap,
the verification's dominance margin."""

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from pegvib_opt.codesign.problem import (
    CoDesignProblem,
    evaluate_design,
    impact_over_velocities,
    omega_limits,
    paper_design,
    search_outcome,
    worst_case_impact,
)
from pegvib_opt.codesign.verify import dominance_table, hypervolumes
from pegvib_opt.impact.placement import inverse_kinematics
from pegvib_opt.impact.scara import scara_impact_model
from pegvib_opt.units import DEG, MM

P = CoDesignProblem(n_phi=24)


def _q(problem, d):
    t1, t2 = inverse_kinematics(d.hole_x_m, d.hole_y_m, problem.cond.params, branch=d.elbow)
    return [float(t1), float(t2), problem.d3_m, d.theta4_rad]


def test_affine_response_equals_the_model_with_the_hole_moving():
    """Independent check: the per-φ affine synthesis against evaluate_batch called with
    each hole velocity (its own relative-velocity conversion)."""
    d = paper_design()
    q = _q(P, d)
    rng = np.random.default_rng(3)
    V = rng.uniform(-0.03, 0.03, size=(5, 2))
    o = impact_over_velocities(P, d.alpha_rad, q, V)
    m = scara_impact_model()
    c = P.cond
    phis = np.append(P.phis, P.phi_nominal_rad)
    for j, v in enumerate(V):
        ref = m.evaluate_batch(np.asarray(q), c.qd, alpha_rad=d.alpha_rad, phi_rad=phis, e=c.e,
                               mu=c.mu, mu_prime=c.mup, on_invalid="mask",
                               hole_velocity_m_s=[v[0], v[1], 0.0])
        ok = ref["status"] == 0
        np.testing.assert_array_equal(o["valid"][:, j], ok)
        np.testing.assert_allclose(o["Pn"][ok, j], ref["Pn"][ok], rtol=1e-8)
        np.testing.assert_allclose(o["gamma"][ok, j], ref["gamma"][ok], rtol=1e-8, atol=1e-10)
        gain = ref["K_post"] > ref["K_pre"] * (1 + 1e-9)
        np.testing.assert_array_equal(o["energy_gain"][ok, j], gain[ok])


def test_at_rest_is_the_old_worst_case():
    d = paper_design()
    q = _q(P, d)
    im = worst_case_impact(P, d.alpha_rad, q)  # no velocities: at rest
    c = P.cond
    ref = scara_impact_model().evaluate_batch(np.asarray(q), c.qd, alpha_rad=d.alpha_rad,
                                              phi_rad=P.phis, e=c.e, mu=c.mu, mu_prime=c.mup,
                                              on_invalid="mask")
    ok = ref["status"] == 0
    assert im.worst_Pn_Ns == pytest.approx(ref["Pn"][ok].max(), rel=1e-9)
    assert im.worst_gamma_rad == pytest.approx(ref["gamma"][ok].max(), rel=1e-9)
    assert im.n_invalid == int((~ok).sum())
    still = evaluate_design(P.replace(moving_hole=False), d)
    assert still.impact.worst_Pn_Ns == pytest.approx(im.worst_Pn_Ns, rel=1e-12)


def test_hull_reduction_is_exact_for_the_worst_case():
    """The worst case over the hull vertices of the first-contact velocities equals the
    worst case over every engaged cell's velocity."""
    d = replace(paper_design(), chamfer_width_m=3.0 * MM)
    pr = P.replace(resolution_div=16)
    so = search_outcome(pr, d.alpha_rad, d.chamfer_width_m, 4.0, d.k, d.theta_rad)
    from pegvib_opt.codesign import problem as mod
    from pegvib_opt.paths.trajectories import LissajousPath
    from pegvib_opt.search.vibration import amplitudes

    ph = pr.peg_hole(d.alpha_rad, d.chamfer_width_m)
    tol = ph.tolerance_box()
    amp = amplitudes(pr.uncertainty, tol)
    path = LissajousPath(amp.a_m, amp.b_m, 4.0, d.k, d.theta_rad)
    grid = mod._grid(pr.uncertainty, tol.tx_m / pr.resolution_div)
    f = mod._first_hit(path, tol, grid, pr.t_max_s)
    t = f[np.isfinite(f)]
    vx, vy = path.velocity(t)
    V = -np.column_stack([vx, vy])
    V[t == 0] = 0.0
    assert len(so.hole_velocities_m_s) < len(V)
    q = _q(pr, d)
    full = worst_case_impact(pr, d.alpha_rad, q, V)
    hull = worst_case_impact(pr, d.alpha_rad, q, so.hole_velocities_m_s)
    assert hull.worst_Pn_Ns == pytest.approx(full.worst_Pn_Ns, rel=1e-12)
    assert hull.worst_gamma_rad == pytest.approx(full.worst_gamma_rad, rel=1e-12)
    assert so.hole_speed_max_m_s == pytest.approx(np.hypot(V[:, 0], V[:, 1]).max(), rel=1e-12)


def test_moving_hole_changes_the_paper_design_and_pairing_orders_the_worst_case():
    d = paper_design()
    r = [evaluate_design(P.replace(**kw), d) for kw in (
        dict(moving_hole=False), dict(contact_spread_deg=0.0), dict(contact_spread_deg=45.0),
        dict(contact_spread_deg=180.0))]
    pn = [x.impact.worst_Pn_Ns for x in r]
    assert pn[3] > pn[0] * 1.05  # the table's motion matters
    assert pn[1] <= pn[2] + 1e-12 <= pn[3] + 2e-12  # a wider pairing is a superset
    assert r[3].hole_speed_max_m_s > 0.01


def test_time_objective_is_the_guaranteed_upper_bracket():
    d = paper_design()
    r = evaluate_design(P, d)
    assert r.objectives[0] == r.time_upper_s >= r.time_estimate_s
    # the upper bracket at a coarse resolution bounds a finer estimate too
    fine = evaluate_design(P.replace(resolution_div=80), d)
    assert r.time_upper_s >= fine.time_estimate_s
    assert fine.time_upper_s <= r.time_upper_s + 1e-9 or fine.time_upper_s >= fine.time_estimate_s


def test_resonance_cap_from_the_mount_by_default():
    p = CoDesignProblem(mount_stiffness_n_m=400.0, mount_mass_kg=4.0)  # omega_n = 10 rad/s
    lim = omega_limits(p, 45 * DEG, 4.0 * MM, 1.1)
    assert lim.resonance_rad_s == pytest.approx(5.0)
    assert lim.binding == "resonance (Eq 3.10)" and lim.upper_rad_s == pytest.approx(5.0)
    assert CoDesignProblem().omega_n_rad_s == pytest.approx(math.sqrt(40_000 / 5.0))
    assert CoDesignProblem(natural_frequency_rad_s=3.0).omega_n_rad_s == 3.0


def test_dominance_margin_and_hypervolume():
    cols = ["t", "p", "g"]
    front = pd.DataFrame({"t": [1.0, 2.0], "p": [2.0, 1.0], "g": [1.0, 1.0]})
    verif = pd.DataFrame({"t": [0.9, 2.0, 0.5], "p": [2.0, 1.0, 3.0], "g": [1.0, 0.99, 1.0],
                          "feasible": [True, True, True], "source": ["a", "b", "c"]})
    D = dominance_table(front, verif, cols, margin_target=0.005)
    assert D.margin_rel.tolist() == pytest.approx([0.1, 0.01])
    assert D.beyond_target.tolist() == [True, True]
    assert D.best_source.tolist() == ["a", "b"]
    hv = hypervolumes(front, verif, cols)
    assert hv["hv_verification"] > hv["hv_front"] > 0
    assert hv["hv_union"] == pytest.approx(hv["hv_verification"])
    same = dominance_table(front, front.assign(feasible=True, source="x"), cols)
    assert (same.margin_rel == 0).all() and (same.n_dominating == 0).all()
