"""Compiled (numba) kernel of Stronge's law, one impact at a time. Private.

The same algorithm, tolerances and events as the vectorised kernel of
:mod:`.stronge` (``_run``: Dormand-Prince 5(4) in the normal impulse through the
sliding phase with the step limited so that the slip speed at most halves, safeguarded
Newton on the step length at the events ``u_n = 0`` and ``w = (1 − e²) W_c``, removal
of the last 1e-9 of the slip, stick or re-slide in the constant direction, closed-form
linear finish), written per point in scalars: the vectorised kernel runs every point of
a batch until its slowest point finishes (~1.5 ms per impact); here each point takes
its own steps (a few µs). Real arithmetic only: the complex-step derivatives
(``derivatives=True``) stay on the vectorised kernel, which, with
:func:`~.stronge.stronge_reference` (``scipy.integrate.solve_ivp``), is this kernel's
test oracle.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

# Dormand-Prince 5(4) (the tableau of .stronge)
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
_B1, _B3, _B4, _B5, _B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
_E1 = 35 / 384 - 5179 / 57600
_E3 = 500 / 1113 - 7571 / 16695
_E4 = 125 / 192 - 393 / 640
_E5 = -2187 / 6784 + 92097 / 339200
_E6 = 11 / 84 - 187 / 2100
_E7 = -1 / 40
_C2, _C3, _C4, _C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9

_TOL = 1e-11
_TOL_U = 1e-12
_STOP = 1e-9
_CREEP = 1e-6
_MAX_STEPS = 20000

_OPTS = {"cache": True, "error_model": "numpy"}


@njit(inline="always", **_OPTS)
def _rhs(W, u0, mu, x, y0, y1):
    """d(p_t, p_tp, w)/dx while sliding: μ u_T/|u_T| and u_n."""
    un = u0[0] - (W[0, 0] * x + W[0, 1] * y0 + W[0, 2] * y1)
    ut = u0[1] - (W[1, 0] * x + W[1, 1] * y0 + W[1, 2] * y1)
    utp = u0[2] - (W[2, 0] * x + W[2, 1] * y0 + W[2, 2] * y1)
    r = math.sqrt(ut * ut + utp * utp)
    return mu * ut / r, mu * utp / r, un


@njit(**_OPTS)
def _step(W, u0, mu, x, y, h, out):
    """One DOPRI5 step of length h from (x, y): out[0:3] the new state, out[3:6] the
    error estimate."""
    a0, a1, a2 = y[0], y[1], y[2]
    k10, k11, k12 = _rhs(W, u0, mu, x, a0, a1)
    k20, k21, k22 = _rhs(W, u0, mu, x + _C2 * h, a0 + h * _A21 * k10, a1 + h * _A21 * k11)
    k30, k31, k32 = _rhs(W, u0, mu, x + _C3 * h, a0 + h * (_A31 * k10 + _A32 * k20),
                         a1 + h * (_A31 * k11 + _A32 * k21))
    k40, k41, k42 = _rhs(W, u0, mu, x + _C4 * h, a0 + h * (_A41 * k10 + _A42 * k20 + _A43 * k30),
                         a1 + h * (_A41 * k11 + _A42 * k21 + _A43 * k31))
    k50, k51, k52 = _rhs(W, u0, mu, x + _C5 * h,
                         a0 + h * (_A51 * k10 + _A52 * k20 + _A53 * k30 + _A54 * k40),
                         a1 + h * (_A51 * k11 + _A52 * k21 + _A53 * k31 + _A54 * k41))
    k60, k61, k62 = _rhs(W, u0, mu, x + h,
                         a0 + h * (_A61 * k10 + _A62 * k20 + _A63 * k30 + _A64 * k40 + _A65 * k50),
                         a1 + h * (_A61 * k11 + _A62 * k21 + _A63 * k31 + _A64 * k41 + _A65 * k51))
    n0 = a0 + h * (_B1 * k10 + _B3 * k30 + _B4 * k40 + _B5 * k50 + _B6 * k60)
    n1 = a1 + h * (_B1 * k11 + _B3 * k31 + _B4 * k41 + _B5 * k51 + _B6 * k61)
    n2 = a2 + h * (_B1 * k12 + _B3 * k32 + _B4 * k42 + _B5 * k52 + _B6 * k62)
    k70, k71, k72 = _rhs(W, u0, mu, x + h, n0, n1)
    out[0], out[1], out[2] = n0, n1, n2
    out[3] = h * (_E1 * k10 + _E3 * k30 + _E4 * k40 + _E5 * k50 + _E6 * k60 + _E7 * k70)
    out[4] = h * (_E1 * k11 + _E3 * k31 + _E4 * k41 + _E5 * k51 + _E6 * k61 + _E7 * k71)
    out[5] = h * (_E1 * k12 + _E3 * k32 + _E4 * k42 + _E5 * k52 + _E6 * k62 + _E7 * k72)


@njit(**_OPTS)
def _newton(W, u0, mu, e, comp, Wc, x0, y, hs, buf):
    """The event function g at the step length hs, and the Newton update of hs."""
    _step(W, u0, mu, x0, y, hs, buf)
    xx = x0 + hs
    un = u0[0] - (W[0, 0] * xx + W[0, 1] * buf[0] + W[0, 2] * buf[1])
    if comp:
        ut = u0[1] - (W[1, 0] * xx + W[1, 1] * buf[0] + W[1, 2] * buf[1])
        utp = u0[2] - (W[2, 0] * xx + W[2, 1] * buf[0] + W[2, 2] * buf[1])
        r = math.sqrt(ut * ut + utp * utp)
        g = un
        gp = -(W[0, 0] + mu * (W[0, 1] * ut / r + W[0, 2] * utp / r))
    else:
        g = buf[2] - (1 - e * e) * Wc
        gp = un
    return g, hs - g / (gp if gp != 0 else 1.0), gp


@njit(**_OPTS)
def _locate(W, u0, mu, e, comp, Wc, x0, y, h, buf):
    """Step length in (0, h] to the event (u_n = 0 while compressing, else w = (1 − e²)
    W_c): Newton on one DOPRI5 step from (x0, y), safeguarded by bisection, then three
    plain Newton steps (as the vectorised kernel)."""
    lo, hi = 0.0, h
    hs = 0.5 * h
    for _ in range(60):
        g, new, gp = _newton(W, u0, mu, e, comp, Wc, x0, y, hs, buf)
        if g > 0:
            lo = hs
        else:
            hi = hs
        if not (lo <= new <= hi) or gp == 0:
            new = 0.5 * (lo + hi)
        conv = abs(new - hs) <= 1e-10 * abs(hs) + 1e-300
        hs = new
        if conv:
            break
    for _ in range(3):
        hs = _newton(W, u0, mu, e, comp, Wc, x0, y, hs, buf)[1]
    return hs


@njit(**_OPTS)
def _reslide(W, mu):
    """(s*, c): (c I + μ W_TT) s* = −W_Tn, |s*| = 1, c > 0 (Newton from c = 0, as
    :func:`~.stronge.reslide_direction`)."""
    b0, b1 = W[1, 0], W[2, 0]
    c = 0.0
    s0 = s1 = 0.0
    for _ in range(100):
        a, bb, cc, d = c + mu * W[1, 1], mu * W[1, 2], mu * W[2, 1], c + mu * W[2, 2]
        det = a * d - bb * cc
        i00, i01, i10, i11 = d / det, -bb / det, -cc / det, a / det
        s0 = -(i00 * b0 + i01 * b1)
        s1 = -(i10 * b0 + i11 * b1)
        f = s0 * s0 + s1 * s1 - 1
        ds0 = -(i00 * s0 + i01 * s1)
        ds1 = -(i10 * s0 + i11 * s1)
        fp = 2 * (s0 * ds0 + s1 * ds1)
        step = f / fp if fp != 0 else 0.0
        c = c - step
        if abs(step) <= 1e-15 * (abs(c) + 1e-300):
            break
    return s0, s1, c


@njit(**_OPTS)
def _one(W, u0, mu, e, p, buf, y):
    """Stronge's law at one point: writes the compressive impulse into p (3,); returns
    (regime code, normal impulse where the slip stopped or NaN, failed)."""
    vs = math.sqrt(u0[0] * u0[0] + u0[1] * u0[1] + u0[2] * u0[2])
    ps = u0[0] / W[0, 0]
    ws = vs * ps
    x = 0.0
    y[0] = y[1] = y[2] = 0.0
    comp = True
    Wc = 0.0
    done = False
    x_stop = np.nan
    fric = mu > 0
    r0 = math.sqrt(u0[1] * u0[1] + u0[2] * u0[2])
    slides = fric and r0 >= _STOP * vs
    regime = 0
    if slides:
        stopped = False
        h = 0.02 * ps
        it = 0
        while it < _MAX_STEPS:
            it += 1
            ut = u0[1] - (W[1, 0] * x + W[1, 1] * y[0] + W[1, 2] * y[1])
            utp = u0[2] - (W[2, 0] * x + W[2, 1] * y[0] + W[2, 2] * y[1])
            r = math.sqrt(ut * ut + utp * utp)
            st, stp = ut / r, utp / r
            drdx = -(st * (W[1, 0] + mu * (W[1, 1] * st + W[1, 2] * stp))
                     + stp * (W[2, 0] + mu * (W[2, 1] * st + W[2, 2] * stp)))
            lim = 0.5 * r / max(-drdx, 1e-300) if drdx < 0 else np.inf
            ht = min(h, lim)
            _step(W, u0, mu, x, y, ht, buf)
            e0, e1, e2 = buf[3], buf[4], buf[5]
            eu0 = W[1, 1] * e0 + W[1, 2] * e1
            eu1 = W[2, 1] * e0 + W[2, 2] * e1
            en = max(abs(e0) / (_TOL * ps), abs(e1) / (_TOL * ps), abs(e2) / (_TOL * ws),
                     math.sqrt(eu0 * eu0 + eu1 * eu1) / (_TOL_U * vs))
            xn = x + ht
            unn = u0[0] - (W[0, 0] * xn + W[0, 1] * buf[0] + W[0, 2] * buf[1])
            utn = u0[1] - (W[1, 0] * xn + W[1, 1] * buf[0] + W[1, 2] * buf[1])
            utpn = u0[2] - (W[2, 0] * xn + W[2, 1] * buf[0] + W[2, 2] * buf[1])
            rnew = math.sqrt(utn * utn + utpn * utpn)
            crossed = utn * ut + utpn * utp < 0
            ok = en <= 1 and not crossed
            g = unn if comp else buf[2] - (1 - e * e) * Wc
            if ok and g <= 0:
                hs = _locate(W, u0, mu, e, comp, Wc, x, y, ht, buf)
                _step(W, u0, mu, x, y, hs, buf)
                x = x + hs
                y[0], y[1], y[2] = buf[0], buf[1], buf[2]
                if comp:
                    Wc = y[2]
                    comp = False
                    if e == 0:
                        done = True
                else:
                    done = True
            elif ok:
                x = xn
                y[0], y[1], y[2] = buf[0], buf[1], buf[2]
                creep = rnew < _CREEP * vs and 2 * lim > 1e-4 * ps
                stopped = rnew < _STOP * vs or creep
            if crossed:
                fac = 0.25
            else:
                fac = min(max(0.9 * max(en, 1e-10) ** -0.2, 0.2), 5.0)
            h = ht * fac if ok else ht * min(fac, 0.5)
            h = max(h, 1e-14 * ps)
            if done or stopped:
                break
        if not (done or stopped):
            ut = u0[1] - (W[1, 0] * x + W[1, 1] * y[0] + W[1, 2] * y[1])
            utp = u0[2] - (W[2, 0] * x + W[2, 1] * y[0] + W[2, 2] * y[1])
            if math.sqrt(ut * ut + utp * utp) >= _CREEP * vs:
                p[0], p[1], p[2] = x, y[0], y[1]
                return -1, np.nan, True
        if done:
            regime = 1
        else:
            x_stop = x
    d0, d1 = 0.0, 0.0
    if fric and not done:
        ut = u0[1] - (W[1, 0] * x + W[1, 1] * y[0] + W[1, 2] * y[1])
        utp = u0[2] - (W[2, 0] * x + W[2, 1] * y[0] + W[2, 2] * y[1])
        a, b, c, d = W[1, 1], W[1, 2], W[2, 1], W[2, 2]
        det = a * d - b * c
        i00, i01, i10, i11 = d / det, -b / det, -c / det, a / det
        y[0] += i00 * ut + i01 * utp  # dissipative: ΔK = −½ u_Tᵀ W_TT⁻¹ u_T
        y[1] += i10 * ut + i11 * utp
        d0 = -(i00 * W[1, 0] + i01 * W[2, 0])
        d1 = -(i10 * W[1, 0] + i11 * W[2, 0])
        stick = math.sqrt(d0 * d0 + d1 * d1) <= mu * (1 + 1e-12)
        if not stick:
            s0, s1, _ = _reslide(W, mu)
            d0, d1 = mu * s0, mu * s1
        if stick:
            regime = 2 if slides else 4
        else:
            regime = 3 if slides else 5
    if not done:
        una = u0[0] - (W[0, 0] * x + W[0, 1] * y[0] + W[0, 2] * y[1])
        k = W[0, 0] + W[0, 1] * d0 + W[0, 2] * d1
        wa = y[2]
        if comp:
            Wc_new = wa + una * una / (2 * k)
            s = una / k + e * math.sqrt(2 * Wc_new / k)
        else:
            disc = una * una + 2 * k * (wa - (1 - e * e) * Wc)
            if disc < 0:
                disc = 0.0
            s = (una + math.sqrt(disc)) / k
        p[0], p[1], p[2] = x + s, y[0] + s * d0, y[1] + s * d1
    else:
        p[0], p[1], p[2] = x, y[0], y[1]
    return regime, x_stop, False


@njit(**_OPTS)
def stronge_points(W, u0, mu, e):
    """Stronge's law at N points (W N×3×3, u0 N×3, mu and e N): (p N×3, regime codes,
    x_stop, failed flags)."""
    N = W.shape[0]
    p = np.empty((N, 3))
    regime = np.empty(N, np.int64)
    x_stop = np.empty(N)
    failed = np.zeros(N, np.bool_)
    buf = np.empty(6)
    y = np.empty(3)
    for i in range(N):
        rg, xs, bad = _one(W[i], u0[i], mu[i], e[i], p[i], buf, y)
        regime[i], x_stop[i], failed[i] = rg, xs, bad
    return p, regime, x_stop, failed
