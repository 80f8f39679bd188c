"""Converged quasi-static contact dynamics of the peg's bottom face (compiled, numba):
the bench's physics step (issue 19). It replaces the fixed rim sampling and the
fixed number of re-linearisations of :mod:`.contact_kernel` (kept there as the
static LCP checked against scipy).

Geometry (analytic surfaces, hole frame, m)
-------------------------------------------
* top plane (with its µm waviness) for ρ ≥ R_m + b;
* a torus fillet of radius r_f (``edge_radius_m``) where the plane meets the
  chamfer, for R_m − a ≤ ρ < R_m + b, b = r_f tan(α/2), a = r_f (sin α − tan(α/2)),
  tangent to both (the support is C¹, so the contact normal turns continuously
  when the rim crosses the mouth edge and the solve below converges; r_f = 0 is the
  sharp edge);
* the 45° chamfer cone for R ≤ ρ < R_m − a; nothing over the bore (ρ < R).
R_m = R + w is the mouth radius, α the chamfer angle.

Contact candidates (no sampling resolution)
--------------------------------------------
The face is a rigid disk of radius r. The points of it that can touch are
(1) the local minima of the vertical gap along the rim, located by golden-section
search to 1e-6 rad from a bracket of ``n_rim`` coarse angles; (2) the local minima
along the arc of the mouth circle ρ = R_m + b that lies under the face (the face
resting on the lip edge, which the rim alone cannot see); (3) the ``n_rim`` coarse
rim points themselves, which carry the load only when the face sits flat (then the
centre of pressure may be anywhere in their polygon). The minima are located on the
surface without its µm waviness (their position moves by less than the waviness
slope times the rim radius); every gap and normal is then evaluated on the full
surface.

Step (from the state at the start of a step to its end)
-------------------------------------------------------
Unknowns: normal force λ_n ≥ 0 and tangential force λ_t (a 3-vector in the
tangent plane) per candidate; the relative deflection δ = C_rel Σ G_iᵀ λ_i (mount
in series with the piece's vertical spring). Conditions at the end of the step:

* gap g_i(δ) + c_loc λ_n ≥ 0 ⟂ λ_n ≥ 0 (exact active-set LCP, :func:`.contact_kernel._lcp`);
* Coulomb friction with stick–slip on the *actual* slip of the peg's material point
  over the step, s_i = P_t (ΔP_imposed + J(q_i)(δ − δ_old)) + c_loc Δλ_t (the table
  move, the robot's z move and the mount's own deflection change): stick (s = 0)
  while |λ_t| ≤ μ λ_n, otherwise λ_t = −μ λ_n s/|s|. At given normal forces this is
  the convex problem min ½ λ_tᵀ D λ_t + s_0ᵀ λ_t over the friction disks (maximum
  dissipation; its gradient is the slip), solved by an accelerated projected
  gradient (:func:`_disk_qp`); normal and tangential solves alternate to the
  tolerance;
* geometry re-linearised about δ until a face point moves by less than ``tol_m``
  between passes and the friction fixed point is met to ``tol_m``; a step that
  does not converge in ``max_pass`` passes reports ``converged = False`` (the bench
  bisects it and logs what remains).

At a converged step the friction work Σ λ_t · s is ≤ 0 (stick: s = 0; slip: λ_t
anti-parallel to s). The stepper (:func:`run_steps`) bisects any step whose
solution moves a face point more than ``d_max_m`` or does not converge, and locates
the instant the force crosses the robot's force limit, so neither depends on the
step the user chose.
"""
from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .contact_friction import (  # noqa: F401  (re-exported)
    _disk_proj,
    _disk_qp,
    _dot6,
    _face_move,
    _rows,
    _set_row,
    _slip,
    _slot_wrench,
    _tdot,
)
from .contact_geometry import (  # noqa: F401  (re-exported)
    _GR,
    _add,
    _arc_gap,
    _arc_q,
    _face_xyz,
    _golden_arc,
    _golden_rim,
    _loaded,
    _rim_gap,
    _vgap,
    candidates,
    geometry,
    min_vertical_gap,
    support,
)
from .contact_kernel import _lcp, _mv6
from .period_clock import clock_step, hold_time, z_toward

# geo vector: 0..10 as in contact_kernel (slopes, waviness, R, R_m, tan α, tilt0),
# 11 r_f (fillet radius), 12 b, 13 a, 14 peg radius r
# cfg vector: 0 μ, 1 c_loc, 2 tol_m, 3 max_pass, 4 d_max_m, 5 min_frac,
# 6 force_limit, 7 entry_z, 8 min_frac_force, 9 n_rim, 10 n_arc, 11 gap cutoff (m),
# 12 window (m): candidates within it of the smallest gap enter a pass's solve,
# 13 step control (0 face move, 1 events + face move off the top, 2 events)

#: length of :func:`run_steps`' summary; :func:`advance_period` appends 3 entries
SUMMARY_LEN = 15
N_SLOT_FACTOR = 3  # candidate slots: n_rim fixed + n_rim refined rim minima + n_rim arc bins


@njit(cache=True)
def workspace(nrim, narc, nslot):
    """Scratch arrays of :func:`solve_step` (made once per :func:`run_steps` call)."""
    mcap = 2 * nrim + narc
    cw = (np.empty(3), np.empty(3), np.empty(2), np.empty(nrim), np.empty(narc))
    return (np.empty((mcap, 2)), np.empty(mcap, np.int64), np.zeros((mcap, 6)),
            np.zeros((mcap, 6)), np.zeros((mcap, 6)), np.zeros(mcap),
            np.zeros(mcap, np.bool_), np.zeros(mcap), np.zeros(mcap),
            np.zeros(mcap, np.bool_), np.zeros((mcap, 6)), np.empty(mcap, np.int64),
            np.zeros(6), np.zeros(6), np.empty((mcap, mcap)), np.empty(mcap),
            np.empty(mcap), np.empty(3), np.empty(3), np.zeros(6), np.zeros(6),
            np.zeros(6), np.zeros(6), np.empty(mcap, np.int64),
            np.empty((2 * mcap, 2 * mcap)), np.empty(2 * mcap), np.empty(2 * mcap),
            np.empty((2 * mcap, 6)), np.empty(mcap), np.empty(2 * mcap), np.empty(2 * mcap),
            np.empty(2 * mcap), np.zeros(nslot, np.bool_), cw)



@njit(cache=True)
def solve_step(geo, cfg, crel, e0x, e0y, z0, e1x, e1y, z1, dold, lt, lt_prev, W, dnew, ws):
    """One step from inputs (e0, z0) with relative deflection ``dold`` to (e1, z1).

    ``lt`` (slots, 3): tangential force per candidate slot (world frame), warm start
    in, solution out; ``lt_prev``: the same at the start of the step. Each iteration
    re-linearises the geometry about the current deflection (relaxed when it stops
    contracting), then alternates the normal LCP (exact active set, tangential forces
    as loads) and the tangential problem at those normal forces (:func:`_disk_qp`).
    Iterates until a face point moves less than ``tol_m`` per iteration and the
    friction problem is met to ``tol_m`` (in metres of slip). Fills ``W`` and
    ``dnew``; ``ws`` the scratch arrays of :func:`workspace`. Returns (converged,
    residual (m), friction work (J), iterations, contacts)."""
    mu = cfg[0]
    c_loc = cfg[1]
    tol = cfg[2]
    max_it = int(cfg[3])
    (cq, cslot, a, t1, t2, gap, ok, qv, lam, act, cb, idx, Wn, dl, mm, rhs, sol, tmp, pos,
     Wt, dt, ct1, ct2, lk, mt, rt, xt, ctt, rad, yq, xq, gq, used, cw) = ws
    d = dold.copy()
    dlin = dold.copy()
    dprev = dold.copy()
    imp = np.array([e1x - e0x, e1y - e0y, z1 - z0])
    resid = np.inf
    nit = 0
    nc = 0
    converged = False
    omega = 1.0
    last_move = np.inf
    for _it in range(max_it):
        nit += 1
        nc = candidates(geo, cfg, e1x, e1y, z1, dlin, cq, cslot, cw, lt)
        gmin = np.inf
        for k in range(nc):
            gap[k] = _rows(geo, e1x, e1y, z1, dlin, cq[k, 0], cq[k, 1], a, t1, t2, k, tmp, pos)
            gmin = min(gmin, gap[k])
        for k in range(nc):
            sl = cslot[k]
            ok[k] = gap[k] < gmin + cfg[12] or (gap[k] < np.inf and (
                lt[sl, 0] != 0.0 or lt[sl, 1] != 0.0 or lt[sl, 2] != 0.0))
        # tangential loads from the slot forces, in this iteration's tangent planes
        _slot_wrench(t1, t2, lt, cslot, ok, nc, Wt)
        _mv6(crel, Wt, dt)
        fres = np.inf
        # inexact inner solves: while the geometry is still moving, the normal /
        # tangential alternation (and the friction QP) is solved only to a fraction of
        # the last pass's move; at the end both are solved to the tolerance
        itol = max(0.1 * tol, 0.05 * last_move) if cfg[14] > 0.0 and _it < max_it - 3 \
            else 0.1 * tol
        exact = itol <= 0.1 * tol
        ftol = 0.01 * tol if exact else min(0.1 * itol, 1e-3)
        inner_chg = np.inf
        # (a pass whose inexact solve already meets the tolerance is finished
        # exactly at the same linearisation before it may count as converged)
        for _rep in range(2):
            for _inner in range(15):
                for k in range(nc):
                    qv[k] = gap[k] - _dot6(a, k, dlin) + _dot6(a, k, dt) if ok[k] else 0.0
                _lcp(qv[:nc], a[:nc], a[:nc], ok[:nc], crel, c_loc, 1e-13, 200, lam[:nc],
                     act[:nc], cb[:nc], idx[:nc], Wn, dl, mm, rhs, sol)
                # the tangential problem at these normal forces: min ½xᵀDx + s0ᵀx over the
                # friction disks |x_i| ≤ μ λ_n,i (its gradient is the slip), exactly convex
                nl = 0
                for k in range(nc):
                    sl = cslot[k]
                    if ok[k] and (lam[k] > 0.0 or lt[sl, 0] != 0.0 or lt[sl, 1] != 0.0
                                  or lt[sl, 2] != 0.0):
                        lk[nl] = k
                        nl += 1
                for u in range(nl):
                    k = lk[u]
                    sl = cslot[k]
                    _mv6(crel, t1[k], ctt[2 * u])
                    _mv6(crel, t2[k], ctt[2 * u + 1])
                    xt[2 * u] = _tdot(t1, k, lt[sl])
                    xt[2 * u + 1] = _tdot(t2, k, lt[sl])
                    rad[u] = mu * lam[k]
                    p1 = _tdot(t1, k, lt_prev[sl])
                    p2 = _tdot(t2, k, lt_prev[sl])
                    rt[2 * u] = _tdot(t1, k, imp) + _dot6(t1, k, dl) - _dot6(t1, k, dold) \
                        - c_loc * p1
                    rt[2 * u + 1] = _tdot(t2, k, imp) + _dot6(t2, k, dl) - _dot6(t2, k, dold) \
                        - c_loc * p2
                for u in range(nl):
                    ku = lk[u]
                    for v in range(nl):
                        for m in range(2):
                            cv = ctt[2 * v + m]
                            mt[2 * u, 2 * v + m] = _dot6(t1, ku, cv)
                            mt[2 * u + 1, 2 * v + m] = _dot6(t2, ku, cv)
                    mt[2 * u, 2 * u] += c_loc
                    mt[2 * u + 1, 2 * u + 1] += c_loc
                n2 = 2 * nl
                fres = _disk_qp(mt, rt, rad, xt, n2, ftol, yq, xq, gq)
                # back to slot forces, the tangential wrench and the deflection
                for j in range(6):
                    Wt[j] = 0.0
                for u in range(nl):
                    k = lk[u]
                    sl = cslot[k]
                    for j in range(3):
                        lt[sl, j] = t1[k, j] * xt[2 * u] + t2[k, j] * xt[2 * u + 1]
                    for j in range(6):
                        Wt[j] += t1[k, j] * xt[2 * u] + t2[k, j] * xt[2 * u + 1]
                for j in range(6):
                    dprev[j] = d[j]
                _mv6(crel, Wt, dt)
                for j in range(6):
                    d[j] = dl[j] + dt[j]
                inner_chg = _face_move(geo, d, dprev)
                if inner_chg < itol:
                    break
            if exact or _face_move(geo, d, dlin) >= tol:
                break
            exact = True
            itol = 0.1 * tol
            ftol = 0.01 * tol
        for k in range(nc):
            if not ok[k]:
                sl = cslot[k]
                lt[sl, 0] = 0.0
                lt[sl, 1] = 0.0
                lt[sl, 2] = 0.0
        move = _face_move(geo, d, dlin)
        resid = max(move, fres, inner_chg)
        if exact and move < tol and fres < tol and inner_chg < tol:
            for j in range(6):
                dlin[j] = d[j]
            converged = True
            break
        # relax the re-linearisation when it stops contracting (a contact at the
        # edge of its support alternating on and off between passes)
        if _it >= 2 and move > 0.7 * last_move:
            omega = max(0.125, 0.5 * omega)
        last_move = move
        for j in range(6):
            dlin[j] = dlin[j] + omega * (d[j] - dlin[j])
    # slots no candidate uses now carry nothing
    nslot = lt.shape[0]
    used[:] = False
    for k in range(nc):
        if ok[k]:
            used[cslot[k]] = True
    for s in range(nslot):
        if not used[s]:
            lt[s, 0] = 0.0
            lt[s, 1] = 0.0
            lt[s, 2] = 0.0
    # the result: the wrench of the final multipliers and the deflection it gives
    _slot_wrench(t1, t2, lt, cslot, ok, nc, Wt)
    for j in range(6):
        W[j] = Wn[j] + Wt[j]
    _mv6(crel, W, dnew)
    work = 0.0
    ncont = 0
    nrim = int(cfg[9])
    mask = 0
    nref = 0
    for k in range(nc):
        if not ok[k]:
            continue
        sl = cslot[k]
        if lam[k] > 0.0:
            ncont += 1
            _face_xyz(geo, e1x, e1y, z1, dnew, cq[k, 0], cq[k, 1], pos)
            mask |= 1 << support(geo, pos[0], pos[1], False, tmp)
            if sl >= nrim:
                nref += 1
        f1 = _tdot(t1, k, lt[sl])
        f2 = _tdot(t2, k, lt[sl])
        if f1 == 0.0 and f2 == 0.0:
            continue
        p1 = _tdot(t1, k, lt_prev[sl])
        p2 = _tdot(t2, k, lt_prev[sl])
        s1, s2 = _slip(t1, t2, k, imp, dnew, dold, c_loc, f1, f2, p1, p2)
        work += f1 * s1 + f2 * s2
    # the contact signature: the support regions touched and the number of located
    # (rim or arc) minima in contact; a change over a step is a contact event
    return converged, resid, work, nit, mask + 16 * min(nref, 3)



@njit(cache=True)
def run_steps(geo, cfg, crel, cmount, ex, ey, z, d0, lt, stop_on_limit, sig0):
    """Steps through the inputs ``ex, ey, z`` (n + 1 instants; instant 0 is the state
    ``d0``; ``lt`` the slots' tangential forces, see :func:`solve_step`, updated in
    place), each step bisected until it moves a face point by at most
    ``d_max_m`` (down to ``min_frac`` of the step) and, if its solve does not converge,
    twice (then accepted and counted), and, with ``stop_on_limit``, the
    first crossing of the force limit located to ``min_frac_force`` of a step.

    Returns per instant 1..n: wrench (n, 6), mount deflection (n, 6), relative
    deflection (n, 6), |f| (n,), and a summary: (max residual (m), max |f|,
    max lateral mount deflection, max face tilt, index of the step where the force
    limit was crossed (n if none; the outputs end there), index of the first step
    with the face's highest point below the entry height (n if none), friction
    work (J), largest work of one step (J), unconverged steps, substeps taken,
    max vertical force, fraction of the stop step at which the limit was crossed,
    solves attempted, geometry iterations)."""
    d_max = cfg[4]
    min_frac = cfg[5]
    flimit = cfg[6]
    min_frac_f = cfg[8]
    n = ex.shape[0] - 1
    wr = np.zeros((n, 6))
    dm = np.zeros((n, 6))
    dr = np.zeros((n, 6))
    fmag = np.zeros(n)
    summ = np.zeros(SUMMARY_LEN)
    summ[4] = n
    summ[5] = n
    rq = geo[14]
    d = d0.copy()
    W = np.zeros(6)
    dn = np.zeros(6)
    lt_save = lt.copy()
    Wl = np.zeros(6)
    ws = workspace(int(cfg[9]), int(cfg[10]), lt.shape[0])
    f_prev = 0.0
    # the substep carries over from step to step and is sized from the last solve's
    # face move (a step controller), so a step that needs substeps does not first try
    # the whole step each time
    h_next = 1.0
    sig = int(sig0)
    mode = int(cfg[13])
    for i in range(n):
        same = ex[i + 1] == ex[i] and ey[i + 1] == ey[i] and z[i + 1] == z[i]
        if same and i > 0:
            wr[i] = wr[i - 1]
            dm[i] = dm[i - 1]
            dr[i] = dr[i - 1]
            fmag[i] = fmag[i - 1]
            continue
        frac = 0.0
        hc = h_next  # the controller's substep (fraction of the step)
        unconv = False
        while frac < 1.0 - 1e-12:
            h = min(hc, 1.0 - frac)
            f1 = frac + h
            ax = ex[i] + frac * (ex[i + 1] - ex[i])
            ay = ey[i] + frac * (ey[i + 1] - ey[i])
            az = z[i] + frac * (z[i + 1] - z[i])
            bx = ex[i] + f1 * (ex[i + 1] - ex[i])
            by = ey[i] + f1 * (ey[i + 1] - ey[i])
            bz = z[i] + f1 * (z[i + 1] - z[i])
            lt_save[:, :] = lt
            conv, res, work, npass, sig1 = solve_step(geo, cfg, crel, ax, ay, az, bx, by, bz,
                                                      d, lt, lt_save, W, dn, ws)
            summ[12] += 1
            summ[13] += npass
            fm = math.sqrt(W[0] * W[0] + W[1] * W[1] + W[2] * W[2])
            mv = _face_move(geo, dn, d)
            # a contact event (the signature changed: a surface entered or left, a
            # contact made or lost) is located to min_frac of the step (modes 1, 2); the
            # face-move bound applies everywhere (mode 0), off the flat top (mode 1) or
            # never (mode 2)
            bounded = mode == 0 or (mode == 1 and ((sig1 & 14) != 0 or (sig & 14) != 0))
            if not bounded:
                mv = 0.0
            big = mv > d_max or (mode != 0 and sig1 != sig)
            over = stop_on_limit and fm > flimit and f_prev <= flimit
            # bisect a step that moves the face too far (down to min_frac) or does not
            # converge (twice at most: a nearer start rarely helps more, and each
            # failed solve costs its full iteration budget)
            if big and h > min_frac:
                lt[:, :] = lt_save
                hc = max(min_frac, h * (max(0.125, min(0.5, 0.8 * d_max / mv))
                                        if mv > d_max else 0.5))
                continue
            if not conv and h > 0.25 and h > min_frac:
                lt[:, :] = lt_save
                hc = 0.5 * h
                continue
            if over and h > min_frac_f:
                lt[:, :] = lt_save
                hc = 0.5 * h
                continue
            # accept
            summ[9] += 1
            if not conv:
                unconv = True
            summ[0] = max(summ[0], res)
            summ[6] += work
            summ[7] = max(summ[7], work)
            for j in range(6):
                d[j] = dn[j]
                Wl[j] = W[j]
            f_prev = fm
            frac = f1
            sig = sig1
            if over:
                break
            grown = max(min_frac, h * (2.0 if mv < 0.4 * d_max
                                       else max(0.125, 0.8 * d_max / mv)))
            hc = min(1.0, max(grown, hc) if h < hc else grown)
        h_next = max(hc, min_frac)
        if unconv:
            summ[8] += 1
        for j in range(6):
            wr[i, j] = Wl[j]
            dr[i, j] = d[j]
        _mv6(cmount, Wl, dm[i])
        fmag[i] = f_prev
        summ[1] = max(summ[1], f_prev)
        summ[10] = max(summ[10], Wl[2])
        tilt = math.sqrt((geo[9] + dm[i, 3]) ** 2 + (geo[10] + dm[i, 4]) ** 2)
        lat = math.sqrt(dm[i, 0] ** 2 + dm[i, 1] ** 2)
        summ[2] = max(summ[2], lat)
        summ[3] = max(summ[3], tilt)
        top = z[i + 1] + d[2] + rq * math.sqrt((geo[9] + d[3]) ** 2 + (geo[10] + d[4]) ** 2)
        if top < cfg[7] and summ[5] == n:
            summ[5] = i
        if stop_on_limit and f_prev > flimit:
            summ[4] = i
            summ[11] = frac
            # the instant the limit was crossed: the rest of the period does not happen
            for k in range(i + 1, n):
                wr[k] = wr[i]
                dm[k] = dm[i]
                dr[k] = dr[i]
                fmag[k] = fmag[i]
            break
    summ[14] = sig
    return wr, dm, dr, fmag, summ


@njit(cache=True)
def advance_period(geo, cfg, crel, cmount, xyv, off, d0, lt, t0, m0, moving0, stop_at0, z0,
                   target, speed, nsub, stride, dt, dt_fine, over_s0, hold_force, hold_s,
                   e_start, stop_on_limit, sig0):
    """One sensor period of the bench in ``nsub`` physics steps of ``dt`` (the table and
    robot as in :func:`.contact_kernel.advance_period`), each step solved by
    :func:`run_steps` from the period's start state (``e_start`` the tip offset, ``d0``
    the relative deflection, ``lt`` the contact slots' tangential forces, updated in
    place). Returns the step times, path indices, offsets e (n, 2), heights, wrench,
    mount deflection, relative deflection, the summary of :func:`run_steps` extended
    by (tip offset x, y incl. deflection at the period's end, 1 if the hold time was
    reached), and the new (m, moving, stop_at, z, over_s)."""
    tt = np.empty(nsub)
    idx = np.empty(nsub, np.int64)
    ex = np.empty(nsub + 1)
    ey = np.empty(nsub + 1)
    zs = np.empty(nsub + 1)
    ex[0] = e_start[0]
    ey[0] = e_start[1]
    zs[0] = z0
    m = m0
    moving = moving0
    stop_at = stop_at0
    for i in range(nsub):
        ti = t0 + (i + 1) * dt
        tt[i] = ti
        m, moving, stop_at, _full = clock_step(ti, t0 + i * dt, dt_fine, stride, m, moving,
                                               stop_at)
        idx[i] = m
        zs[i + 1] = z_toward(z0, target, speed, dt, i)
        ex[i + 1] = off[0] - xyv[m, 0]
        ey[i + 1] = off[1] - xyv[m, 1]
    wr, dm, dr, fmag, summ = run_steps(geo, cfg, crel, cmount, ex, ey, zs, d0, lt,
                                       stop_on_limit, sig0)
    over_s, held = hold_time(fmag, nsub, dt, over_s0, hold_force, hold_s)
    e = np.empty((nsub, 2))
    for i in range(nsub):
        e[i, 0] = ex[i + 1]
        e[i, 1] = ey[i + 1]
    ext = np.empty(summ.shape[0] + 3)
    ext[:summ.shape[0]] = summ
    ext[summ.shape[0]] = e[nsub - 1, 0] + dm[nsub - 1, 0]
    ext[summ.shape[0] + 1] = e[nsub - 1, 1] + dm[nsub - 1, 1]
    ext[summ.shape[0] + 2] = held
    zend = zs[nsub]
    if summ[4] < nsub:  # stopped at the force limit: the robot stays where it stopped
        k = int(summ[4])
        zend = zs[k] + summ[11] * (zs[k + 1] - zs[k])
        for i in range(k, nsub):
            zs[i + 1] = zend
    return tt, idx, e, zs[1:], wr, dm, dr, ext, m, moving, stop_at, zend, over_s
