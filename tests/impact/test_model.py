"""Impact model against Pinocchio's impulseDynamics and analytic identities."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pegvib_opt.errors import ModelError, ParameterError
from pegvib_opt.impact.model import ImpactModel, impact_frame
from pegvib_opt.impact.scara import (
    ScaraParameters,
    ScaraState,
    scara_impact_model,
    scara_manipulator,
)

from ._robots import pin_contact as _pin_contact
from ._robots import random_robot

pin = pytest.importorskip("pinocchio")

DEG = math.pi / 180


@pytest.mark.parametrize("seed,kinds", [(11, "RRPR"), (12, "RPRRP"), (13, "PRRR"), (14, "RRRRRR"), (15, "RPR")])
def test_mu_zero_matches_pinocchio_impulse_dynamics(seed, kinds):
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, len(kinds), kinds)
    model_ = ImpactModel.from_manipulator(robot)
    checked = 0
    for _ in range(12):
        q, qd = rng.uniform(-3, 3, robot.n), rng.normal(size=robot.n)
        alpha, phi = rng.uniform(5, 85) * DEG, rng.uniform(0, 2 * math.pi)
        dx, dy, e = rng.normal() * 0.05, rng.normal() * 0.05, rng.uniform(0, 1)
        eTp = impact_frame(alpha, phi, dx_m=dx, dy_m=dy)
        model, data, Jc, R0p = _pin_contact(robot, q, eTp)
        Jn = (R0p[:, 0] @ Jc).reshape(1, -1)
        if (Jn @ qd)[0] <= 0:
            qd = -qd
        vplus = pin.impulseDynamics(model, data, q, qd, Jn, e, 0.0).copy()
        lam = data.impulse_c.copy()
        r = model_.evaluate(q, qd, alpha_rad=alpha, phi_rad=phi, e=e, mu=0.0, dx_m=dx, dy_m=dy)
        assert np.allclose(r.qd_post, vplus, rtol=1e-9, atol=1e-9 * np.abs(qd).max())
        # Pinocchio's λ is along +n (the paper's P_n); we report the compressive -P·n
        assert math.isclose(r.Pn_Ns, -lam[0], rel_tol=1e-9)
        assert r.Pt_Ns == 0.0 and r.Ptp_Ns == 0.0
        checked += 1
    assert checked == 12


def test_scara_mu_zero_matches_pinocchio():
    robot = scara_manipulator()
    m = scara_impact_model()
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = np.array([rng.uniform(-3, 3), rng.uniform(0.3, 2.8), 0.2, rng.uniform(-3, 3)])
        qd = np.array([rng.normal() * 0.2, rng.normal() * 0.2, 0.05, rng.normal()])
        alpha, phi, e = rng.uniform(10, 80) * DEG, rng.uniform(0, 6.28), rng.uniform(0, 1)
        eTp = impact_frame(alpha, phi)
        model, data, Jc, R0p = _pin_contact(robot, q, eTp)
        Jn = (R0p[:, 0] @ Jc).reshape(1, -1)
        if (Jn @ qd)[0] <= 0:
            continue
        vplus = pin.impulseDynamics(model, data, q, qd, Jn, e, 0.0).copy()
        r = m.evaluate(q, qd, alpha_rad=alpha, phi_rad=phi, e=e, mu=0.0)
        assert np.allclose(r.qd_post, vplus, rtol=1e-9, atol=1e-12)
        assert math.isclose(r.Pn_Ns, -data.impulse_c[0], rel_tol=1e-9)


@pytest.mark.parametrize("seed,kinds", [(21, "RRPR"), (22, "RPRRP"), (23, "PRRRRR")])
def test_friction_system_matches_pinocchio_built_system(seed, kinds):
    """μ, μ' > 0: solve M Δq̇ = Jcᵀ R P, nᵀJc q̇' = -e nᵀJc q̇, P_t = μP_n, P_t' = μ'P_n with
    Pinocchio's M and contact Jacobian (numpy solve), compare with the CasADi model."""
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, len(kinds), kinds)
    model_ = ImpactModel.from_manipulator(robot)
    n = robot.n
    done = 0
    while done < 8:
        q, qd = rng.uniform(-3, 3, n), rng.normal(size=n)
        alpha, phi, e = rng.uniform(5, 85) * DEG, rng.uniform(0, 6.28), rng.uniform(0, 1)
        mu, mup, dx, dy = rng.uniform(0, 0.4), rng.uniform(0, 0.4), rng.normal() * 0.05, rng.normal() * 0.05
        eTp = impact_frame(alpha, phi, dx_m=dx, dy_m=dy)
        model, data, Jc, R0p = _pin_contact(robot, q, eTp)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        if R0p[:, 0] @ Jc @ qd <= 0:
            qd = -qd
        A = np.zeros((n + 3, n + 3))
        A[:n, :n], A[:n, n:] = M, -(Jc.T @ R0p)
        A[n, :n] = R0p[:, 0] @ Jc
        A[n + 1, n], A[n + 1, n + 1], A[n + 2, n], A[n + 2, n + 2] = mu, -1, mup, -1
        b = np.concatenate([M @ qd, [-e * (R0p[:, 0] @ Jc @ qd), 0, 0]])
        x = np.linalg.solve(A, b)
        if x[n] >= 0:  # friction pushes the normal impulse the wrong way: not an impact
            continue
        r = model_.evaluate(q, qd, alpha_rad=alpha, phi_rad=phi, e=e, mu=mu, mu_prime=mup, dx_m=dx, dy_m=dy,
                            allow_energy_gain=True)  # the paper's friction law as printed
        assert np.allclose(r.qd_post, x[:n], rtol=1e-9, atol=1e-9 * np.abs(qd).max())
        assert np.allclose([r.Pn_Ns, r.Pt_Ns, r.Ptp_Ns], -x[n:], rtol=1e-9)
        v2 = R0p.T @ Jc @ x[:n]
        assert np.allclose([r.vn_post_m_s, r.vt_post_m_s, r.vtp_post_m_s], v2, rtol=1e-8, atol=1e-12)
        done += 1


def test_impact_frame_orthonormal_and_geometry():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, ph = rng.uniform(1, 89) * DEG, rng.uniform(-7, 7)
        T = impact_frame(a, ph, dx_m=0.3, dy_m=-0.2)
        R = T[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-14) and math.isclose(np.linalg.det(R), 1.0)
        assert np.allclose(T[:3, 3], [0.3, -0.2, 0.0]) and np.allclose(T[3], [0, 0, 0, 1])
        # n makes the angle alpha with the end-effector z axis; t' is horizontal (Fig 2.4)
        assert math.isclose(R[2, 0], math.cos(a), abs_tol=1e-14)
        assert math.isclose(R[2, 2], 0.0, abs_tol=1e-14)
        # columns t and t' agree with the paper's printed matrix (its first column is the garbled one)
        assert np.allclose(R[:, 1], [-math.cos(a) * math.sin(ph), -math.cos(a) * math.cos(ph), math.sin(a)])
        assert np.allclose(R[:, 2], [math.cos(ph), -math.sin(ph), 0.0])


S = ScaraState()


@given(e=st.floats(0, 1), alpha=st.floats(5, 85), phi=st.floats(0, 6.283),
       th2=st.floats(0.2, 2.9), th4=st.floats(-3, 3), w1=st.floats(-0.5, 0.5), w2=st.floats(-0.5, 0.5),
       w4=st.floats(-2, 2))
def test_restitution_and_energy_mu_zero(e, alpha, phi, th2, th4, w1, w2, w4):
    m = scara_impact_model()
    q, qd = np.array([0.3, th2, 0.2, th4]), np.array([w1, w2, 0.05, w4])
    try:
        r = m.evaluate(q, qd, alpha_rad=alpha * DEG, phi_rad=phi, e=e, mu=0.0)
    except ModelError as exc:
        assert "no impact" in str(exc)
        return
    assert math.isclose(r.vn_post_m_s, -e * r.vn_pre_m_s, rel_tol=1e-9, abs_tol=1e-14)
    assert r.kinetic_energy_post_J <= r.kinetic_energy_pre_J * (1 + 1e-12)
    # energy lost is exactly the normal impulse's work: ΔK = P·(v+v')/2 = -Pn (1-e) vn / 2
    dK = r.kinetic_energy_post_J - r.kinetic_energy_pre_J
    # rounding of K itself is ~1e-16 K_pre, so the absolute tolerance scales with K_pre
    assert math.isclose(dK, -r.Pn_Ns * (1 - e) * r.vn_pre_m_s / 2, rel_tol=1e-7,
                        abs_tol=1e-12 * max(1.0, r.kinetic_energy_pre_J))


@given(e=st.floats(0, 1), alpha=st.floats(5, 85), phi=st.floats(0, 6.283), th2=st.floats(0.2, 2.9),
       mu=st.floats(0, 0.6))
def test_energy_with_friction_along_t_only(e, alpha, phi, th2, mu):
    """With μ' = 0 and vertical insertion the fixed-direction friction opposes sliding
    whenever v_t + v_t' >= 0; then ΔK = work of P <= 0."""
    m = scara_impact_model()
    r = m.evaluate(np.array([0, th2, 0.2, 0.0]), S.qd, alpha_rad=alpha * DEG, phi_rad=phi, e=e, mu=mu,
                   mu_prime=0.0, allow_energy_gain=True)
    dK = r.kinetic_energy_post_J - r.kinetic_energy_pre_J
    work = -(r.Pn_Ns * (r.vn_pre_m_s + r.vn_post_m_s) + r.Pt_Ns * (r.vt_pre_m_s + r.vt_post_m_s)) / 2
    assert math.isclose(dK, work, rel_tol=1e-7, abs_tol=1e-14)
    if r.vt_pre_m_s + r.vt_post_m_s >= 0:
        assert dK <= 1e-15


@given(e=st.floats(0, 1), alpha=st.floats(5, 85), phi=st.floats(0, 6.283), th2=st.floats(0.2, 2.9),
       mu=st.floats(0, 0.5), mup=st.floats(0, 0.5), dx=st.floats(-0.05, 0.05))
def test_eq_2_9_and_2_15_and_friction(e, alpha, phi, th2, mu, mup, dx):
    m = scara_impact_model()
    p = ScaraParameters()
    a = alpha * DEG
    try:
        r = m.evaluate(np.array([0, th2, 0.2, 0.4]), S.qd, alpha_rad=a, phi_rad=phi, e=e, mu=mu,
                       mu_prime=mup, dx_m=dx, allow_energy_gain=True)
    except ModelError as exc:
        assert "friction" in str(exc)
        return
    dd3 = r.qd_post[2] - S.qd[2]
    # Eq 2.9 (paper signs P = -our compressive impulses): 2 m3 Δḋ3 = cos α P_n + sin α P_t
    assert math.isclose(2 * p.m3_kg * dd3, -(math.cos(a) * r.Pn_Ns + math.sin(a) * r.Pt_Ns),
                        rel_tol=1e-9, abs_tol=1e-13)
    # Eq 2.15
    assert math.isclose(r.Pn_Ns, -2 * p.m3_kg * dd3 / (math.cos(a) + mu * math.sin(a)), rel_tol=1e-9)
    assert math.isclose(r.Pt_Ns, mu * r.Pn_Ns, rel_tol=1e-12, abs_tol=1e-300)
    assert math.isclose(r.Ptp_Ns, mup * r.Pn_Ns, rel_tol=1e-12, abs_tol=1e-300)
    assert math.isclose(r.vn_post_m_s, -e * r.vn_pre_m_s, rel_tol=1e-9, abs_tol=1e-14)
    assert 0 <= r.gamma_rad <= math.pi
    # Eq 2.22: γ = atan(-v_n'/v_t'), the angle of the post-impact tip velocity to the chamfer
    if e > 1e-6:
        assert math.isclose(math.tan(r.gamma_rad), -r.vn_post_m_s / r.vt_post_m_s, rel_tol=1e-6)


def test_literal_system_solution():
    m = scara_impact_model()
    A, b, x = m.system(np.array([0.1, 1.0, 0.2, 0.5]), np.array([0.1, -0.2, 0.05, 0.3]),
                       alpha_rad=40 * DEG, phi_rad=1.0, e=0.4, mu=0.2, mu_prime=0.1, dx_m=0.02)
    assert A.shape == (7, 7)
    assert np.allclose(A @ x, b, atol=1e-12)
    assert np.allclose(np.linalg.solve(A, b), x, rtol=1e-9, atol=1e-12)
    # structure of Eq 2.14: row 3 only couples ḋ3', P_n, P_t; rows 6-7 are the friction laws
    assert np.allclose(A[2, [0, 1, 3, 6]], 0) and np.allclose(A[5], [0, 0, 0, 0, 0.2, -1, 0])


def _fd(f, x, h):
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.mark.parametrize("out", ["Pn", "gamma", "vt_post"])
def test_gradients_match_finite_differences(out):
    m = scara_impact_model()
    q, qd = np.array([0.2, 1.1, 0.2, 0.3]), np.array([0.1, -0.1, 0.05, 0.2])
    kw = dict(alpha_rad=35 * DEG, phi_rad=0.7, e=0.3, mu=0.2, mu_prime=0.15, dx_m=0.02, dy_m=-0.01)
    g = m.gradient(out, q, qd, **kw)
    attr = {"Pn": "Pn_Ns", "gamma": "gamma_rad", "vt_post": "vt_post_m_s"}[out]

    def val(**over):
        args = dict(kw)
        qq, qqd, prm = over.pop("q", q), over.pop("qd", qd), over.pop("params", None)
        args.update(over)
        return getattr(m.evaluate(qq, qqd, params=prm, **args), attr)

    for i in range(4):
        ei = np.eye(4)[i]
        assert math.isclose(g["q"][i], _fd(lambda h, ei=ei: val(q=q + h * ei), 0, 1e-6), rel_tol=1e-5, abs_tol=1e-8)
        assert math.isclose(g["qd"][i], _fd(lambda h, ei=ei: val(qd=qd + h * ei), 0, 1e-6), rel_tol=1e-5, abs_tol=1e-8)
    for k, key in [("alpha", "alpha_rad"), ("phi", "phi_rad"), ("e", "e"), ("mu", "mu"),
                   ("mu_prime", "mu_prime"), ("dx", "dx_m"), ("dy", "dy_m")]:
        fd = _fd(lambda h, key=key: val(**{key: kw[key] + h}), 0, 1e-6)
        assert math.isclose(g[k][0], fd, rel_tol=1e-5, abs_tol=1e-8), k
    pv = ScaraParameters().vector()
    for i in (0, 1, 5, 9, 13, 15):
        ei = np.eye(pv.size)[i]
        fd = _fd(lambda h, ei=ei: val(params=pv + h * ei), 0, 1e-6)
        assert math.isclose(g["p"][i], fd, rel_tol=1e-5, abs_tol=1e-8)


def test_batch_equals_single():
    m = scara_impact_model()
    rng = np.random.default_rng(1)
    N = 37
    q = np.column_stack([rng.uniform(-1, 1, N), rng.uniform(0.3, 2.8, N), np.full(N, 0.2), rng.uniform(-2, 2, N)])
    alpha = rng.uniform(10, 80, N) * DEG
    out = m.evaluate_batch(q, S.qd, alpha_rad=alpha, phi_rad=0.3, e=0.5, mu=0.1, chunk=16)
    for i in (0, 15, 16, 36):
        r = m.evaluate(q[i], S.qd, alpha_rad=alpha[i], phi_rad=0.3, e=0.5, mu=0.1)
        assert math.isclose(out["Pn"][i], r.Pn_Ns, rel_tol=1e-12)
        assert math.isclose(out["gamma"][i], r.gamma_rad, rel_tol=1e-12)
        assert np.allclose(out["qd_post"][i], r.qd_post)
    assert (out["status"] == 0).all()


@pytest.mark.parametrize("kw,word", [
    ({"e": 1.2}, "e \\(coefficient of restitution\\)"), ({"e": -0.1}, "restitution"),
    ({"mu": -0.1}, "mu"), ({"mu_prime": -1.0}, "mu_prime"), ({"alpha_rad": 0.0}, "alpha"),
    ({"alpha_rad": math.pi / 2}, "alpha"), ({"alpha_rad": float("nan")}, "alpha"),
    ({"phi_rad": float("inf")}, "phi"), ({"e": float("nan")}, "restitution"),
])
def test_bad_input_raises_parameter_error(kw, word):
    m = scara_impact_model()
    args = dict(alpha_rad=45 * DEG, phi_rad=0.0, e=0.3, mu=0.2)
    args.update(kw)
    with pytest.raises(ParameterError, match=word):
        m.evaluate(S.q, S.qd, **args)


@pytest.mark.parametrize("th2", [0.0, math.pi, 1e-5, -math.pi])
def test_stretched_or_folded_arm_is_a_model_error(th2):
    m = scara_impact_model()
    with pytest.raises(ModelError, match="theta2 = 0 or pi"):
        m.evaluate([0, th2, 0.2, 0], S.qd, alpha_rad=45 * DEG)


def test_no_approach_and_excess_friction_are_model_errors():
    m = scara_impact_model()
    with pytest.raises(ModelError, match="no impact"):
        m.evaluate(S.q, [0, 0, -0.05, 0], alpha_rad=45 * DEG)
    with pytest.raises(ModelError, match="friction"):
        m.evaluate(S.q, S.qd, alpha_rad=45 * DEG, phi_rad=1.0, mu=0.2, mu_prime=5.0, dx_m=0.05)
    out = m.evaluate_batch(S.q, S.qd, alpha_rad=45 * DEG, e=np.array([0.2, 0.3]),
                           params={"m3_kg": np.array([5.0, 5.0])})
    assert (out["status"] == 0).all()
    out = m.evaluate_batch(np.array([[0, 0.0, 0.2, 0], [0, 1.0, 0.2, 0]]), S.qd, alpha_rad=45 * DEG,
                           on_invalid="mask")
    assert list(out["status"]) == [1, 0] and np.isnan(out["Pn"][0]) and np.isfinite(out["Pn"][1])
    with pytest.raises(ModelError, match="at point 0"):
        m.evaluate_batch(np.array([[0, 0.0, 0.2, 0], [0, 1.0, 0.2, 0]]), S.qd, alpha_rad=45 * DEG)


def test_compiled_backend_equals_sx(tmp_path):
    import shutil

    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    m = ImpactModel.from_manipulator(scara_manipulator())
    rng = np.random.default_rng(2)
    N = 50
    q = np.column_stack([np.zeros(N), rng.uniform(0.3, 2.8, N), np.full(N, 0.2), rng.uniform(-2, 2, N)])
    phi = rng.uniform(0, 6, N)
    ref = m.evaluate_batch(q, S.qd, alpha_rad=0.7, phi_rad=phi, e=0.4, mu=0.1)
    assert m.backend == "sx" and m.compile(directory=str(tmp_path)) and m.backend == "c"
    out = m.evaluate_batch(q, S.qd, alpha_rad=0.7, phi_rad=phi, e=0.4, mu=0.1)
    for k in ("Pn", "gamma", "qd_post", "den"):
        assert np.allclose(out[k], ref[k], rtol=1e-13, atol=1e-15)


def test_params_out_of_range_are_parameter_errors_everywhere():
    m = scara_impact_model()
    for name, val, word in (("m3_kg", -1.0, "m3_kg must be > 0"), ("a1_m", 0.0, "a1_m must be > 0"),
                            ("r2_m", -0.01, "r2_m must be > 0"), ("I1_kgm2", -1.0, "I1_kgm2 must be >= 0")):
        with pytest.raises(ParameterError, match=word):
            m.evaluate(S.q, S.qd, alpha_rad=45 * DEG, params={name: val})
        with pytest.raises(ParameterError, match=word):
            m.evaluate_batch(S.q, S.qd, alpha_rad=45 * DEG, params={name: np.array([1.0, val])})
        with pytest.raises(ParameterError, match=word):
            m.gradient("Pn", S.q, S.qd, alpha_rad=45 * DEG, params={name: val})
        vec = ScaraParameters().vector()
        vec[list(m.param_names).index(name)] = val
        with pytest.raises(ParameterError, match=word):
            m.evaluate(S.q, S.qd, alpha_rad=45 * DEG, params=vec)
    m.evaluate(S.q, S.qd, alpha_rad=45 * DEG, params={"d1_m": -0.3, "ag_m": -0.1})  # any finite value


@pytest.mark.parametrize("q,qd,kw,word", [
    ([0, 0.0, 0.2, 0], S.qd, {}, "theta2 = 0 or pi"),
    (S.q, [0, 0, -0.05, 0], {}, "no impact"),
    (S.q, [0, 0, 0.0, 0], {}, "no impact"),
    (S.q, S.qd, {"phi_rad": 1.0, "mu_prime": 5.0, "dx_m": 0.05}, "friction"),
])
def test_gradient_refuses_where_evaluate_refuses(q, qd, kw, word):
    m = scara_impact_model()
    args = dict(alpha_rad=45 * DEG, mu=0.2) | kw
    with pytest.raises(ModelError, match=word):
        m.evaluate(q, qd, **args)
    with pytest.raises(ModelError, match=word):
        m.gradient("Pn", q, qd, **args)
    out = m.evaluate_batch(q, qd, on_invalid="mask", **args)
    assert out["status"][0] != 0 and np.isnan(out["Pn"][0])


def test_zero_joint_chain_is_a_clear_error():
    from pegvib_opt.impact.manipulator import SerialManipulator, SymbolicManipulator

    with pytest.raises(ParameterError, match="at least one joint"):
        SymbolicManipulator("", [], [], [])
    with pytest.raises(ParameterError, match="non-empty"):
        SerialManipulator(())


def test_huge_or_tiny_lengths_are_not_called_a_singularity():
    """The singularity test is scale free: a SCARA scaled by 1e-3 … 1e4 at θ2 = 90° is
    regular (and Pn is the same: at θ2 = 90° and rest, scaling lengths only changes the
    link inertias' lever arms, which the vertical impulse does not see); lengths beyond
    double precision are diagnosed as such."""
    m = scara_impact_model()
    base = m.evaluate(S.q, S.qd, alpha_rad=45 * DEG)
    for s in (1e-3, 1e4):
        r = m.evaluate(S.q, S.qd, alpha_rad=45 * DEG, params={"a1_m": 0.5 * s, "a2_m": 0.4 * s})
        assert np.isfinite(r.Pn_Ns) and r.Pn_Ns > 0
    with pytest.raises(ModelError, match="theta2 = 0 or pi"):  # a real singularity stays one at any scale
        m.evaluate([0, 1e-6, 0.2, 0], S.qd, alpha_rad=45 * DEG, params={"a1_m": 5e3, "a2_m": 4e3})
    with pytest.raises(ModelError, match="numerically out of range"):
        m.evaluate(S.q, S.qd, alpha_rad=45 * DEG, params={"a1_m": 1e200, "a2_m": 1e200})
    assert base.Pn_Ns > 0


def test_energy_gain_is_an_error_unless_opted_in_and_then_marked():
    m = scara_impact_model()
    args = dict(alpha_rad=5 * DEG, phi_rad=45 * DEG, e=0.3, mu=1.0)
    with pytest.raises(ModelError, match="kinetic energy gain"):
        m.evaluate(S.q, S.qd, **args)
    with pytest.raises(ModelError, match="kinetic energy gain"):
        m.gradient("Pn", S.q, S.qd, **args)
    r = m.evaluate(S.q, S.qd, allow_energy_gain=True, **args)
    assert r.energy_gain and r.kinetic_energy_post_J > r.kinetic_energy_pre_J
    assert not m.evaluate(S.q, S.qd, alpha_rad=45 * DEG).energy_gain
    out = m.evaluate_batch(S.q, S.qd, alpha_rad=np.array([5, 45]) * DEG, mu=1.0, on_invalid="mask")
    assert list(out["status"]) == [5, 0] and list(out["energy_gain"]) == [False, False]
    out = m.evaluate_batch(S.q, S.qd, alpha_rad=np.array([5, 45]) * DEG, mu=1.0, allow_energy_gain=True)
    assert list(out["status"]) == [0, 0] and bool(out["energy_gain"][0])
    K0, K1 = out["K_pre"], out["K_post"]
    assert list(out["energy_gain"]) == list(K1 > K0 * (1 + 1e-9))
    with pytest.raises(ParameterError, match="allow_energy_gain"):
        m.evaluate(S.q, S.qd, allow_energy_gain="yes", **args)


def test_eq_2_9_with_a_shallow_chamfer_takes_the_angle_from_the_face():
    # issue 22: a 2.2 mm wide, 0.8 mm deep chamfer (α = atan(0.8/2.2) = 20° from the part
    # face, 70° from the hole axis); Eq 2.9 takes the angle from the face
    from pegvib_opt.geometry import Chamfer
    from pegvib_opt.impact.scara import ScaraImpact

    c = Chamfer.from_mm(2.2, 0.8)
    imp = ScaraImpact.from_chamfer(c)
    assert imp.alpha_rad == c.angle_from_face_rad
    r = imp.evaluate()
    p = ScaraParameters()
    a = math.atan(0.8 / 2.2)
    dd3 = r.qd_post[2] - imp.state.qd[2]
    assert math.isclose(2 * p.m3_kg * dd3, -(math.cos(a) * r.Pn_Ns + math.sin(a) * r.Pt_Ns),
                        rel_tol=1e-9, abs_tol=1e-13)
    # the same relation with the angle from the axis does not hold
    b = c.angle_from_axis_rad
    assert not math.isclose(2 * p.m3_kg * dd3, -(math.cos(b) * r.Pn_Ns + math.sin(b) * r.Pt_Ns),
                            rel_tol=1e-3)
