"""Compiled evaluation of a :class:`~pegvib_opt.paths.base.TabulatedPath` (private): the
fold of a time onto the forward pass, the node search and the interpolation in one loop
per query, with the arithmetic of the NumPy code it replaces (tested equal)."""

from __future__ import annotations

import numpy as np

from .._jit import njit


@njit(cache=True, inline="always")
def _fold1(t, T):
    if t <= T:
        tau = t
        if tau < 0.0:
            tau = 0.0
        return tau, 1.0
    m = np.mod(t, 2.0 * T)
    if m > T:
        return 2.0 * T - m, -1.0
    return m, 1.0


@njit(cache=True, inline="always")
def _locate1(nodes, tau, hint):
    """The interval of searchsorted(nodes, tau, "right") − 1 clipped to [0, n − 2],
    tried first at ``hint`` and the one after it (queries come mostly in order)."""
    n = nodes.size
    i = -1
    if hint >= 0 and hint <= n - 2 and nodes[hint] <= tau:
        if tau < nodes[hint + 1]:
            i = hint
        elif hint + 2 <= n - 1 and tau < nodes[hint + 2]:
            i = hint + 1
    if i < 0:
        i = np.searchsorted(nodes, tau, side="right") - 1
        if i < 0:
            i = 0
        elif i > n - 2:
            i = n - 2
    h = nodes[i + 1] - nodes[i]
    return i, h, (tau - nodes[i]) / h


@njit(cache=True)
def lin_eval(nodes, a, b, T, tq, odd):
    """(a(t), b(t)) linear between nodes, odd (sign-flipped) on backward passes if
    ``odd``, for every query time ``tq``."""
    n = tq.size
    va = np.empty(n)
    vb = np.empty(n)
    i = 0
    for k in range(n):
        tau, sign = _fold1(tq[k], T)
        i, h, u = _locate1(nodes, tau, i)
        x = a[i] + u * (a[i + 1] - a[i])
        y = b[i] + u * (b[i + 1] - b[i])
        if odd:
            x = x * sign
            y = y * sign
        va[k] = x
        vb[k] = y
    return va, vb


@njit(cache=True)
def lin_norm(nodes, a, b, T, tq):
    """|(a(t), b(t))| for every query time (the norm is the same on both passes)."""
    n = tq.size
    out = np.empty(n)
    i = 0
    for k in range(n):
        tau, sign = _fold1(tq[k], T)
        i, h, u = _locate1(nodes, tau, i)
        x = a[i] + u * (a[i + 1] - a[i])
        y = b[i] + u * (b[i + 1] - b[i])
        out[k] = np.hypot(x, y)
    return out


@njit(cache=True)
def hermite_eval(nodes, x, y, vx, vy, T, tq):
    """Cubic Hermite position of (x, v) at every query time."""
    n = tq.size
    ox = np.empty(n)
    oy = np.empty(n)
    i = 0
    for k in range(n):
        tau, sign = _fold1(tq[k], T)
        i, h, u = _locate1(nodes, tau, i)
        h00 = (1 + 2 * u) * (1 - u) ** 2
        h10 = u * (1 - u) ** 2
        h01 = u * u * (3 - 2 * u)
        h11 = u * u * (u - 1)
        ox[k] = h00 * x[i] + h10 * h * vx[i] + h01 * x[i + 1] + h11 * h * vx[i + 1]
        oy[k] = h00 * y[i] + h10 * h * vy[i] + h01 * y[i + 1] + h11 * h * vy[i + 1]
    return ox, oy
