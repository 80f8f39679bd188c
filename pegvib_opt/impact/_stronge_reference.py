"""Stronge's law for one point by ``scipy.integrate.solve_ivp`` — slow and literal, kept
as the test oracle of the kernels in :mod:`.stronge` (re-exported there)."""

from __future__ import annotations

import numpy as np

__all__ = ["stronge_reference"]


def stronge_reference(W, u0, mu, e, *, rtol: float = 1e-12) -> np.ndarray:
    """The same law for ONE point by ``scipy.integrate.solve_ivp`` (DOP853) with events —
    slow and literal, kept as a test oracle: returns the compressive impulse (3,)."""
    from scipy.integrate import solve_ivp

    W, u0 = np.asarray(W, float), np.asarray(u0, float)
    mu, e = float(mu), float(e)
    vs = float(np.linalg.norm(u0))
    ps = u0[0] / W[0, 0]

    def u(x, y):
        return u0 - W @ np.array([x, y[0], y[1]])

    def f(x, y):
        v = u(x, y)
        r = np.hypot(v[1], v[2])
        return [mu * v[1] / r, mu * v[2] / r, v[0]]

    x, y, comp, Wc = 0.0, np.zeros(3), True, 0.0
    sliding = mu > 0 and np.hypot(u0[1], u0[2]) > 1e-10 * vs
    while sliding:
        def ev_stop(x, y):
            v = u(x, y)
            return np.hypot(v[1], v[2]) - 1e-9 * vs
        ev_stop.terminal = True

        def ev_n(x, y, comp=comp, Wc=Wc):
            return u(x, y)[0] if comp else y[2] - (1 - e * e) * Wc
        ev_n.terminal, ev_n.direction = True, -1
        sol = solve_ivp(f, (x, x + 50 * ps), y, method="DOP853", rtol=rtol, atol=1e-14 * ps,
                        events=[ev_stop, ev_n])
        x, y = float(sol.t[-1]), sol.y[:, -1]
        if sol.t_events[1].size:
            if comp:
                comp, Wc = False, float(y[2])
                if e == 0:
                    return np.array([x, y[0], y[1]])
                continue
            return np.array([x, y[0], y[1]])
        sliding = False
    if mu > 0:
        v = u(x, y)
        y = y.copy()
        y[:2] += np.linalg.solve(W[1:, 1:], v[1:])
        dstick = -np.linalg.solve(W[1:, 1:], W[1:, 0])
        if np.linalg.norm(dstick) <= mu * (1 + 1e-12):
            dT = dstick
        else:
            from scipy.optimize import brentq

            def g(c):
                return np.linalg.norm(np.linalg.solve(c * np.eye(2) + mu * W[1:, 1:], W[1:, 0])) - 1
            c = brentq(g, 0.0, 1e3 * np.abs(W).max() * (1 + mu))
            dT = -mu * np.linalg.solve(c * np.eye(2) + mu * W[1:, 1:], W[1:, 0])
    else:
        dT = np.zeros(2)
    d = np.array([1.0, dT[0], dT[1]])
    pa = np.array([x, y[0], y[1]])
    una = (u0 - W @ pa)[0]
    k = W[0] @ d
    if comp:
        s = una / k + e * np.sqrt(2 * (y[2] + una ** 2 / (2 * k)) / k)
    else:
        s = (una + np.sqrt(max(una ** 2 + 2 * k * (y[2] - (1 - e * e) * Wc), 0.0))) / k
    return pa + s * d
