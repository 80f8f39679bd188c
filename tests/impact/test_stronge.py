"""Stronge's energetic frictional impact (issue 26): oracles.

* μ = 0: identical to the paper's model and to Pinocchio's (frictionless) impulse dynamics;
* a free rigid body (no joint): a sphere and a rod striking a rough plane against the
  textbook closed forms (Stronge, *Impact Mechanics*, ch. 5), derived below;
* sticking: equals the plastic (perfectly sticking) impulse, checked against Pinocchio's
  impulse dynamics with the full 3-D contact Jacobian;
* energy never rises on random robots and states (μ up to 1, e in [0, 1]);
* the compiled and the vectorised kernels against the slow literal solve_ivp
  implementation and against each other; the
  in-regime derivative against central differences.
"""

import json
import math

import numpy as np
import pytest

from pegvib_opt.cli import main as cli_main
from pegvib_opt.errors import ParameterError
from pegvib_opt.impact.configuration import (
    ImpactConditions,
    configuration_grid,
    optimise_configuration,
)
from pegvib_opt.impact.law_comparison import claims_comparison, placement_radius_optimum
from pegvib_opt.impact.model import ImpactModel, impact_frame
from pegvib_opt.impact.placement import PlacementProblem, _placement_solver, worst_over_phi
from pegvib_opt.impact.scara import ScaraState, scara_impact_model
from pegvib_opt.impact.stronge import REGIMES, stronge_impulse, stronge_reference

from ._robots import pin_contact, random_robot

pin = pytest.importorskip("pinocchio")

DEG = math.pi / 180


def _pin_contact(robot, q, eTp):
    """Pinocchio's M, contact Jacobian (world-aligned, linear) and contact rotation."""
    model, data, Jc, R0p = pin_contact(robot, q, eTp)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    return model, data, Jc, R0p, M


@pytest.mark.parametrize("seed,kinds", [(31, "RRPR"), (32, "RPRRP"), (33, "PRRR"), (34, "RRRRRR")])
def test_mu_zero_equals_paper_and_pinocchio(seed, kinds):
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, len(kinds), kinds)
    m = ImpactModel.from_manipulator(robot)
    for _ in range(8):
        q, qd = rng.uniform(-3, 3, robot.n), rng.normal(size=robot.n)
        alpha, phi, e = rng.uniform(5, 85) * DEG, rng.uniform(0, 2 * math.pi), rng.uniform(0, 1)
        eTp = impact_frame(alpha, phi)
        model, data, Jc, R0p, _ = _pin_contact(robot, q, eTp)
        Jn = (R0p[:, 0] @ Jc).reshape(1, -1)
        if (Jn @ qd)[0] <= 0:
            qd = -qd
        vplus = pin.impulseDynamics(model, data, q, qd, Jn, e, 0.0).copy()
        a = m.evaluate(q, qd, alpha_rad=alpha, phi_rad=phi, e=e, mu=0.0)
        b = m.evaluate(q, qd, alpha_rad=alpha, phi_rad=phi, e=e, mu=0.0, impact_law="stronge")
        scale = np.abs(qd).max()
        assert b.regime == "frictionless" and b.Pt_Ns == 0.0 and b.Ptp_Ns == 0.0
        assert np.abs(np.array(b.qd_post) - a.qd_post).max() <= 1e-12 * scale
        assert abs(b.Pn_Ns - a.Pn_Ns) <= 1e-12 * a.Pn_Ns
        # Pinocchio: its own M and Jacobian; the difference is the rounding of two codes
        # (at most 6e-14 here)
        assert np.abs(np.array(b.qd_post) - vplus).max() <= 1e-12 * scale
        assert math.isclose(b.Pn_Ns, -data.impulse_c[0], rel_tol=1e-12)


def _skew(r):
    return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def _free_body_W(m, I_body, r):
    """Contact-space inverse inertia of a free rigid body (mass m, inertia I about the
    centre of mass, contact point at r from it): the velocity change of the contact
    point per unit impulse P is P/m + (I⁻¹ (r × P)) × r, i.e. W = 1/m − [r]× I⁻¹ [r]×."""
    S = _skew(r)
    return np.eye(3) / m - S @ np.linalg.solve(I_body, S)


def test_sphere_on_rough_plane_closed_form():
    """Solid sphere (I = 2/5 m R²) hitting a plane, contact below the centre: W_nt = 0,
    so the normal impulse is Newton's (1 + e) m v_n (energetic = kinematic here) and
    the slip, decoupled, stops when μ p_n reaches (2/7) m |v_T| (W_tt = 7/(2m)): then it
    rolls. P_T = min(μ (1 + e) m v_n, (2/7) m |v_T|) opposite to the slip."""
    m, R = 2.0, 0.1
    I_body = 0.4 * m * R * R * np.eye(3)
    W = _free_body_W(m, I_body, np.array([-R, 0, 0]))  # n = axis 0 points into the plane
    assert np.allclose(W, np.diag([1 / m, 3.5 / m, 3.5 / m]))
    rng = np.random.default_rng(0)
    for _ in range(40):
        vn, vT = rng.uniform(0.1, 2.0), rng.normal(size=2)
        mu, e = rng.uniform(0, 1), rng.uniform(0, 1)
        o = stronge_impulse(W, [vn, *vT], mu, e)
        p = o["p"][0]
        Pn = (1 + e) * m * vn
        PT = min(mu * Pn, 2 / 7 * m * np.linalg.norm(vT))
        assert math.isclose(p[0], Pn, rel_tol=1e-12)
        assert np.allclose(p[1:], PT * vT / np.linalg.norm(vT), rtol=1e-8, atol=1e-9 * Pn)
        rolls = mu * Pn > 2 / 7 * m * np.linalg.norm(vT)
        assert REGIMES[int(o["regime"][0])] == ("slide-stick" if rolls else "slide")


def _rod_closed_form(a, b, c, vn, vt, mu, e):
    """Planar impact (n, t) with W = [[a, b], [b, c]], vt > 0, by Stronge's piecewise
    solution: slip with dp_t/dp_n = μ; u_n = vn − (a + bμ) p, u_t = vt − (b + cμ) p. If
    u_t reaches 0 at p_s = vt/(b + cμ) (b + cμ > 0) before the end, the contact sticks
    when |b/c| ≤ μ (dp_t/dp_n = −b/c, du_n/dp = −(a − b²/c)) or reverses (dp_t/dp_n =
    −μ, du_n/dp = −(a − bμ)). Compression ends at u_n = 0 (work W_c = ∫u_n dp); the
    impact ends when the normal work returns e² W_c: ∫ u_n dp = (1 − e²) W_c."""
    phases = []  # (slope of u_n, dp_t/dp_n, length or None for the last)
    k1 = a + b * mu
    ps = vt / (b + c * mu) if b + c * mu > 0 else math.inf
    if abs(b / c) <= mu:
        k2, r2 = a - b * b / c, -b / c
    else:
        k2, r2 = a - b * mu, -mu
    # normal work along the path as a function of p (piecewise quadratic)
    def state(p):
        if p <= ps:
            return vn - k1 * p, vn * p - k1 * p * p / 2
        un_s, w_s = vn - k1 * ps, vn * ps - k1 * ps * ps / 2
        s = p - ps
        return un_s - k2 * s, w_s + un_s * s - k2 * s * s / 2
    # compression end
    pc = vn / k1 if vn / k1 <= ps else ps + (vn - k1 * ps) / k2
    Wc = state(pc)[1]
    target = (1 - e * e) * Wc
    # end: w(p) = target with p >= pc, solved on the piece that contains it
    def solve_piece(p0, un0, w0, k):
        return p0 + (un0 + math.sqrt(max(un0 * un0 + 2 * k * (w0 - target), 0.0))) / k
    pf = solve_piece(0.0, vn, 0.0, k1)
    if pf > ps:
        un_s, w_s = state(ps)
        pf = solve_piece(ps, un_s, w_s, k2)
    pt = mu * min(pf, ps) + (r2 * (pf - ps) if pf > ps else 0.0)
    del phases
    return pf, pt, ("slide" if pf <= ps else ("slide-stick" if abs(b / c) <= mu else "slide-reslide"))


def test_rod_on_rough_plane_closed_form():
    """Uniform rod (length L, mass m, I = m L²/12 about axes ⟂ the rod) lying in the
    n-t plane at angle θ to the surface strikes it with its end: the problem stays
    planar (W_t'n = W_t't = 0) and Stronge's piecewise closed form holds: sliding,
    slip then stick, slip reversal — all three occur over the sampled (θ, μ, v)."""
    m, L = 1.5, 0.8
    I_body = np.diag([1e-6 * m * L * L, m * L * L / 12, m * L * L / 12])  # rod along body x
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(120):
        th = rng.uniform(5, 85) * DEG
        # rod axis in (n, t): pointing away from the plane (−n) and along t
        axis = np.array([-math.sin(th), math.cos(th), 0.0])
        Rb = np.column_stack([axis, np.cross([0, 0, 1.0], axis), [0, 0, 1.0]])
        Iw = Rb @ I_body @ Rb.T
        W = _free_body_W(m, Iw, -axis * L / 2)
        assert abs(W[0, 2]) < 1e-12 and abs(W[1, 2]) < 1e-12
        vn, vt = rng.uniform(0.2, 2.0), rng.uniform(0.01, 2.0)
        mu, e = rng.uniform(0, 1), rng.uniform(0, 1)
        o = stronge_impulse(W, [vn, vt, 0.0], mu, e)
        pf, pt, regime = _rod_closed_form(W[0, 0], W[0, 1], W[1, 1], vn, vt, mu, e)
        assert math.isclose(o["p"][0, 0], pf, rel_tol=1e-8), (th, mu, e)
        assert math.isclose(o["p"][0, 1], pt, rel_tol=1e-7, abs_tol=1e-8 * pf)
        assert abs(o["p"][0, 2]) <= 1e-12 * pf
        assert REGIMES[int(o["regime"][0])] == regime
        seen.add(regime)
    assert seen == {"slide", "slide-stick", "slide-reslide"}


@pytest.mark.parametrize("seed,kinds", [(41, "RRPR"), (42, "RPRRPR"), (43, "RRRRRR")])
def test_sticking_equals_the_plastic_impulse(seed, kinds):
    """No initial slip and μ inside the cone that holds the contact: the contact sticks
    and the impulse is (1 + e) times the plastic one, p = (1 + e) W⁻¹ u0; with e = 0
    the post-impact contact velocity is zero — Pinocchio's impulse dynamics with the
    full 3-D contact Jacobian (e = 0, its own M and J)."""
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, len(kinds), kinds)
    m = ImpactModel.from_manipulator(robot)
    done = 0
    while done < 6:
        q = rng.uniform(-3, 3, robot.n)
        alpha, phi = rng.uniform(5, 85) * DEG, rng.uniform(0, 2 * math.pi)
        eTp = impact_frame(alpha, phi)
        model, data, Jc, R0p, M = _pin_contact(robot, q, eTp)
        if np.linalg.svd(Jc, compute_uv=False)[-1] < 1e-3:
            continue
        qd = np.linalg.pinv(Jc) @ (R0p[:, 0] * rng.uniform(0.1, 1.0))  # purely normal approach
        H = Jc.T @ R0p
        W = H.T @ np.linalg.solve(M, H)
        mu = 1.05 * np.linalg.norm(np.linalg.solve(W[1:, 1:], W[1:, 0])) + 1e-3
        for e in (0.0, rng.uniform(0, 1)):
            r = m.evaluate(q, qd, alpha_rad=alpha, phi_rad=phi, e=e, mu=mu, impact_law="stronge")
            assert r.regime == "stick"
            u0 = R0p.T @ Jc @ qd
            p = (1 + e) * np.linalg.solve(W, u0)
            # W⁻¹ amplifies the rounding difference of the two codes' M and J by cond(W)
            tol = 1e-12 * np.linalg.cond(W) * np.abs(p).max()
            assert np.abs(np.array([r.Pn_Ns, r.Pt_Ns, r.Ptp_Ns]) - p).max() <= tol
            if e == 0.0:
                vplus = pin.impulseDynamics(model, data, q, qd, Jc, 0.0, 0.0).copy()
                assert np.abs(np.array(r.qd_post) - vplus).max() <= 1e-12 * np.linalg.cond(W) * np.abs(qd).max()
                assert np.allclose([r.vn_post_m_s, r.vt_post_m_s, r.vtp_post_m_s], 0.0,
                                   atol=1e-10 * np.abs(u0).max())
        done += 1


def _energy_on_random_robots(n_robots, n_states, seed):
    rng = np.random.default_rng(seed)
    n_valid, worst = 0, -np.inf
    regimes = set()
    for _ in range(n_robots):
        n = int(rng.integers(2, 7))
        robot = random_robot(rng, n)
        m = ImpactModel.from_manipulator(robot)
        N = n_states
        o = m.evaluate_batch(rng.uniform(-3, 3, (N, n)), rng.normal(size=(N, n)),
                             alpha_rad=rng.uniform(2, 88, N) * DEG, phi_rad=rng.uniform(0, 2 * math.pi, N),
                             dx_m=rng.normal(size=N) * 0.05, dy_m=rng.normal(size=N) * 0.05,
                             e=rng.uniform(0, 1, N), mu=rng.uniform(0, 1, N), on_invalid="mask",
                             impact_law="stronge")
        assert not np.any(o["status"] == 5)
        ok = o["status"] == 0
        rel = (o["K_post"][ok] - o["K_pre"][ok]) / o["K_pre"][ok]
        n_valid += int(ok.sum())
        worst = max(worst, float(rel.max()) if rel.size else -np.inf)
        regimes |= {REGIMES[int(k)] for k in o["regime"][ok]}
    return n_valid, worst, regimes


# ~7 s with the compiled kernel (it was slow-marked at ~1.5 ms per impact): in the fast suite,
# as issue 26 asks (energy loss >= 0 on >= 10,000 random robots and states in `make test`)
def test_energy_never_rises_on_ten_thousand_random_robots_and_states():
    n_valid, worst, regimes = _energy_on_random_robots(50, 600, seed=8)
    assert n_valid >= 10_000
    assert worst <= 1e-9
    assert {"slide", "slide-stick", "slide-reslide"} <= regimes


@pytest.mark.parametrize("kernel", ["compiled", "vectorised"])
def test_kernel_matches_literal_solve_ivp_reference_in_3d(kernel):
    rng = np.random.default_rng(11)
    N = 25
    A = rng.normal(size=(N, 3, 3))
    W = A @ A.transpose(0, 2, 1) + 0.1 * np.eye(3)
    u0 = rng.normal(size=(N, 3))
    u0[:, 0] = np.abs(u0[:, 0]) + 0.05
    mu, e = rng.uniform(0, 1, N), rng.uniform(0, 1, N)
    o = stronge_impulse(W, u0, mu, e, kernel=kernel)
    assert np.all(o["energy_change_J"] <= 0)
    for i in range(N):
        ref = stronge_reference(W[i], u0[i], mu[i], e[i])
        assert np.abs(o["p"][i] - ref).max() <= 1e-8 * np.abs(ref).max()


def test_compiled_kernel_equals_the_vectorised_one():
    """The per-point numba kernel and the numpy kernel over the batch (same algorithm):
    equal regimes and impulses to 1e-9 of the impulse scale on random 3-D contacts
    (μ = 0, e = 0 and e = 1, no initial slip included; every regime occurs)."""
    rng = np.random.default_rng(12)
    N = 600
    A = rng.normal(size=(N, 3, 3))
    W = A @ A.transpose(0, 2, 1) + 0.05 * np.eye(3)
    u0 = rng.normal(size=(N, 3))
    u0[:, 0] = np.abs(u0[:, 0]) + 0.01
    u0[:20, 1:] = 0.0  # no initial slip: stick or re-slide from rest
    mu, e = rng.uniform(0, 1, N), rng.uniform(0, 1, N)
    mu[20:60], e[60:100], e[100:140] = 0.0, 0.0, 1.0
    a = stronge_impulse(W, u0, mu, e, kernel="compiled")
    b = stronge_impulse(W, u0, mu, e, kernel="vectorised")
    assert np.array_equal(a["regime"], b["regime"])
    assert set(a["regime"]) == set(REGIMES)
    scale = u0[:, 0] / W[:, 0, 0]
    assert np.all(np.abs(a["p"] - b["p"]).max(axis=1) <= 1e-9 * scale)
    assert np.array_equal(np.isnan(a["x_stop"]), np.isnan(b["x_stop"]))
    with pytest.raises(ParameterError, match="kernel must be one of"):
        stronge_impulse(W[0], u0[0], 0.2, 0.3, kernel="fast")


def test_in_regime_gradient_matches_central_differences():
    m = scara_impact_model()
    S = ScaraState(theta1_dot_rad_s=0.1, theta4_dot_rad_s=0.5)
    base = dict(alpha_rad=0.7, phi_rad=0.3, e=0.6, mu=0.3, impact_law="stronge")
    for out, attr in (("Pn", "Pn_Ns"), ("gamma", "gamma_rad"), ("Pt", "Pt_Ns")):
        g = m.gradient(out, S.q, S.qd, **base)
        reg = g["regime"]

        def f(q=S.q, qd=S.qd, reg=reg, attr=attr, **k):
            r = m.evaluate(q, qd, **{**base, **k})
            assert r.regime == reg  # the differences stay inside the regime
            return getattr(r, attr)

        h = 1e-6
        for key in ("alpha_rad", "e", "mu"):
            fd = (f(**{key: base[key] + h}) - f(**{key: base[key] - h})) / (2 * h)
            assert math.isclose(float(g[key.split("_")[0]][0]), fd, rel_tol=1e-5, abs_tol=1e-8)
        for j in (1, 3):
            dq = np.zeros(4)
            dq[j] = h
            fd = (f(q=S.q + dq) - f(q=S.q - dq)) / (2 * h)
            assert math.isclose(float(g["q"][j]), fd, rel_tol=1e-5, abs_tol=1e-8)
            fd = (f(qd=S.qd + dq) - f(qd=S.qd - dq)) / (2 * h)
            assert math.isclose(float(g["qd"][j]), fd, rel_tol=1e-5, abs_tol=1e-8)


def test_switch_errors_and_refusals():
    m = scara_impact_model()
    S = ScaraState()
    with pytest.raises(ParameterError, match="impact_law must be one of"):
        m.evaluate(S.q, S.qd, alpha_rad=0.7, impact_law="coulomb")
    with pytest.raises(ParameterError, match="mu_prime must equal mu"):
        m.evaluate(S.q, S.qd, alpha_rad=0.7, mu=0.2, mu_prime=0.3, impact_law="stronge")
    with pytest.raises(ParameterError, match="mu_prime must equal mu"):
        ImpactConditions(mu=0.2, mu_prime=0.1, impact_law="stronge")
    with pytest.raises(ParameterError, match="needs impact_law='paper'"):  # the IPOPT epigraph NLP itself
        _placement_solver(PlacementProblem(cond=ImpactConditions(impact_law="stronge")), 1, 8)


@pytest.mark.slow
def test_configuration_optimum_under_stronge_no_worse_than_its_grid():
    """IPOPT through the Callback (in-regime Jacobian, limited-memory Hessian) finds a
    configuration no worse than the best point of a grid under the same law, and the
    optimum is a valid impact without an energy gain."""
    cond = ImpactConditions(impact_law="stronge")
    o = optimise_configuration(cond, n_starts=1)
    g = configuration_grid(cond, n=9)
    assert o.Pn_Ns <= g.Pn_Ns.min() * (1 + 1e-9)
    assert not o.energy_gain


def test_cli_impact_law_stronge_json(capsys):
    assert cli_main(["impact", "--impact-law", "stronge", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["impact_law"] == "stronge" and d["regime"] in REGIMES.values()
    assert d["kinetic_energy_post_J"] <= d["kinetic_energy_pre_J"]
    assert cli_main(["impact", "--json"]) == 0
    p = json.loads(capsys.readouterr().out)
    assert p["impact_law"] == "paper" and "regime" not in p
    assert d["Pn_Ns"] != p["Pn_Ns"]


def test_placement_radius_optimum_is_no_worse_than_a_denser_scan():
    """The 1-D min-max placement (contact on the joint-4 axis) under each law: the
    refined optimum is no worse than any point of a denser radius scan (same φ samples),
    and its verified worst case over the continuous φ is at least the sampled one."""
    for law in ("paper", "stronge"):
        cond = ImpactConditions(impact_law=law, allow_energy_gain=True, mu_prime=None)
        o = placement_radius_optimum(cond, n_radius=9, n_phi=8, n_check=16)
        prob = PlacementProblem(cond=cond, n_phi=8)
        a1, a2 = cond.params.a1_m, cond.params.a2_m
        r = np.linspace(o.radius_m - 0.05, o.radius_m + 0.05, 21)
        t2 = o.branch * np.arccos(np.clip((r * r - a1 * a1 - a2 * a2) / (2 * a1 * a2), -1, 1))
        dense = worst_over_phi(prob, t2, np.zeros_like(t2))[0]
        at = worst_over_phi(prob, np.array([o.theta2_rad]), np.zeros(1))[0][0]
        assert at <= np.nanmin(dense) * (1 + 1e-6)
        assert o.worst_objective >= at * (1 - 1e-12)


def test_claims_comparison_marks_flips():
    import pandas as pd

    a = pd.DataFrame({"claim": ["x", "y"], "verdict": ["holds", "partly"], "ours": ["1", "2"], "our_value": [1, 2]})
    b = pd.DataFrame({"claim": ["x", "y"], "verdict": ["holds", "contradicted"], "ours": ["1", "3"],
                      "our_value": [1, 3]})
    c = claims_comparison({"paper": a, "stronge": b})
    assert list(c.flips) == [False, True]


def test_codesign_worst_case_runs_under_either_law():
    from pegvib_opt.codesign.problem import worst_case_impact
    from pegvib_opt.workflows.codesign import problem_from_config

    q = np.array([0.0, 1.4, 0.2, 0.3])
    res = {}
    for law in ("paper", "stronge"):
        prob = problem_from_config({"impact": {"impact_law": law, "n_phi": 12}})
        assert prob.cond.impact_law == law
        res[law] = w = worst_case_impact(prob, 45 * DEG, q)
        assert w.impact_law == law and w.n_invalid == 0 and np.isfinite(w.worst_Pn_Ns)
    assert res["stronge"].n_energy_gain == 0
    assert res["stronge"].worst_Pn_Ns != res["paper"].worst_Pn_Ns
    with pytest.raises(ParameterError, match="mu_prime must equal mu"):
        problem_from_config({"impact": {"impact_law": "stronge", "mu": 0.2, "mu_prime": 0.3}})


def test_placement_study_refuses_anisotropic_stronge_before_any_work(tmp_path):
    from pegvib_opt.workflows import placement as wp

    with pytest.raises(ParameterError, match="mu_prime must equal mu"):
        wp.run({"conditions": {"impact_law": "stronge", "mu_prime": 0.3}}, tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()
