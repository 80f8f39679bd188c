"""The impact with the hole moving (issue 23): the hole's velocity enters as the relative
velocity of the contact point.

Oracle: with the hole at rest nothing changes (bitwise-level, 1e-12); with a hole
velocity v the result equals the model evaluated with the hole at rest at joint
velocities whose contact-point velocity is the peg's minus v — those joint velocities
computed here independently, from a central-difference Jacobian of the numeric forward
kinematics (not the model's CasADi Jacobian) and NumPy's least squares.
"""

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.impact.scara import ScaraParameters, scara_impact_model, scara_manipulator

_OUT = ("Pn_Ns", "Pt_Ns", "Ptp_Ns", "vn_pre_m_s", "vt_pre_m_s", "vtp_pre_m_s", "vn_post_m_s",
        "vt_post_m_s", "gamma_rad")


def _fd_contact_jacobian(robot, q, dx, dy, h=1e-6):
    def pc(qq):
        return (robot.forward_kinematics(qq) @ np.array([dx, dy, 0.0, 1.0]))[:3]

    J = np.empty((3, q.size))
    for j in range(q.size):
        e = np.zeros(q.size)
        e[j] = h
        J[:, j] = (pc(q + e) - pc(q - e)) / (2 * h)
    return J


def _random_case(rng):
    q = np.array([rng.uniform(-1, 1), rng.uniform(0.5, 2.4), rng.uniform(0.1, 0.3),
                  rng.uniform(-3, 3)])
    qd = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(0.03, 0.08),
                   rng.uniform(-0.2, 0.2)])
    kw = dict(alpha_rad=rng.uniform(0.3, 1.3), phi_rad=rng.uniform(0, 2 * np.pi), e=0.3,
              mu=rng.uniform(0, 0.3), dx_m=rng.uniform(-0.01, 0.01), dy_m=rng.uniform(-0.01, 0.01),
              allow_energy_gain=True)
    return q, qd, kw


def test_hole_at_rest_is_unchanged_to_1e_12():
    m = scara_impact_model()
    rng = np.random.default_rng(1)
    for _ in range(10):
        q, qd, kw = _random_case(rng)
        try:
            r0 = m.evaluate(q, qd, **kw)
        except Exception:  # noqa: BLE001 - only valid impacts are compared
            continue
        r1 = m.evaluate(q, qd, hole_velocity_m_s=[0.0, 0.0, 0.0], **kw)
        for k in _OUT + ("kinetic_energy_pre_J", "kinetic_energy_post_J"):
            assert abs(getattr(r1, k) - getattr(r0, k)) <= 1e-12 * max(1.0, abs(getattr(r0, k)))
        np.testing.assert_allclose(r1.qd_post, r0.qd_post, rtol=0, atol=1e-12)
    phis = np.linspace(0, 2 * np.pi, 30)
    b0 = m.evaluate_batch(q, qd, alpha_rad=0.8, phi_rad=phis, on_invalid="mask")
    b1 = m.evaluate_batch(q, qd, alpha_rad=0.8, phi_rad=phis, on_invalid="mask",
                          hole_velocity_m_s=np.zeros((30, 3)))
    for k in ("Pn", "gamma", "vt_post", "K_post"):
        np.testing.assert_allclose(b1[k], b0[k], rtol=1e-12, atol=1e-15, equal_nan=True)
    np.testing.assert_array_equal(b1["status"], b0["status"])


def test_moving_hole_equals_rest_at_peg_velocity_minus_hole_velocity():
    m = scara_impact_model()
    robot = scara_manipulator(ScaraParameters())
    rng = np.random.default_rng(7)
    n_checked = 0
    for _ in range(40):
        q, qd, kw = _random_case(rng)
        vh = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.01, 0.01)])
        J = _fd_contact_jacobian(robot, q, kw["dx_m"], kw["dy_m"])
        v_rel = J @ qd - vh
        qd_rel = qd + np.linalg.lstsq(J, v_rel - J @ qd, rcond=None)[0]
        try:
            ref = m.evaluate(q, qd_rel, **kw)
        except Exception:  # noqa: BLE001 - e.g. no approach in the hole's frame
            continue
        got = m.evaluate(q, qd, hole_velocity_m_s=vh, **kw)
        for k in _OUT:
            assert getattr(got, k) == pytest.approx(getattr(ref, k), rel=1e-7, abs=1e-10), k
        # the relative pre-impact velocity really is the peg's minus the hole's
        R = np.column_stack([np.asarray(m._jacobian(q, qd, kw["alpha_rad"], kw["phi_rad"],
                                                    kw["dx_m"], kw["dy_m"], 0.3, 0.2, 0.2,
                                                    m.param_values)) @ np.eye(4)[:, j]
                             for j in range(4)])
        assert np.allclose(R, J, atol=1e-8)
        # the robot's own joint velocities change by the impulse only
        np.testing.assert_allclose(np.asarray(got.qd_post) - qd, np.asarray(ref.qd_post) - qd_rel,
                                   rtol=1e-7, atol=1e-10)
        # the batch entry point agrees with the single one
        b = m.evaluate_batch(q, qd, hole_velocity_m_s=vh, on_invalid="mask",
                             **{k: v for k, v in kw.items()})
        assert b["Pn"][0] == pytest.approx(got.Pn_Ns, rel=1e-12)
        assert b["gamma"][0] == pytest.approx(got.gamma_rad, rel=1e-12)
        n_checked += 1
    assert n_checked >= 10


def test_hole_velocity_changes_the_impact():
    """Not a no-op: a hole moving towards the peg's contact raises Pn linearly."""
    m = scara_impact_model()
    q = np.array([0.0, np.pi / 2, 0.2, 0.0])
    qd = np.array([0.0, 0.0, 0.05, 0.0])
    kw = dict(alpha_rad=np.pi / 4, phi_rad=0.3)
    p0 = m.evaluate(q, qd, **kw).Pn_Ns
    p = [m.evaluate(q, qd, hole_velocity_m_s=[s, 0.0, 0.0], **kw).Pn_Ns for s in (0.01, 0.02)]
    assert p[0] != pytest.approx(p0, rel=1e-3)
    assert p[1] - p0 == pytest.approx(2 * (p[0] - p0), rel=1e-9)  # affine in v_h


@pytest.mark.parametrize("bad", [[0.1, 0.0], [[0.1, 0.0, 0.0]] * 3, [np.nan, 0, 0]])
def test_bad_hole_velocity(bad):
    m = scara_impact_model()
    q = np.array([0.0, np.pi / 2, 0.2, 0.0])
    qd = np.array([0.0, 0.0, 0.05, 0.0])
    with pytest.raises(ParameterError, match="hole_velocity_m_s"):
        m.evaluate_batch(q, qd, alpha_rad=0.7, phi_rad=[0.1, 0.2], hole_velocity_m_s=bad)
