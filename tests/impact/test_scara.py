"""SCARA instance: link shapes against numerical integration, printed entries of the
paper that are not garbled, and the exact invariances of the model."""

import math

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.impact.scara import (
    ScaraImpact,
    ScaraParameters,
    ScaraState,
    cylinder_pseudo_inertia,
    link12_pseudo_inertia,
    scara_impact_model,
    scara_manipulator,
)

DEG = math.pi / 180


def _integrate_link(a, r, h, mA, mB, mC, n=801):
    """Midpoint-rule ∫ r̃ r̃ᵀ dm over the planar shape (uniform density per part), z separable."""
    out = np.zeros((4, 4))
    parts = [(mA, (-a, 0.0), lambda x, y: np.ones_like(x, bool)),
             (mB, (0.0, r), lambda x, y: x * x + y * y <= r * r),
             (mC, (-a - r, -a), lambda x, y: (x + a) ** 2 + y * y <= r * r)]
    for m, (x0, x1), inside in parts:
        xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
        ys = -r + (np.arange(n) + 0.5) * 2 * r / n
        X, Y = np.meshgrid(xs, ys)
        w = inside(X, Y).astype(float)
        w *= m / w.sum()
        out[0, 0] += (w * X * X).sum()
        out[1, 1] += (w * Y * Y).sum()
        out[0, 1] += (w * X * Y).sum()
        out[0, 3] += (w * X).sum()
        out[1, 3] += (w * Y).sum()
        out[3, 3] += m
        out[2, 2] += m * h * h / 12
    out[1, 0], out[3, 0], out[3, 1] = out[0, 1], out[0, 3], out[1, 3]
    return out


def test_link_shape_pseudo_inertia_matches_integration():
    a, r, h, mA, mB, mC = 0.5, 0.1, 0.2, 20.0, 3.0, 4.0
    J = link12_pseudo_inertia(a, r, h, mA, mB, mC)
    Jn = _integrate_link(a, r, h, mA, mB, mC)
    assert np.allclose(J, Jn, rtol=2e-3, atol=2e-4)


def test_printed_entries_that_are_not_garbled():
    p = ScaraParameters(m12_kg=2.0, m13_kg=4.0)
    a, r, m11, m12, m13 = p.a1_m, p.r1_m, p.m11_kg, p.m12_kg, p.m13_kg
    J = link12_pseudo_inertia(a, r, p.h1_m, m11, m12, m13)
    # J¹₁₁ as printed (reading "a1² m1³" as a1² m13)
    assert math.isclose(J[0, 0], a * a * m11 / 3 + a * a * m13 + 8 * a * m13 * r / (3 * math.pi)
                        + m12 * r * r / 4 + m13 * r * r / 4)
    # J¹₂₂, J¹₄₄, and J¹₁₃ = -d1 · (first moment) as printed
    assert math.isclose(J[1, 1], r * r / 12 * (4 * m11 + 3 * m12 + 3 * m13))
    assert math.isclose(J[3, 3], m11 + m12 + m13)
    printed_J13 = p.d1_m / (6 * math.pi) * (3 * a * m11 * math.pi + 6 * a * m13 * math.pi - 8 * m12 * r + 8 * m13 * r)
    assert math.isclose(-p.d1_m * J[0, 3], printed_J13)
    # link 3/4 matrix exactly as printed
    C = cylinder_pseudo_inertia(p.m3_kg, p.r3_m, p.a3_m)
    m3, r3, a3 = p.m3_kg, p.r3_m, p.a3_m
    assert np.allclose(C, [[m3 * r3 ** 2 / 4, 0, 0, 0], [0, m3 * r3 ** 2 / 4, 0, 0],
                           [0, 0, a3 ** 2 * m3 / 3, -a3 * m3 / 2], [0, 0, -a3 * m3 / 2, m3]])


def test_mass_matrix_entries_of_eq_2_14():
    """a33 = -2 m3 (Eq 2.14: joint 3 carries links 3 and 4), a44 = m3 r3²/2, a14 = a24 = -m3 r3²/2
    (z4 points down), a11 - a12 and a22 are cos θ2-free / linear in cos θ2 (paper's structure)."""
    p = ScaraParameters()
    robot = scara_manipulator(p)
    for th2 in (0.3, 1.2, 2.5):
        M = robot.mass_matrix([0.4, th2, 0.2, 0.7])
        assert math.isclose(M[2, 2], 2 * p.m3_kg)
        assert math.isclose(M[3, 3], p.m3_kg * p.r3_m ** 2 / 2)
        assert math.isclose(M[0, 3], -p.m3_kg * p.r3_m ** 2 / 2) and math.isclose(M[1, 3], M[0, 3])
        assert abs(M[0, 2]) < 1e-14 and abs(M[1, 2]) < 1e-14 and abs(M[2, 3]) < 1e-14
    M1, M2 = robot.mass_matrix([0, 0.5, 0.2, 0]), robot.mass_matrix([0, 1.5, 0.2, 0])
    assert math.isclose(M1[1, 1], M2[1, 1])
    # link 3 + 4 contribution to a22: two point-like masses m3 at distance a2 plus their spin m3 r3²
    base = scara_manipulator(p.replace(m3_kg=1e-9)).mass_matrix([0, 0.5, 0.2, 0])[1, 1]
    assert math.isclose(M1[1, 1] - base, 2 * p.m3_kg * p.a2_m ** 2 + p.m3_kg * p.r3_m ** 2, rel_tol=1e-6)


def test_exact_invariances_theta1_d3_a3_heights():
    m = scara_impact_model()
    s = ScaraState(theta2_rad=1.1, theta4_rad=0.3)
    kw = dict(alpha_rad=40 * DEG, phi_rad=0.8, e=0.3, mu=0.2)
    ref = m.evaluate(s.q, s.qd, **kw)
    for q in ([2.0, 1.1, 0.2, 0.3], [0.0, 1.1, 0.05, 0.3]):
        r = m.evaluate(q, s.qd, **kw)
        assert math.isclose(r.Pn_Ns, ref.Pn_Ns, rel_tol=1e-12) and math.isclose(r.gamma_rad, ref.gamma_rad, rel_tol=1e-12)
    for over in ({"a3_m": 0.9}, {"h1_m": 0.5, "h2_m": 0.01}, {"d1_m": 1.3}):
        r = m.evaluate(s.q, s.qd, params=over, **kw)
        assert math.isclose(r.Pn_Ns, ref.Pn_Ns, rel_tol=1e-12) and math.isclose(r.gamma_rad, ref.gamma_rad, rel_tol=1e-12)
    # θ̇4 has no effect when the contact is on the joint-4 axis (d_x = d_y = 0) ...
    r = m.evaluate(s.q, [0, 0, 0.05, 3.0], **kw)
    assert math.isclose(r.Pn_Ns, ref.Pn_Ns, rel_tol=1e-12) and math.isclose(r.gamma_rad, ref.gamma_rad, rel_tol=1e-12)
    # ... and does once the contact is off the axis
    r0 = m.evaluate(s.q, s.qd, dx_m=0.03, dy_m=0.01, **kw)
    r1 = m.evaluate(s.q, [0, 0, 0.05, 3.0], dx_m=0.03, dy_m=0.01, **kw)
    assert abs(r1.Pn_Ns - r0.Pn_Ns) > 1e-3 * r0.Pn_Ns


def test_linearity_in_e_and_speed():
    m = scara_impact_model()
    s = ScaraState(theta2_rad=1.0)
    P = [m.evaluate(s.q, s.qd, alpha_rad=0.6, e=e).Pn_Ns for e in (0.0, 0.5, 1.0)]
    assert math.isclose(P[1], P[0] * 1.5) and math.isclose(P[2], 2 * P[0])
    r1 = m.evaluate(s.q, [0, 0, 0.05, 0], alpha_rad=0.6)
    r2 = m.evaluate(s.q, [0, 0, 0.20, 0], alpha_rad=0.6)
    assert math.isclose(r2.Pn_Ns, 4 * r1.Pn_Ns) and math.isclose(r2.gamma_rad, r1.gamma_rad)


@pytest.mark.parametrize("kw,word", [({"a1_m": 0.0}, "a1_m"), ({"m3_kg": -5.0}, "m3_kg"),
                                     ({"r3_m": float("nan")}, "r3_m"), ({"m11_kg": 0}, "m11_kg"),
                                     ({"I1_kgm2": -1.0}, "I1_kgm2")])
def test_bad_parameters(kw, word):
    with pytest.raises(ParameterError, match=word):
        ScaraParameters(**kw)
    with pytest.raises(ParameterError, match="unknown"):
        ScaraParameters().replace(a9_m=1.0)


def test_front_end_defaults():
    r = ScaraImpact().evaluate()
    assert r.Pn_Ns > 0 and 0 < r.gamma_deg < 90
    with pytest.raises(ParameterError, match="finite"):
        ScaraState(theta2_rad=float("nan"))


def test_against_printed_a11_a12_a22_of_eq_2_14():
    """The printed a11 (its duplicated '2 m3 a2²' read once) equals our M11 at the nominal
    values; the printed a12 and a22 count only one of the two masses m3 at the tip (links 3
    and 4), so they fall short of ours by exactly m3 a2² (Pinocchio agrees with ours)."""
    p = ScaraParameters()
    pi = math.pi
    a1, a2, r1, r2, r3 = p.a1_m, p.a2_m, p.r1_m, p.r2_m, p.r3_m
    m11, m12, m13, m21, m22, m23, m3 = (p.m11_kg, p.m12_kg, p.m13_kg, p.m21_kg, p.m22_kg, p.m23_kg, p.m3_kg)
    robot = scara_manipulator(p)
    for th2 in (0.4, 1.0, math.pi / 2, 2.6):
        c = math.cos(th2)
        a22 = (m21 * a2 ** 2 / 3 + m21 * r2 ** 2 / 3 + m23 * a2 ** 2 + m3 * a2 ** 2 + 8 * m23 * a2 * r2 / (3 * pi)
               + m3 * r3 ** 2 + m22 * r2 ** 2 / 2 + m23 * r2 ** 2 / 2)
        a12 = a22 + 0.5 * (m21 + m22 + m23) * a1 * a2 * c + 2 * m3 * a1 * a2 * c
        a11 = (m11 * a1 ** 2 / 3 + m21 * a2 ** 2 / 3 + 8 * a1 * m13 * r1 / (3 * pi) + m11 * r1 ** 2 / 3
               + m12 * r1 ** 2 / 2 + m13 * r1 ** 2 / 2 + m22 * r2 ** 2 / 2 + 8 * a2 * m23 * r2 / (3 * pi)
               + m21 * r2 ** 2 / 3 + m13 * a1 ** 2 + m22 * a1 ** 2 + m21 * a1 ** 2 + 2 * m3 * a2 ** 2
               + m23 * a1 ** 2 + m23 * a2 ** 2 + 2 * m3 * a1 ** 2 + m3 * r3 ** 2
               + (m21 + m22 + m23) * a1 * a2 * c + m23 * r2 ** 2 / 2 + 4 * m3 * a1 * a2 * c)
        M = robot.mass_matrix([0.0, th2, 0.2, 0.0])
        assert math.isclose(M[0, 0], a11, rel_tol=1e-12)
        assert math.isclose(M[0, 1] - a12, m3 * a2 ** 2, rel_tol=1e-12)
        assert math.isclose(M[1, 1] - a22, m3 * a2 ** 2, rel_tol=1e-12)
