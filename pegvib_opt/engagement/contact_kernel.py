"""Compiled contact kernel (numba): the peg's bottom face against the hole piece's
surfaces (top plane with waviness, 45° chamfer cone, open bore), solved as a small
linear complementarity problem (LCP) per instant.

Model (SI). Face points q_i (tip frame, the rim) move with the deflection
δ = (d, θ) as u_i = d + θ × q_i. The piece's support is the height field h(x, y):
the top surface z_s(x, y) for ρ ≥ R + w, the cone z_s − tan α (R + w − ρ) for
R ≤ ρ < R + w, nothing over the bore (ρ < R); a point below the chamfer's lower
edge at ρ ≥ R meets the bore wall (normal towards the axis, gap R − ρ). Gap of point i along the surface normal n_i, linearised about
the previous deflection δ0: g_i(δ) = g_i(δ0) + a_iᵀ(δ − δ0), a_i = (n_i, q_i × n_i).
Point i carries a force λ_i (n_i + μ t_i) (t_i the table-velocity direction
projected on the tangent plane, regularised), i.e. the wrench b_i λ_i with
b_i = (f_i, q_i × f_i). The relative compliance C_rel = C + e_z e_zᵀ / k_c (mount in
series with the piece's vertical spring) gives δ = C_rel Σ b_j λ_j. A small local
compliance c_loc per point (``local_compliance_m_per_n``) makes the problem
well-posed with several contacts (a flat face on the plate). The LCP

    w = q + M λ ≥ 0,  λ ≥ 0,  λᵀ w = 0,   M_ij = a_iᵀ C_rel b_j + c_loc δ_ij,

is solved exactly by an active-set method (add the most violated point, solve the
active block, drop negative multipliers). The residual returned is
max_i max(−w_i, 0, |λ_i w_i| / λ_scale) in metres.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .period_clock import clock_step, hold_time, z_toward

# surface/geometry parameter vector layout (float64 array ``geo``)
# 0 slope_x, 1 slope_y, 2 waviness amplitude, 3 wave number 2π/λ, 4 phase x,
# 5 phase y, 6 R (hole radius), 7 R + w (mouth radius), 8 tan α, 9 tilt0 x, 10 tilt0 y


@njit(cache=True)
def face_trig(q, geo):
    """sin/cos of k_w q_x and k_w q_y per face point (the waviness by angle addition)."""
    kw = geo[3]
    t = np.empty((q.shape[0], 4))
    for i in range(q.shape[0]):
        t[i, 0] = math.sin(kw * q[i, 0])
        t[i, 1] = math.cos(kw * q[i, 0])
        t[i, 2] = math.sin(kw * q[i, 1])
        t[i, 3] = math.cos(kw * q[i, 1])
    return t


@njit(cache=True)
def _setup(q, trig, geo, ex, ey, z, ux, uy, mu, d0, qv, a, b, ok):
    """Per point: LCP constant qv_i, normal row a_i, force row b_i; ok_i supported.
    The waviness is evaluated by angle addition from :func:`face_trig`."""
    n = q.shape[0]
    thx = geo[9] + d0[3]
    thy = geo[10] + d0[4]
    kw = geo[3]
    aw = geo[2]
    bx = kw * (ex + d0[0]) + geo[4]
    by = kw * (ey + d0[1]) + geo[5]
    sbx, cbx, sby, cby = math.sin(bx), math.cos(bx), math.sin(by), math.cos(by)
    for i in range(n):
        qx = q[i, 0]
        qy = q[i, 1]
        px = ex + qx + d0[0] - d0[5] * qy
        py = ey + qy + d0[1] + d0[5] * qx
        pz = z + d0[2] + thx * qy - thy * qx
        rho = math.sqrt(px * px + py * py)
        if rho < geo[6]:
            ok[i] = False
            continue
        ok[i] = True
        sx0 = sbx * trig[i, 1] + cbx * trig[i, 0]
        cx0 = cbx * trig[i, 1] - sbx * trig[i, 0]
        sy0 = sby * trig[i, 3] + cby * trig[i, 2]
        cy0 = cby * trig[i, 3] - sby * trig[i, 2]
        # the face's twist θz shifts the phase by ε (|ε| < 1e-2): second order in ε
        epx = -kw * d0[5] * qy
        epy = kw * d0[5] * qx
        c2x = 1.0 - 0.5 * epx * epx
        c2y = 1.0 - 0.5 * epy * epy
        sx = sx0 * c2x + cx0 * epx
        cx = cx0 * c2x - sx0 * epx
        sy = sy0 * c2y + cy0 * epy
        cy = cy0 * c2y - sy0 * epy
        h = geo[0] * px + geo[1] * py + aw * sx * sy
        if rho < geo[7] and pz < h - geo[8] * (geo[7] - geo[6]):
            # below the chamfer's lower edge: the bore wall (normal towards the axis)
            nx = -px / rho
            ny = -py / rho
            _rows(i, qx, qy, nx, ny, 0.0, geo[6] - rho, ux, uy, mu, d0, qv, a, b)
            continue
        gx = geo[0] + aw * kw * cx * sy
        gy = geo[1] + aw * kw * sx * cy
        if rho < geo[7]:
            h -= geo[8] * (geo[7] - rho)
            gx += geo[8] * px / rho
            gy += geo[8] * py / rho
        nn = math.sqrt(gx * gx + gy * gy + 1.0)
        _rows(i, qx, qy, -gx / nn, -gy / nn, 1.0 / nn, (pz - h) / nn, ux, uy, mu, d0, qv, a,
              b)


@njit(cache=True)
def _rows(i, qx, qy, nx, ny, nz, gap, ux, uy, mu, d0, qv, a, b):
    """Point i's normal row a_i = (n, q × n), force row b_i = (f, q × f) with
    f = n + μ t (t the velocity direction projected on the surface) and constant
    qv_i = gap − a_i·δ0."""
    a[i, 0] = nx
    a[i, 1] = ny
    a[i, 2] = nz
    a[i, 3] = qy * nz
    a[i, 4] = -qx * nz
    a[i, 5] = qx * ny - qy * nx
    un = ux * nx + uy * ny
    fx = nx + mu * (ux - un * nx)
    fy = ny + mu * (uy - un * ny)
    fz = nz + mu * (-un * nz)
    b[i, 0] = fx
    b[i, 1] = fy
    b[i, 2] = fz
    b[i, 3] = qy * fz
    b[i, 4] = -qx * fz
    b[i, 5] = qx * fy - qy * fx
    s = 0.0
    for k in range(6):
        s += a[i, k] * d0[k]
    qv[i] = gap - s


@njit(cache=True)
def _mv6(c, x, out):
    for k in range(6):
        t = 0.0
        for m in range(6):
            t += c[k, m] * x[m]
        out[k] = t


@njit(cache=True)
def _gauss(mm, rhs, n, out):
    """Solve mm[:n, :n] x = rhs[:n] in place (partial pivoting); x into ``out``."""
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(mm[r, c]) > abs(mm[piv, c]):
                piv = r
        if piv != c:
            for k in range(n):
                t = mm[c, k]
                mm[c, k] = mm[piv, k]
                mm[piv, k] = t
            t = rhs[c]
            rhs[c] = rhs[piv]
            rhs[piv] = t
        d = mm[c, c]
        for r in range(c + 1, n):
            f = mm[r, c] / d
            if f != 0.0:
                for k in range(c, n):
                    mm[r, k] -= f * mm[c, k]
                rhs[r] -= f * rhs[c]
    for r in range(n - 1, -1, -1):
        t = rhs[r]
        for k in range(r + 1, n):
            t -= mm[r, k] * out[k]
        out[r] = t / mm[r, r]


@njit(cache=True)
def _lcp(qv, a, b, ok, crel, c_loc, tol, max_iter, lam, act, cb, idx, W, dl, mm, rhs, sol):
    """Active-set solve of w = qv + M λ ≥ 0 ⟂ λ ≥ 0 (see the module docstring):
    add the most violated point, solve the active block (closed form for one point),
    drop negative multipliers. Fills ``W`` (wrench) and ``dl`` (C_rel W); returns
    (residual (m), iterations). (Long: one compiled routine whose steps share work
    arrays; splitting it would add calls inside the innermost loop.)"""
    n = qv.shape[0]
    for i in range(n):
        lam[i] = 0.0
        act[i] = False
    for k in range(6):
        W[k] = 0.0
        dl[k] = 0.0
    nact = 0
    it = 0
    for _it in range(max_iter):
        it += 1
        jmin = -1
        wmin = -tol
        for i in range(n):
            if ok[i] and not act[i]:
                w = qv[i]
                for k in range(6):
                    w += a[i, k] * dl[k]
                if w < wmin:
                    wmin = w
                    jmin = i
        if jmin < 0 or nact >= n:
            break
        act[jmin] = True
        idx[nact] = jmin
        lam[jmin] = 0.0
        nact += 1
        _mv6(crel, b[jmin], cb[jmin])
        # solve the active block; if some multipliers come out negative, step from the
        # current (feasible) multipliers towards the solution until the first reaches
        # zero, drop it, and solve again (Lawson-Hanson; no cycling)
        while nact > 0:
            if nact == 1:
                i0 = idx[0]
                mii = c_loc
                for k in range(6):
                    mii += a[i0, k] * cb[i0, k]
                lam[i0] = max(-qv[i0] / mii, 0.0)
                if lam[i0] == 0.0:
                    act[i0] = False
                    nact = 0
                break
            for r in range(nact):
                ir = idx[r]
                rhs[r] = -qv[ir]
                for c in range(nact):
                    ic = idx[c]
                    t = 0.0
                    for k in range(6):
                        t += a[ir, k] * cb[ic, k]
                    mm[r, c] = t + (c_loc if r == c else 0.0)
            _gauss(mm, rhs, nact, sol)
            alpha = 1.0
            for r in range(nact):
                if sol[r] < 0.0:
                    lo = lam[idx[r]]
                    al = lo / (lo - sol[r]) if lo - sol[r] > 0.0 else 0.0
                    if al < alpha:
                        alpha = al
            if alpha >= 1.0:
                for r in range(nact):
                    lam[idx[r]] = sol[r]
                break
            keep = 0
            for r in range(nact):
                ir = idx[r]
                lam[ir] = lam[ir] + alpha * (sol[r] - lam[ir])
                if lam[ir] > 1e-12 * (1.0 + abs(sol[r])) and sol[r] >= 0.0 or \
                        lam[ir] > 1e-9:
                    idx[keep] = ir
                    keep += 1
                else:
                    lam[ir] = 0.0
                    act[ir] = False
            if keep == nact:  # numerical guard: drop the most negative
                worst = 0
                for r in range(1, nact):
                    if sol[r] < sol[worst]:
                        worst = r
                ir = idx[worst]
                lam[ir] = 0.0
                act[ir] = False
                for r in range(worst, nact - 1):
                    idx[r] = idx[r + 1]
                keep = nact - 1
            nact = keep
        for k in range(6):
            W[k] = 0.0
        for r in range(nact):
            ir = idx[r]
            for k in range(6):
                W[k] += b[ir, k] * lam[ir]
        _mv6(crel, W, dl)
    # residual: penetration, complementarity (scaled by the largest multiplier), sign
    res = 0.0
    lmax = 1e-300
    for i in range(n):
        if lam[i] > lmax:
            lmax = lam[i]
    for i in range(n):
        if not ok[i]:
            continue
        w = qv[i] + c_loc * lam[i]
        for k in range(6):
            w += a[i, k] * dl[k]
        if -w > res:
            res = -w
        if lam[i] > 0.0 and abs(w) * lam[i] / lmax > res:
            res = abs(w) * lam[i] / lmax
        if lam[i] < 0.0 and -lam[i] / lmax > res:
            res = -lam[i] / lmax
    return res, it


@njit(cache=True)
def _lcp_workspace(m):
    """Scratch arrays of :func:`_setup` and :func:`_lcp` for ``m`` contact points, made
    once per batch and reused at every instant: (qv, a, b, ok, lam, act, cb, idx, W,
    dl, mm, rhs, sol)."""
    return (np.zeros(m), np.zeros((m, 6)), np.zeros((m, 6)), np.zeros(m, np.bool_),
            np.zeros(m), np.zeros(m, np.bool_), np.zeros((m, 6)), np.empty(m, np.int64),
            np.zeros(6), np.zeros(6), np.empty((m, m)), np.empty(m), np.empty(m))


@njit(cache=True)
def contact_batch(q, trig, geo, cfg, cmount, crel, e, z, v, d0):
    """Solve a sequence of instants: ``e`` (n, 2) undeflected tip offsets, ``z`` (n,)
    robot heights, ``v`` (n, 2) table velocities; ``cfg`` = (friction smoothing
    speed, μ, c_loc, tolerance, max iterations, re-linearisation distance,
    force limit, entry height). Each instant is linearised about the previous
    instant's relative deflection (the first about ``d0``) and again about its own
    solution when that moved a face point by more than the re-linearisation
    distance (at most three times); an instant with the same inputs as the previous
    one reuses its solution. Returns wrench (n, 6), mount deflection (n, 6),
    relative deflection (n, 6), |f| (n,), and a summary (max residual (m), max |f|,
    max lateral mount deflection, max face tilt, first instant above the force
    limit, first instant with the face's highest point below the entry height;
    n when none). (Long for the same reason as :func:`_lcp`.)"""
    smooth, mu, c_loc, tol = cfg[0], cfg[1], cfg[2], cfg[3]
    max_iter = int(cfg[4])
    relin_m = cfg[5]
    ex = e[:, 0]
    ey = e[:, 1]
    vx = v[:, 0]
    vy = v[:, 1]
    n = ex.shape[0]
    m = q.shape[0]
    wr = np.zeros((n, 6))
    dm = np.zeros((n, 6))
    dr = np.zeros((n, 6))
    res = np.zeros(n)
    qv, a, b, ok, lam, act, cb, idx, W, dl, mm, rhs, sol = _lcp_workspace(m)
    dprev = d0.copy()
    rq = 0.0
    for i in range(m):
        rq = max(rq, math.sqrt(q[i, 0] ** 2 + q[i, 1] ** 2))
    for s in range(n):
        if s > 0 and ex[s] == ex[s - 1] and ey[s] == ey[s - 1] and z[s] == z[s - 1] \
                and vx[s] == vx[s - 1] and vy[s] == vy[s - 1]:
            wr[s] = wr[s - 1]
            dm[s] = dm[s - 1]
            dr[s] = dr[s - 1]
            res[s] = res[s - 1]
            continue
        vn = math.sqrt(vx[s] * vx[s] + vy[s] * vy[s] + smooth * smooth)
        r = 0.0
        for _p in range(3):
            _setup(q, trig, geo, ex[s], ey[s], z[s], vx[s] / vn, vy[s] / vn, mu, dprev, qv,
                   a, b, ok)
            r, _ = _lcp(qv, a, b, ok, crel, c_loc, tol, max_iter, lam, act, cb, idx, W, dl,
                        mm, rhs, sol)
            moved = abs(dl[0] - dprev[0]) + abs(dl[1] - dprev[1]) + abs(dl[2] - dprev[2]) \
                + rq * (abs(dl[3] - dprev[3]) + abs(dl[4] - dprev[4]) + abs(dl[5] - dprev[5]))
            for k in range(6):
                dprev[k] = dl[k]
            if moved <= relin_m:
                break
        for k in range(6):
            wr[s, k] = W[k]
            dr[s, k] = dl[k]
        _mv6(cmount, W, dm[s])
        res[s] = r
    # per-instant |f| and the summary
    fmag = np.empty(n)
    summ = np.zeros(6)
    summ[4] = n
    summ[5] = n
    for s in range(n):
        fmag[s] = math.sqrt(wr[s, 0] ** 2 + wr[s, 1] ** 2 + wr[s, 2] ** 2)
        tilt = math.sqrt((geo[9] + dm[s, 3]) ** 2 + (geo[10] + dm[s, 4]) ** 2)
        lat = math.sqrt(dm[s, 0] ** 2 + dm[s, 1] ** 2)
        top = z[s] + dr[s, 2] + rq * math.sqrt((geo[9] + dr[s, 3]) ** 2
                                               + (geo[10] + dr[s, 4]) ** 2)
        summ[0] = max(summ[0], res[s])
        summ[1] = max(summ[1], fmag[s])
        summ[2] = max(summ[2], lat)
        summ[3] = max(summ[3], tilt)
        if fmag[s] > cfg[6] and summ[4] == n:
            summ[4] = s
        if top < cfg[7] and summ[5] == n:
            summ[5] = s
    return wr, dm, dr, fmag, summ


@njit(cache=True)
def solve_states(q, trig, geo, ex, ey, z, ux, uy, mu, crel, c_loc, tol, max_iter, d0s):
    """Independent instants (no warm start): state s linearised about ``d0s[s]``.
    Returns wrench (n, 6), multipliers (n, m) and residual (n,) (for tests)."""
    n = ex.shape[0]
    m = q.shape[0]
    wr = np.zeros((n, 6))
    lams = np.zeros((n, m))
    res = np.zeros(n)
    qv, a, b, ok, lam, act, cb, idx, W, dl, mm, rhs, sol = _lcp_workspace(m)
    for s in range(n):
        _setup(q, trig, geo, ex[s], ey[s], z[s], ux[s], uy[s], mu[s], d0s[s], qv, a, b, ok)
        r, _ = _lcp(qv, a, b, ok, crel, c_loc, tol, max_iter, lam, act, cb, idx, W, dl, mm,
                    rhs, sol)
        wr[s] = W
        lams[s] = lam
        res[s] = r
    return wr, lams, res


@njit(cache=True)
def advance_period(q, trig, geo, cfg, cmount, crel, xyv, off, d0, t0, m0, moving0, stop_at0,
                   z0, target, speed, nsub, stride, dt, dt_fine, over_s0, hold_force, hold_s):
    """One sensor period of the bench in ``nsub`` physics steps of ``dt``.

    The table's path clock is an index m into the path samples ``xyv`` (rows x, y,
    vx, vy on a grid of ``dt_fine``): it advances ``stride`` per moving step, and in
    the step where the stop takes effect by the whole fine steps up to ``stop_at``
    (so the stop delay is resolved to dt_fine whatever the step). The robot height
    moves at ``speed`` towards ``target``. Then the contact (:func:`contact_batch`)
    and the time above ``hold_force`` (from ``over_s0``). Returns the step times, path
    indices, offsets e (n, 2), heights, wrench, mount deflection, relative
    deflection, the contact summary extended by (tip offset x, y incl. deflection at
    the period's end, 1 if the hold time was reached), and the new (m, moving,
    stop_at, z, over_s)."""
    tt = np.empty(nsub)
    idx = np.empty(nsub, np.int64)
    e = np.empty((nsub, 2))
    zs = np.empty(nsub)
    v = np.zeros((nsub, 2))
    m = m0
    moving = moving0
    stop_at = stop_at0
    for i in range(nsub):
        ti = t0 + (i + 1) * dt
        tt[i] = ti
        m, moving, stop_at, full = clock_step(ti, t0 + i * dt, dt_fine, stride, m, moving,
                                              stop_at)
        if full:
            v[i, 0] = xyv[m, 2]
            v[i, 1] = xyv[m, 3]
        idx[i] = m
        zs[i] = z_toward(z0, target, speed, dt, i)
        e[i, 0] = off[0] - xyv[m, 0]
        e[i, 1] = off[1] - xyv[m, 1]
    wr, dm, dr, fmag, summ = contact_batch(q, trig, geo, cfg, cmount, crel, e, zs, v, d0)
    over_s, held = hold_time(fmag, nsub, dt, over_s0, hold_force, hold_s)
    ext = np.empty(9)
    ext[:6] = summ
    ext[6] = e[nsub - 1, 0] + dm[nsub - 1, 0]
    ext[7] = e[nsub - 1, 1] + dm[nsub - 1, 1]
    ext[8] = held
    return tt, idx, e, zs, wr, dm, dr, ext, m, moving, stop_at, zs[nsub - 1], over_s
