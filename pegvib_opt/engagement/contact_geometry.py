"""Analytic support and contact candidates of the converged contact model
(:mod:`.contact_step`): the geometry vector, the support height field (top plane,
torus fillet, chamfer cone, open bore) and the candidate points of the peg's bottom
face (golden-section minima along the rim and the mouth arc, the coarse rim points).
See :mod:`.contact_step` for the model."""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

# geo vector: 0..10 as in contact_kernel (slopes, waviness, R, R_m, tan α, tilt0),
# 11 r_f (fillet radius), 12 b, 13 a, 14 peg radius r
# cfg vector: 0 μ, 1 c_loc, 2 tol_m, 3 max_pass, 4 d_max_m, 5 min_frac,
# 6 force_limit, 7 entry_z, 8 min_frac_force, 9 n_rim, 10 n_arc, 11 gap cutoff (m),
# 12 window (m): candidates within it of the smallest gap enter a pass's solve,
# 13 step control (0 face move, 1 events + face move off the top, 2 events)


def geometry(slope_x, slope_y, wav_amp, wav_len, phx, phy, hole_r, chamfer_w, chamfer_h,
             tilt_x, tilt_y, edge_r, peg_r) -> np.ndarray:
    """The geometry vector (see the layout above)."""
    tan_a = chamfer_h / chamfer_w
    alpha = math.atan(tan_a)
    b = edge_r * math.tan(alpha / 2.0)
    a = edge_r * (math.sin(alpha) - math.tan(alpha / 2.0))
    return np.array([slope_x, slope_y, wav_amp, 2.0 * math.pi / wav_len, phx, phy, hole_r,
                     hole_r + chamfer_w, tan_a, tilt_x, tilt_y, edge_r, b, a, peg_r], float)


@njit(cache=True)
def support(geo, x, y, wavy, out):
    """Height and gradient of the support under (x, y): out = (h, ∂h/∂x, ∂h/∂y);
    returns the region (0 top, 1 fillet, 2 cone, 3 none: over the bore)."""
    h = geo[0] * x + geo[1] * y
    gx = geo[0]
    gy = geo[1]
    if wavy and geo[2] > 0.0:
        kw = geo[3]
        sx = math.sin(kw * x + geo[4])
        cx = math.cos(kw * x + geo[4])
        sy = math.sin(kw * y + geo[5])
        cy = math.cos(kw * y + geo[5])
        h += geo[2] * sx * sy
        gx += geo[2] * kw * cx * sy
        gy += geo[2] * kw * sx * cy
    rho = math.sqrt(x * x + y * y)
    reg = 0
    if rho < geo[6]:
        reg = 3
    elif rho < geo[7] + geo[12]:
        if rho >= geo[7] - geo[13] and geo[11] > 0.0:
            u = rho - geo[7] - geo[12]
            s = math.sqrt(max(geo[11] * geo[11] - u * u, 1e-30))
            h += -geo[11] + s
            dr = -u / s
            reg = 1
        else:
            h -= geo[8] * (geo[7] - rho)
            dr = geo[8]
            reg = 2
        gx += dr * x / rho
        gy += dr * y / rho
    out[0] = h
    out[1] = gx
    out[2] = gy
    return reg


@njit(cache=True)
def _face_xyz(geo, ex, ey, z, d, qx, qy, out):
    """World (hole-frame) position of face point q under relative deflection d."""
    out[0] = ex + qx + d[0] - d[5] * qy
    out[1] = ey + qy + d[1] + d[5] * qx
    out[2] = z + d[2] + (geo[9] + d[3]) * qy - (geo[10] + d[4]) * qx


@njit(cache=True)
def _vgap(geo, ex, ey, z, d, qx, qy, tmp, pos):
    """Vertical gap of face point q over the waviness-free support (+inf over the bore)."""
    _face_xyz(geo, ex, ey, z, d, qx, qy, pos)
    if support(geo, pos[0], pos[1], False, tmp) == 3:
        return np.inf
    return pos[2] - tmp[0]


@njit(cache=True)
def _rim_gap(geo, ex, ey, z, d, phi, tmp, pos):
    r = geo[14]
    return _vgap(geo, ex, ey, z, d, r * math.cos(phi), r * math.sin(phi), tmp, pos)


@njit(cache=True)
def _arc_q(geo, ex, ey, d, psi, rb, q):
    """Face point (tip frame) above the mouth-circle point at angle psi (first-order
    inverse of the face's small twist)."""
    px = rb * math.cos(psi) - ex - d[0]
    py = rb * math.sin(psi) - ey - d[1]
    q[0] = px + d[5] * py
    q[1] = py - d[5] * px


@njit(cache=True)
def _arc_gap(geo, ex, ey, z, d, psi, rb, tmp, pos, q):
    _arc_q(geo, ex, ey, d, psi, rb, q)
    if q[0] * q[0] + q[1] * q[1] >= geo[14] * geo[14]:
        return np.inf
    return _vgap(geo, ex, ey, z, d, q[0], q[1], tmp, pos)


_GR = 0.6180339887498949


@njit(cache=True)
def _golden_rim(geo, ex, ey, z, d, lo, hi, tmp, pos, tol):
    c = hi - _GR * (hi - lo)
    e = lo + _GR * (hi - lo)
    fc = _rim_gap(geo, ex, ey, z, d, c, tmp, pos)
    fe = _rim_gap(geo, ex, ey, z, d, e, tmp, pos)
    while hi - lo > tol:
        if fc <= fe:
            hi = e
            e = c
            fe = fc
            c = hi - _GR * (hi - lo)
            fc = _rim_gap(geo, ex, ey, z, d, c, tmp, pos)
        else:
            lo = c
            c = e
            fc = fe
            e = lo + _GR * (hi - lo)
            fe = _rim_gap(geo, ex, ey, z, d, e, tmp, pos)
    return c if fc <= fe else e


@njit(cache=True)
def _golden_arc(geo, ex, ey, z, d, lo, hi, rb, tmp, pos, q, tol):
    c = hi - _GR * (hi - lo)
    e = lo + _GR * (hi - lo)
    fc = _arc_gap(geo, ex, ey, z, d, c, rb, tmp, pos, q)
    fe = _arc_gap(geo, ex, ey, z, d, e, rb, tmp, pos, q)
    while hi - lo > tol:
        if fc <= fe:
            hi = e
            e = c
            fe = fc
            c = hi - _GR * (hi - lo)
            fc = _arc_gap(geo, ex, ey, z, d, c, rb, tmp, pos, q)
        else:
            lo = c
            c = e
            fc = fe
            e = lo + _GR * (hi - lo)
            fe = _arc_gap(geo, ex, ey, z, d, e, rb, tmp, pos, q)
    return c if fc <= fe else e


_CG = 0.3819660112501051  # 2 - golden ratio


@njit(cache=True)
def _gap1(arc, geo, ex, ey, z, d, x, rb, tmp, pos, q):
    """The gap along the rim (``arc`` False, x the rim angle) or the mouth arc."""
    if arc:
        return _arc_gap(geo, ex, ey, z, d, x, rb, tmp, pos, q)
    return _rim_gap(geo, ex, ey, z, d, x, tmp, pos)


@njit(cache=True)
def _brent_min(arc, geo, ex, ey, z, d, lo, hi, rb, tmp, pos, q, tol):
    """Minimum of the gap on [lo, hi] to ``tol`` (absolute, rad): Brent's method
    (parabolic steps through the three best points, golden-section steps when a
    parabola is not trusted or a value is +inf). Same minimum as a golden-section
    search to ``tol`` in a third of the evaluations on the smooth gaps here."""
    a = lo
    b = hi
    x = w = v = a + _CG * (b - a)
    fx = _gap1(arc, geo, ex, ey, z, d, x, rb, tmp, pos, q)
    fw = fv = fx
    dd = 0.0
    e = 0.0
    for _k in range(100):
        xm = 0.5 * (a + b)
        tol1 = tol
        tol2 = 2.0 * tol1
        if abs(x - xm) <= tol2 - 0.5 * (b - a):
            break
        golden = True
        if abs(e) > tol1 and fx < np.inf and fw < np.inf and fv < np.inf:
            r = (x - w) * (fx - fv)
            qq = (x - v) * (fx - fw)
            p = (x - v) * qq - (x - w) * r
            qq = 2.0 * (qq - r)
            if qq > 0.0:
                p = -p
            qq = abs(qq)
            etemp = e
            e = dd
            if not (abs(p) >= abs(0.5 * qq * etemp) or p <= qq * (a - x)
                    or p >= qq * (b - x)):
                dd = p / qq
                u = x + dd
                if u - a < tol2 or b - u < tol2:
                    dd = tol1 if xm >= x else -tol1
                golden = False
        if golden:
            e = (a - x) if x >= xm else (b - x)
            dd = _CG * e
        u = x + dd if abs(dd) >= tol1 else x + (tol1 if dd >= 0.0 else -tol1)
        fu = _gap1(arc, geo, ex, ey, z, d, u, rb, tmp, pos, q)
        if fu <= fx:
            if u >= x:
                a = x
            else:
                b = x
            v = w
            fv = fw
            w = x
            fw = fx
            x = u
            fx = fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v = w
                fv = fw
                w = u
                fw = fu
            elif fu <= fv or v == x or v == w:
                v = u
                fv = fu
    return x


@njit(cache=True)
def _add(cq, cslot, n, qx, qy, slot, sep):
    """Append candidate (qx, qy) unless one within ``sep`` is already there."""
    for k in range(n):
        if (cq[k, 0] - qx) ** 2 + (cq[k, 1] - qy) ** 2 < sep * sep:
            return n
    cq[n, 0] = qx
    cq[n, 1] = qy
    cslot[n] = slot
    return n + 1


@njit(cache=True)
def candidates(geo, cfg, ex, ey, z, d, cq, cslot, cw, lt):
    """Contact candidates of the face at (ex, ey, z) under deflection d: points q
    (tip frame) into ``cq`` with their slot numbers; returns how many. Order: the
    refined rim minima, the minima along the mouth arc, then the coarse rim points;
    a candidate closer than half the coarse spacing to an earlier one is left out
    (two contacts at one place would make the stick/slip split arbitrary). Only
    points within the window ``cfg[12]`` (plus the waviness amplitude) of the smallest
    gap, or loaded in ``lt``, are returned: no other can carry load after this
    iteration's solve."""
    nrim = int(cfg[9])
    narc = int(cfg[10])
    cut = cfg[11]
    r = geo[14]
    tmp, pos, q, g, ga = cw
    win = cfg[12] + 2.0 * geo[2]
    n = 0
    dphi = 2.0 * math.pi / nrim
    sep = 0.5 * r * dphi
    gbest = np.inf
    for i in range(nrim):
        g[i] = _rim_gap(geo, ex, ey, z, d, i * dphi, tmp, pos)
        gbest = min(gbest, g[i])
    for i in range(nrim):
        gp = g[i - 1] if i > 0 else g[nrim - 1]
        gn = g[i + 1] if i < nrim - 1 else g[0]
        if g[i] < cut and g[i] <= gp and g[i] < gn:
            phi = _brent_min(False, geo, ex, ey, z, d, (i - 1) * dphi, (i + 1) * dphi, 0.0,
                             tmp, pos, q, 5e-7)
            gm = _rim_gap(geo, ex, ey, z, d, phi, tmp, pos)
            gbest = min(gbest, gm)
            if gm < gbest + win or _loaded(lt, nrim + i):
                n = _add(cq, cslot, n, r * math.cos(phi), r * math.sin(phi), nrim + i, 1e-9)
    # the mouth circle's arc under the face
    rb = geo[7] + geo[12]
    cx = ex + d[0]
    cy = ey + d[1]
    cm = math.sqrt(cx * cx + cy * cy)
    if cm > 1e-12 and abs(rb - r) < cm < rb + r:
        cb = (rb * rb + cm * cm - r * r) / (2.0 * rb * cm)
        beta = math.acos(min(1.0, max(-1.0, cb)))
        psic = math.atan2(cy, cx)
        lo = psic - beta
        step = 2.0 * beta / narc
        for j in range(narc):
            ga[j] = _arc_gap(geo, ex, ey, z, d, lo + (j + 0.5) * step, rb, tmp, pos, q)
        for j in range(narc):
            left = ga[j - 1] if j > 0 else np.inf
            right = ga[j + 1] if j < narc - 1 else np.inf
            if ga[j] < cut and ga[j] <= left and ga[j] < right:
                a0 = lo + max(j - 0.5, 0.0) * step
                a1 = lo + min(j + 1.5, narc) * step
                psi = _brent_min(True, geo, ex, ey, z, d, a0, a1, rb, tmp, pos, q, 5e-7)
                gm = _arc_gap(geo, ex, ey, z, d, psi, rb, tmp, pos, q)
                b = int(((psi % (2 * math.pi)) / (2 * math.pi)) * nrim) % nrim
                if not (gm < gbest + win or _loaded(lt, 2 * nrim + b)):
                    continue
                gbest = min(gbest, gm)
                _arc_q(geo, ex, ey, d, psi, rb, q)
                # an arc minimum at the rim is the rim's own minimum (found above)
                if q[0] * q[0] + q[1] * q[1] < (r - 1e-5) ** 2:
                    n = _add(cq, cslot, n, q[0], q[1], 2 * nrim + b, 1e-9)
    for i in range(nrim):
        if g[i] < gbest + win or _loaded(lt, i):
            n = _add(cq, cslot, n, r * math.cos(i * dphi), r * math.sin(i * dphi), i, sep)
    return n


@njit(cache=True)
def _loaded(lt, s):
    return lt[s, 0] != 0.0 or lt[s, 1] != 0.0 or lt[s, 2] != 0.0



@njit(cache=True)
def min_vertical_gap(geo, cfg, ex, ey, z, d):
    """Smallest vertical gap (m) between the face and the piece over all candidates
    (full surface; +inf with the face over the bore)."""
    nrim = int(cfg[9])
    mcap = 2 * nrim + int(cfg[10])
    cq = np.empty((mcap, 2))
    cslot = np.empty(mcap, np.int64)
    cw = (np.empty(3), np.empty(3), np.empty(2), np.empty(nrim), np.empty(int(cfg[10])))
    nc = candidates(geo, cfg, ex, ey, z, d, cq, cslot, cw, np.zeros((3 * nrim, 3)))
    tmp = np.empty(3)
    pos = np.empty(3)
    best = np.inf
    for k in range(nc):
        _face_xyz(geo, ex, ey, z, d, cq[k, 0], cq[k, 1], pos)
        if support(geo, pos[0], pos[1], True, tmp) != 3:
            best = min(best, pos[2] - tmp[0])
    return best

