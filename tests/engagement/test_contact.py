"""The contact solve (top surface, chamfer cone, bore wall): an LCP per instant, checked on 10^4 random states against an
independent numpy reconstruction of its data (residual) and, for frictionless
states, against scipy's NNLS (Lawson-Hanson), an independent exact solver."""

import math

import numpy as np
import pytest
from scipy.linalg import cholesky, solve_triangular
from scipy.optimize import nnls

from pegvib_opt.engagement.contact import face_points
from pegvib_opt.engagement.contact_kernel import face_trig, solve_states
from pegvib_opt.engagement.mount import DEFAULT_COMPLIANCE, DEFAULT_CONTACT_STIFFNESS_N_M

R, RW, TAN = 12.7e-3, 14.9e-3, 1.0
SX, SY, AW, KW, PX, PY = 0.002, 0.00758, 3e-6, 2 * math.pi / 25e-3, 0.3, 1.1
TILT = (0.0005, 0.00175)
GEO = np.array([SX, SY, AW, KW, PX, PY, R, RW, TAN, *TILT])
Q = face_points(12.65e-3, 64)
TRIG = face_trig(Q, GEO)
C = np.array(DEFAULT_COMPLIANCE)
CREL = C.copy()
CREL[2, 2] += 1.0 / DEFAULT_CONTACT_STIFFNESS_N_M
C_LOC = 1e-9
#: stated tolerance of the solve: penetration / complementarity residual (m)
TOL_M = 1e-10


def _lcp_data(ex, ey, z, ux, uy, mu, d0):
    """Independent numpy reconstruction of the LCP data (q, A, B, supported)."""
    qx, qy = Q[:, 0], Q[:, 1]
    px = ex + qx + d0[0] - d0[5] * qy
    py = ey + qy + d0[1] + d0[5] * qx
    pz = z + d0[2] + (TILT[0] + d0[3]) * qy - (TILT[1] + d0[4]) * qx
    rho = np.hypot(px, py)
    h = SX * px + SY * py + AW * np.sin(KW * px + PX) * np.sin(KW * py + PY)
    grad = np.column_stack([SX + AW * KW * np.cos(KW * px + PX) * np.sin(KW * py + PY),
                            SY + AW * KW * np.sin(KW * px + PX) * np.cos(KW * py + PY)])
    cone = (rho >= R) & (rho < RW)
    h = h - np.where(cone, TAN * (RW - rho), 0.0)
    grad = grad + np.where(cone[:, None], TAN * np.column_stack([px, py]) / rho[:, None], 0.0)
    n = np.column_stack([-grad, np.ones(len(px))])
    n /= np.linalg.norm(n, axis=1)[:, None]
    u = np.array([ux, uy, 0.0])
    t = u[None, :] - (n @ u)[:, None] * n
    f = n + mu * t
    q3 = np.column_stack([qx, qy, np.zeros(len(qx))])
    a = np.column_stack([n, np.cross(q3, n)])
    b = np.column_stack([f, np.cross(q3, f)])
    gap = (pz - h) * n[:, 2]
    # below the chamfer's lower edge (inside the mouth): the bore wall, normal -rho_hat
    top = SX * px + SY * py + AW * np.sin(KW * px + PX) * np.sin(KW * py + PY)
    wall = (rho >= R) & (rho < RW) & (pz < top - TAN * (RW - R))
    nw = np.column_stack([-px / rho, -py / rho, np.zeros(len(px))])
    n = np.where(wall[:, None], nw, n)
    gap = np.where(wall, R - rho, gap)
    t = u[None, :] - (n @ u)[:, None] * n
    f = n + mu * t
    a = np.column_stack([n, np.cross(q3, n)])
    b = np.column_stack([f, np.cross(q3, f)])
    return gap - a @ d0, a, b, rho >= R


def _states(n, rng):
    ang = rng.uniform(0, 2 * math.pi, n)
    rad = np.sqrt(rng.uniform(0, 1, n)) * 20e-3
    ex, ey = rad * np.cos(ang), rad * np.sin(ang)
    z = rng.uniform(-2.5e-3, 0.3e-3, n)
    va = rng.uniform(0, 2 * math.pi, n)
    sp = rng.uniform(0, 1, n)
    mu = rng.choice([0.0, 0.2, 0.5], n)
    d0 = rng.normal(0, 1, (n, 6)) * np.array([2e-4, 2e-4, 5e-5, 5e-4, 5e-4, 5e-4])
    return ex, ey, z, sp * np.cos(va), sp * np.sin(va), mu, d0


@pytest.mark.parametrize("n", [pytest.param(1_000, id="1k"),
                               pytest.param(10_000, id="10k", marks=pytest.mark.slow)])
def test_contact_lcp_residual_on_random_states(n):
    rng = np.random.default_rng(11)
    ex, ey, z, ux, uy, mu, d0 = _states(n, rng)
    w, lam, res = solve_states(Q, TRIG, GEO, ex, ey, z, ux, uy, mu, CREL, C_LOC, 1e-13, 60, d0)
    assert np.all(res < TOL_M)
    worst = 0.0
    n_contact = 0
    for s in range(len(ex)):
        qv, a, b, ok = _lcp_data(ex[s], ey[s], z[s], ux[s], uy[s], mu[s], d0[s])
        ls = lam[s]
        assert np.all(ls >= 0.0)
        assert np.all(ls[~ok] == 0.0)
        wgap = qv + a @ (CREL @ (b.T @ ls)) + C_LOC * ls
        scale = max(ls.max(), 1e-300)
        r = max(float(np.max(-wgap[ok], initial=0.0)),
                float(np.max(np.abs(wgap * ls)[ok] / scale, initial=0.0)))
        worst = max(worst, r)
        wref = b.T @ ls
        np.testing.assert_allclose(w[s], wref, rtol=0, atol=1e-8 * max(1.0, np.abs(wref).max()))
        n_contact += ls.max() > 0
    assert worst < TOL_M, worst
    assert n_contact > 0.3 * n  # the random states really are in contact


def test_frictionless_states_match_scipy_nnls():
    rng = np.random.default_rng(12)
    ex, ey, z, ux, uy, mu, d0 = _states(1500, rng)
    mu[:] = 0.0
    w, lam, res = solve_states(Q, TRIG, GEO, ex, ey, z, ux, uy, mu, CREL, C_LOC, 1e-13, 60, d0)
    checked = 0
    for s in range(len(ex)):
        qv, a, b, ok = _lcp_data(ex[s], ey[s], z[s], ux[s], uy[s], 0.0, d0[s])
        if not np.any(qv[ok] < 0):
            assert np.all(w[s] == 0.0)
            continue
        aa = a[ok]
        m = aa @ CREL @ aa.T + C_LOC * np.eye(len(aa))
        m = 0.5 * (m + m.T)
        lo = cholesky(m, lower=True)
        lam_ref, _ = nnls(lo.T, -solve_triangular(lo, qv[ok], lower=True), maxiter=2000)
        w_ref = aa.T @ lam_ref
        np.testing.assert_allclose(w[s], w_ref, rtol=1e-6,
                                   atol=1e-6 * max(1.0, np.abs(w_ref).max()))
        checked += 1
    assert checked > 300


def test_single_flat_contact_matches_rim_stiffness():
    # frictionless level plate, peg tilted about y: one rim point (+x) carries the load;
    # the force per depth is the series stiffness 1/(c33 + r^2 c55 + 1/k_c + c_loc)
    geo = GEO.copy()
    geo[[0, 1, 2, 9, 10]] = [0.0, 0.0, 0.0, 0.0, 0.004]
    zs = np.array([-0.05e-3, -0.1e-3])
    n = len(zs)
    w, lam, res = solve_states(Q, face_trig(Q, geo), geo, np.full(n, -40e-3), np.zeros(n), zs + 0.004 * 12.65e-3,
                               np.zeros(n), np.zeros(n), np.zeros(n), CREL, C_LOC, 1e-13, 60,
                               np.zeros((n, 6)))
    r = 12.65e-3
    k = 1.0 / (CREL[2, 2] + r * r * CREL[4, 4] + C_LOC)
    np.testing.assert_allclose(w[:, 2], k * np.array([0.05e-3, 0.1e-3]), rtol=1e-6)
