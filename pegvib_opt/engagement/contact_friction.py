"""Rows, slip and the friction problem of the converged contact model
(:mod:`.contact_step`): the normal and tangent rows of a candidate, the slip of its
material point over a step, and the tangential problem over the friction disks
(:func:`_disk_qp`)."""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .contact_geometry import _face_xyz, support


@njit(cache=True)
def _rows(geo, ex, ey, z, d, qx, qy, a, t1, t2, k, tmp, pos):
    """Normal row a_k, tangent rows t1_k, t2_k (6-vectors (v, q × v)) of candidate k at
    linearisation point d; returns the normal gap (inf over the bore)."""
    _face_xyz(geo, ex, ey, z, d, qx, qy, pos)
    if support(geo, pos[0], pos[1], True, tmp) == 3:
        return np.inf
    gx = tmp[1]
    gy = tmp[2]
    nn = math.sqrt(gx * gx + gy * gy + 1.0)
    nx, ny, nz = -gx / nn, -gy / nn, 1.0 / nn
    # tangent basis: t1 along x projected on the plane, t2 = n × t1
    ux, uy, uz = 1.0 - nx * nx, -nx * ny, -nx * nz
    un = math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux / un, uy / un, uz / un
    vx, vy, vz = ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux
    _set_row(a, k, qx, qy, nx, ny, nz)
    _set_row(t1, k, qx, qy, ux, uy, uz)
    _set_row(t2, k, qx, qy, vx, vy, vz)
    return (pos[2] - tmp[0]) * nz


@njit(cache=True)
def _set_row(row, k, qx, qy, px, py, pz):
    row[k, 0] = px
    row[k, 1] = py
    row[k, 2] = pz
    row[k, 3] = qy * pz
    row[k, 4] = -qx * pz
    row[k, 5] = qx * py - qy * px


@njit(cache=True)
def _dot6(a, k, v):
    s = 0.0
    for j in range(6):
        s += a[k, j] * v[j]
    return s


@njit(cache=True)
def _face_move(geo, a, b):
    r = geo[14]
    return abs(a[0] - b[0]) + abs(a[1] - b[1]) + abs(a[2] - b[2]) + r * (
        abs(a[3] - b[3]) + abs(a[4] - b[4]) + abs(a[5] - b[5]))


@njit(cache=True)
def _tdot(t, k, v):
    return t[k, 0] * v[0] + t[k, 1] * v[1] + t[k, 2] * v[2]



@njit(cache=True)
def _slip(t1, t2, k, imp, d, dold, c_loc, f1, f2, p1, p2):
    """Slip (tangent-plane components) of candidate k's material point over the step."""
    s1 = _tdot(t1, k, imp) + _dot6(t1, k, d) - _dot6(t1, k, dold) + c_loc * (f1 - p1)
    s2 = _tdot(t2, k, imp) + _dot6(t2, k, d) - _dot6(t2, k, dold) + c_loc * (f2 - p2)
    return s1, s2


@njit(cache=True)
def _disk_proj(x, rad, n2):
    for u in range(n2 // 2):
        m = math.sqrt(x[2 * u] ** 2 + x[2 * u + 1] ** 2)
        if m > rad[u]:
            sc = rad[u] / m if m > 0.0 else 0.0
            x[2 * u] *= sc
            x[2 * u + 1] *= sc


@njit(cache=True)
def _disk_qp(D, s0, rad, x, n2, tol, y, xn, g):
    """min ½xᵀDx + s0ᵀx subject to |(x_2u, x_2u+1)| ≤ rad_u (D symmetric positive
    definite): accelerated projected gradient (FISTA with gradient restart), step 1/L
    with L a bound on D's largest eigenvalue (the largest row sum). Starts from x
    (projected); stops when a step moves the slip by less than ``tol`` (m). At the
    optimum the gradient (the slip) is zero inside a disk and anti-parallel to x on
    its boundary. Returns the last step's slip change (m)."""
    if n2 == 0:
        return 0.0
    L = 0.0
    for r in range(n2):
        t = 0.0
        for c in range(n2):
            t += abs(D[r, c])
        L = max(L, t)
    _disk_proj(x, rad, n2)
    for r in range(n2):
        y[r] = x[r]
    tk = 1.0
    step = np.inf
    for _k in range(200):
        for r in range(n2):
            t = s0[r]
            for c in range(n2):
                t += D[r, c] * y[c]
            g[r] = t
        for r in range(n2):
            xn[r] = y[r] - g[r] / L
        _disk_proj(xn, rad, n2)
        step = 0.0
        rs = 0.0
        for r in range(n2):
            step = max(step, abs(xn[r] - x[r]) * L)
            rs += (y[r] - xn[r]) * (xn[r] - x[r])
        tn = 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * tk * tk))
        if rs > 0.0:  # restart: momentum against the descent
            tn = 1.0
            for r in range(n2):
                y[r] = xn[r]
        else:
            for r in range(n2):
                y[r] = xn[r] + ((tk - 1.0) / tn) * (xn[r] - x[r])
        tk = tn
        for r in range(n2):
            x[r] = xn[r]
        if step < tol:
            break
    return step



@njit(cache=True, inline="always")
def _slot_wrench(t1, t2, lt, cslot, ok, nc, Wt):
    """Tangential wrench ``Wt`` of the slot forces ``lt`` of the candidates in use
    (``ok``), in the candidates' current tangent planes."""
    for j in range(6):
        Wt[j] = 0.0
    for k in range(nc):
        if ok[k]:
            sl = cslot[k]
            f1 = _tdot(t1, k, lt[sl])
            f2 = _tdot(t2, k, lt[sl])
            for j in range(6):
                Wt[j] += t1[k, j] * f1 + t2[k, j] * f2
