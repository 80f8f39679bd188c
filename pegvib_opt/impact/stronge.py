"""A frictional point impact that never creates energy: Stronge's energetic law (issue 26).

The paper's friction law (Eqs 2.12-2.13) fixes the friction impulse to ``μ P_n`` along a
fixed direction whatever the sliding does, so friction can do positive work. Here the
impact is integrated *in the normal impulse* instead (Routh's method, Stronge,
*Impact Mechanics*, 2000, ch. 4-5), for one point contact on any serial manipulator.

Convention
----------
Contact frame ``n, t, t'`` as :mod:`.model` (``n`` from the peg into the chamfer), with
``W = Hᵀ M⁻¹ H`` (3×3, symmetric positive definite, 1/kg) the contact-space inverse
inertia, ``H`` the generalized impulses of unit impulses along ``n, t, t'`` (Eq 2.5),
``u`` the contact velocity along ``n, t, t'`` (``u_n > 0`` approaching) and ``p`` the
*compressive* impulse (the impulse on the peg is ``−p``, so ``Pn = p_n`` as reported by
:class:`~.model.ImpactResult`). Then exactly (the impact is instantaneous, ``W`` constant)::

    u(p) = u0 − W p,    ΔK = −u0·p + ½ pᵀ W p = −∫ u·dp.

The law
-------
With the normal impulse ``x = p_n`` as independent variable and ``s = u_T/|u_T|`` the
slip direction (``u_T = (u_t, u_t')``):

* **sliding**: ``dp_T/dx = μ s`` (Coulomb friction opposite to the *current* slip); in
  3-D the slip direction evolves (``du_T/dx = −(W_Tn + μ W_TT s)``), integrated by an
  embedded Runge-Kutta 5(4) (Dormand-Prince) with per-point steps, vectorised over points;
* **slip stops** (``|u_T| → 0``, the step is limited so that ``|u_T|`` at most halves per
  step, then the last 1e-9 of the slip speed — at most 1e-6 where the slip creeps to
  zero at the stick/re-slide border — is removed by the tangential impulse
  ``W_TT⁻¹ u_T``, which only dissipates): the contact **sticks** if the impulse ratio
  that keeps ``u_T = 0``, ``d = −W_TT⁻¹ W_Tn``, lies in the friction cone (``|d| ≤ μ``),
  and then stays stuck (``W`` is constant); otherwise it **re-slides** in the one
  direction ``s*`` in which slip can grow from rest, ``(c I + μ W_TT) s* = −W_Tn`` with
  ``c > 0`` (Stronge's "slip in a constant direction"; opposite to the first slip in
  2-D: *slip reversal*), and keeps it. Both remaining phases are linear in ``x`` and
  solved in closed form.
* **restitution (energetic, Stronge)**: the work of the normal impulse during
  restitution is ``−e²`` times its work during compression: with ``w(x) = ∫ u_n dx``
  (the energy the normal impulse absorbs) and ``W_c = w`` where ``u_n`` falls through 0,
  the impact ends where ``w = (1 − e²) W_c`` while ``u_n < 0``. Events (``u_n = 0``,
  the end of the impact) are located by safeguarded Newton on the step length.

Energy never rises: ``ΔK = −w_end − μ ∫ |u_T| dx = −(1 − e²) W_c − (friction work) ≤ 0``.
With ``μ = 0`` (or no slip and sticking) the law is Newton's/Poisson's: ``p = (1 + e)
W⁻¹ u0`` restricted to the normal, identical to the paper's model.

Derivatives
-----------
:func:`stronge_impulse` with ``derivatives=True`` also returns ``∂p/∂θ`` for ``θ = (u0
(3), W (6 symmetric entries), μ, e)``: forward-mode differentiation of the algorithm
carried in the imaginary part (the complex step, exact to rounding: no differencing),
with every branch decided on the real part, so the regime sequence (:data:`REGIMES`) is
frozen and the event locations are differentiated implicitly (the Newton iteration
converges in the imaginary part too). The result is the derivative inside the regime
reported beside it; across a regime change the law is continuous but only piecewise
smooth.
"""

from __future__ import annotations

import numpy as np

from ..errors import ModelError, ParameterError
from ._stronge_reference import stronge_reference  # noqa: F401  (re-exported: the slow oracle)

__all__ = ["REGIMES", "THETA_NAMES", "stronge_impulse", "stronge_reference", "reslide_direction"]

REGIMES = {
    0: "frictionless",            # μ = 0: Newton = Poisson = Stronge
    1: "slide",                   # slides throughout, slip stops never
    2: "slide-stick",             # slip stops, then sticks
    3: "slide-reslide",           # slip stops, re-slides in a new constant direction
    4: "stick",                   # no initial slip, sticks
    5: "reslide-from-rest",       # no initial slip, slides in the constant direction s*
}
"""Regime codes of :func:`stronge_impulse` (``regime``)."""

THETA_NAMES = ("u0_n", "u0_t", "u0_tp", "W_nn", "W_tt", "W_tptp", "W_nt", "W_ntp", "W_ttp", "mu", "e")
"""The inputs ``θ`` of the derivative ``dp_dtheta`` (the symmetric entries of W once)."""

_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))

# Dormand-Prince 5(4)
_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1])
_A = [[], [1 / 5], [3 / 40, 9 / 40], [44 / 45, -56 / 15, 32 / 9],
      [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
      [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
      [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]]
_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
_E = _B - np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])

_TOL = 1e-11         # local error per step, relative to the impulse / work scales
_TOL_U = 1e-12       # local error of the slip velocity per step, relative to |u0|
_STOP = 1e-9         # slip stops when |u_T| < _STOP |u0| (>> _TOL_U: the slip speed is resolved)
_CREEP = 1e-6        # ... or when it creeps below _CREEP |u0| with negligible steps (see _slide)
_MAX_STEPS = 20000


def _inv2(A):
    """Inverse of a stack of 2×2 matrices (analytic: works for the complex step)."""
    a, b, c, d = A[:, 0, 0], A[:, 0, 1], A[:, 1, 0], A[:, 1, 1]
    det = a * d - b * c
    out = np.empty_like(A)
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = d / det, -b / det, -c / det, a / det
    return out


def _mv(A, v):
    return np.einsum("nij,nj->ni", A, v)


def reslide_direction(W, mu):
    """The direction ``s*`` (N×2) in which slip grows from rest, ``(c I + μ W_TT) s* =
    −W_Tn`` with ``|s*| = 1`` and ``c > 0`` (unique: ``|(cI + μW_TT)⁻¹ W_Tn|`` falls
    from above 1 to 0), and ``c`` (du_T/dx along s*). Newton from c = 0 converges
    monotonically (the function is convex and decreasing). Meaningful where sticking
    is impossible (|W_TT⁻¹ W_Tn| > μ)."""
    WTT, b = W[:, 1:, 1:], W[:, 1:, 0]
    N = W.shape[0]
    c = np.zeros(N, dtype=W.dtype)
    eye = np.eye(2)[None]
    for _ in range(100):
        Ainv = _inv2(c[:, None, None] * eye + mu[:, None, None] * WTT)
        s = -_mv(Ainv, b)
        f = (s * s).sum(1) - 1
        ds = -_mv(Ainv, s)
        fp = 2 * (s * ds).sum(1)
        step = np.where(np.abs(fp.real) > 0, f / np.where(fp == 0, 1, fp), 0)
        c = c - step
        if np.all(np.abs(step.real) <= 1e-15 * (np.abs(c.real) + 1e-300)):
            break
    return s, c


class _Kernel:
    """One vectorised run of the law (real or complex dtype; branches on real parts)."""

    def __init__(self, W, u0, mu, e):
        self.W, self.u0, self.mu, self.e = W, u0, mu, e
        self._idx = slice(None)
        self.vscale = np.sqrt((u0.real ** 2).sum(1))
        self.pscale = u0[:, 0].real / W[:, 0, 0].real
        self.wscale = self.vscale * self.pscale

    def _set(self, idx):
        """Work on the points ``idx`` (the active subset of a sliding phase)."""
        self._idx = idx

    def u(self, x, y):
        p = np.concatenate([x[:, None], y[:, :2]], axis=1)
        return self.u0[self._idx] - _mv(self.W[self._idx], p)

    def rhs(self, x, y):
        u = self.u(x, y)
        r = np.sqrt(u[:, 1] ** 2 + u[:, 2] ** 2)
        m = self.mu[self._idx]
        return np.stack([m * u[:, 1] / r, m * u[:, 2] / r, u[:, 0]], axis=1)

    def step(self, x, y, h, k1=None):
        """One DOPRI5 step; returns (y_new, error estimate vector, k1 at the start)."""
        ks = [self.rhs(x, y) if k1 is None else k1]
        for i in range(1, 7):
            yi = y + h[:, None] * sum(a * k for a, k in zip(_A[i], ks, strict=False))
            ks.append(self.rhs(x + _C[i] * h, yi))
        ynew = y + h[:, None] * sum(b * k for b, k in zip(_B, ks, strict=False) if b != 0)
        err = h[:, None] * sum(c * k for c, k in zip(_E, ks, strict=False) if c != 0)
        return ynew, err, ks[0]


def _start_state(n: int, dt):
    """The state of ``n`` points at the start of the impact: x = p_n = 0, y = (p_t, p_tp,
    w) = 0, compressing, W_c = 0, not done."""
    return (np.zeros(n, dtype=dt), np.zeros((n, 3), dtype=dt), np.ones(n, bool),
            np.zeros(n, dtype=dt), np.zeros(n, bool))


def _slide(K: _Kernel, idx):
    """Integrate the sliding phase for the points ``idx`` (all slide at x = 0). Returns
    x, y = (p_t, p_tp, w), compressing flag, W_c, done (impact ended while sliding)."""
    K._set(idx)
    dt = K.W.dtype
    n = idx.size
    x, y, comp, Wc, done = _start_state(n, dt)
    stopped = np.zeros(n, bool)
    h = 0.02 * K.pscale[idx]
    scale = np.stack([K.pscale[idx], K.pscale[idx], K.wscale[idx]], axis=1)
    e = K.e[idx]
    W = K.W[idx]
    mu = K.mu[idx]
    for _ in range(_MAX_STEPS):
        act = ~(done | stopped)
        if not act.any():
            break
        a = np.nonzero(act)[0]
        K._set(idx[a])
        xa, ya, ha = x[a], y[a], h[a]
        u = K.u(xa, ya)
        r = np.sqrt(u[:, 1] ** 2 + u[:, 2] ** 2)
        s = u[:, 1:] / r[:, None]
        drdx = -(s * (W[a, 1:, 0] + mu[a, None] * _mv(W[a, 1:, 1:], s))).sum(1)
        lim = np.where(drdx.real < 0, 0.5 * r.real / np.maximum(-drdx.real, 1e-300), np.inf)
        ht = np.minimum(ha, lim)
        ynew, err, _ = K.step(xa, ya, ht.astype(dt))
        eu = _mv(W[a, 1:, 1:].real, err[:, :2].real)  # error of the slip velocity
        en = np.maximum(np.max(np.abs(err.real) / (_TOL * scale[a]), axis=1),
                        np.sqrt((eu ** 2).sum(1)) / (_TOL_U * K.vscale[idx[a]]))
        unew = K.u(xa + ht, ynew)
        rnew = np.sqrt(unew[:, 1] ** 2 + unew[:, 2] ** 2)
        crossed = ((unew[:, 1:] * u[:, 1:]).real.sum(1) < 0)  # jumped over u_T = 0
        ok = (en <= 1) & ~crossed
        # events inside accepted steps: end of compression, end of the impact
        gnew = np.where(comp[a], unew[:, 0].real, (ynew[:, 2] - (1 - e[a] ** 2) * Wc[a]).real)
        ev = ok & (gnew <= 0)
        if ev.any():
            j = np.nonzero(ev)[0]
            hs = _locate(K, idx[a[j]], xa[j], ya[j], ht[j].astype(dt), comp[a[j]], Wc[a[j]], e[a[j]])
            K._set(idx[a[j]])
            yj, _, _ = K.step(xa[j], ya[j], hs)
            K._set(idx[a])
            gj = a[j]
            x[gj] = xa[j] + hs
            y[gj] = yj
            was_comp = comp[gj]
            Wc[gj] = np.where(was_comp, yj[:, 2], Wc[gj])
            ends = ~was_comp | (e[gj].real == 0)
            done[gj[ends]] = True
            comp[gj[was_comp]] = False
        nev = ok & ~ev
        if nev.any():
            j = np.nonzero(nev)[0]
            x[a[j]] = xa[j] + ht[j]
            y[a[j]] = ynew[j]
            vs, ps = K.vscale[idx[a[j]]], K.pscale[idx[a[j]]]
            # stopped: the slip speed is below _STOP |u0|, or below _CREEP |u0| while it
            # creeps to zero exponentially (the slip direction at the stick/re-slide border,
            # dr/dx ∝ r: the distance to the stop r/|dr/dx| no longer shrinks, > 1e-4 of the
            # impulse scale); what is left is removed by the dissipative tangential impulse
            # W_TT⁻¹ u_T
            creep = (rnew[j].real < _CREEP * vs) & (2 * lim[j] > 1e-4 * ps)
            stopped[a[j]] = (rnew[j].real < _STOP * vs) | creep
        fac = np.where(crossed, 0.25, np.clip(0.9 * np.maximum(en, 1e-10) ** -0.2, 0.2, 5.0))
        # the next step grows from the step just taken; never below 1e-14 of the impulse scale
        h[a] = np.maximum(np.where(ok, ht * fac, ht * np.minimum(fac, 0.5)), 1e-14 * K.pscale[idx[a]])
    else:
        left = ~(done | stopped)
        K._set(idx)
        u = K.u(x, y)
        r = np.sqrt(u[:, 1] ** 2 + u[:, 2] ** 2).real
        if np.any(left & (r >= _CREEP * K.vscale[idx])):
            raise ModelError("Stronge impact law: the sliding phase did not finish in "
                             f"{_MAX_STEPS} steps (contact-space inverse inertia ill-conditioned?)")
        stopped |= left
    return x, y, comp, Wc, done


def _locate(K: _Kernel, gidx, x0, y0, h, comp, Wc, e):
    """Step length ``h* ∈ (0, h]`` at which the event (u_n = 0 while compressing, else
    w = (1 − e²) W_c) happens: Newton on one DOPRI5 step from the step start
    (derivative: du_n/dx, resp. u_n), safeguarded by bisection on the real part, then
    three plain Newton steps (they settle the imaginary part: the implicit derivative)."""
    K._set(gidx)
    W, mu = K.W[gidx], K.mu[gidx]

    def newton(hs):
        yy, _, _ = K.step(x0, y0, hs)
        u = K.u(x0 + hs, yy)
        r = np.sqrt(u[:, 1] ** 2 + u[:, 2] ** 2)
        s = u[:, 1:] / r[:, None]
        g = np.where(comp, u[:, 0], yy[:, 2] - (1 - e ** 2) * Wc)
        gp = np.where(comp, -(W[:, 0, 0] + mu * (W[:, 0, 1:] * s).sum(1)), u[:, 0])
        return g, hs - g / np.where(gp == 0, 1, gp), gp

    lo, hi = np.zeros(h.size), h.real.copy()
    hs = h * 0.5
    for _ in range(60):
        g, new, gp = newton(hs)
        pos = g.real > 0
        lo, hi = np.where(pos, hs.real, lo), np.where(pos, hi, hs.real)
        bad = ~((new.real >= lo) & (new.real <= hi)) | (gp.real == 0)
        new = np.where(bad, 0.5 * (lo + hi) + 0 * hs, new)
        conv = np.abs((new - hs).real) <= 1e-10 * np.abs(hs.real) + 1e-300
        hs = new
        if conv.all():
            break
    for _ in range(3):
        hs = newton(hs)[1]
    return hs


def _linear_finish(K: _Kernel, x, y, comp, Wc, dT):
    """End of the impact along the constant impulse direction (1, dT) from the state
    (x, y = p_t, p_tp, w) in closed form: u_n = u_na − k s, w = w_a + u_na s − k s²/2."""
    p = np.concatenate([x[:, None], y[:, :2]], axis=1)
    ua = K.u0 - _mv(K.W, p)
    d = np.concatenate([np.ones_like(x)[:, None], dT], axis=1)
    k = (K.W[:, 0, :] * d).sum(1)
    wa = y[:, 2]
    # still compressing: to u_n = 0 (s_c = u_na/k), then σ = e sqrt(2 W_c/k) of restitution
    # (written so that no rounding is amplified by a square root near zero)
    Wc_new = wa + ua[:, 0] ** 2 / (2 * k)
    s_comp = ua[:, 0] / k + K.e * np.sqrt(2 * Wc_new / k)
    # already restituting: w_a + u_na s − k s²/2 = (1 − e²) W_c, the root s >= 0 (u_na < 0)
    disc = ua[:, 0] ** 2 + 2 * k * (wa - (1 - K.e ** 2) * Wc)
    disc = np.where(disc.real < 0, 0 * disc, disc)
    s_rest = (ua[:, 0] + np.sqrt(disc)) / k
    s = np.where(comp, s_comp, s_rest)
    return p + s[:, None] * d


def _run(W, u0, mu, e):
    """The law on N points (real or complex arrays); returns p (N×3), regime codes and
    the normal impulse at which the slip stopped (NaN if it did not)."""
    N = W.shape[0]
    K = _Kernel(W, u0, mu, e)
    dt = W.dtype
    x, y, comp, Wc, done = _start_state(N, dt)
    regime = np.zeros(N, int)
    x_stop = np.full(N, np.nan)
    r0 = np.sqrt((u0[:, 1:].real ** 2).sum(1))
    fric = mu.real > 0
    slides = fric & (r0 >= _STOP * K.vscale)
    if slides.any():
        idx = np.nonzero(slides)[0]
        xs, ys, cs, wcs, ds = _slide(K, idx)
        x[idx], y[idx], comp[idx], Wc[idx], done[idx] = xs, ys, cs, wcs, ds
        regime[idx] = np.where(ds, 1, 0)
        x_stop[idx[~ds]] = xs[~ds].real
    # where the slip stopped (or never started): remove the residual slip, then stick or re-slide
    rest = fric & ~done
    dT = np.zeros((N, 2), dtype=dt)
    if rest.any():
        i = np.nonzero(rest)[0]
        Wi = W[i]
        p = np.concatenate([x[i, None], y[i, :2]], axis=1)
        uT = (u0[i] - _mv(Wi, p))[:, 1:]
        WTTi = _inv2(Wi[:, 1:, 1:])
        y[i, :2] = y[i, :2] + _mv(WTTi, uT)  # dissipative: ΔK = −½ u_Tᵀ W_TT⁻¹ u_T
        dstick = -_mv(WTTi, Wi[:, 1:, 0])
        stick = np.sqrt((dstick.real ** 2).sum(1)) <= mu[i].real * (1 + 1e-12)
        dTi = dstick.copy()
        if (~stick).any():
            s_star, _ = reslide_direction(Wi[~stick], mu[i][~stick])
            dTi[~stick] = mu[i][~stick, None] * s_star
        dT[i] = dTi
        initially = ~slides[i]
        regime[i] = np.where(stick, np.where(initially, 4, 2), np.where(initially, 5, 3))
    todo = ~done
    if todo.any():
        i = np.nonzero(todo)[0]
        Ki = _Kernel(W[i], u0[i], mu[i], e[i])
        x_i, y_i = x[i], y[i]
        pf = _linear_finish(Ki, x_i, y_i, comp[i], Wc[i], dT[i])
    p_out = np.concatenate([x[:, None], y[:, :2]], axis=1)
    if todo.any():
        p_out[i] = pf
    return p_out, regime, x_stop


def _check(W, u0, mu, e):
    W = np.asarray(W, float)
    u0 = np.asarray(u0, float)
    if W.ndim == 2:
        W = W[None]
    if u0.ndim == 1:
        u0 = u0[None]
    N = max(W.shape[0], u0.shape[0])
    if W.shape[1:] != (3, 3) or u0.shape[1:] != (3,) or W.shape[0] not in (1, N) or u0.shape[0] not in (1, N):
        raise ParameterError(f"W must be N×3×3 and u0 N×3 (got {W.shape}, {u0.shape})")
    W = np.broadcast_to(W, (N, 3, 3))
    u0 = np.broadcast_to(u0, (N, 3))
    mu = np.broadcast_to(np.asarray(mu, float), (N,)).copy()
    e = np.broadcast_to(np.asarray(e, float), (N,)).copy()
    for name, a in (("W", W), ("u0", u0), ("mu", mu), ("e", e)):
        if not np.isfinite(a).all():
            raise ParameterError(f"{name} must be finite")
    if np.any(mu < 0):
        raise ParameterError(f"mu (friction coefficient) must be >= 0 (got {mu[mu < 0][0]:g})")
    if np.any((e < 0) | (e > 1)):
        raise ParameterError(f"e (coefficient of restitution) must be in [0, 1] (got {e[(e < 0) | (e > 1)][0]:g})")
    if not np.all(u0[:, 0] > 0):
        raise ParameterError("u0[:, 0] (normal approach speed) must be > 0 for an impact")
    if not np.all(W[:, 0, 0] > 0) or not np.allclose(W, np.swapaxes(W, 1, 2), rtol=1e-10, atol=0):
        raise ParameterError("W must be symmetric with W_nn > 0")
    return 0.5 * (W + np.swapaxes(W, 1, 2)), np.ascontiguousarray(u0), mu, e


def _run_compiled(W, u0, mu, e):
    """:func:`_run` by the compiled per-point kernel (:mod:`._stronge_kernel`)."""
    from ._stronge_kernel import stronge_points

    p, regime, x_stop, failed = stronge_points(np.ascontiguousarray(W, float), np.ascontiguousarray(u0, float),
                                               np.ascontiguousarray(mu, float), np.ascontiguousarray(e, float))
    if failed.any():
        raise ModelError("Stronge impact law: the sliding phase did not finish in "
                         f"{_MAX_STEPS} steps (contact-space inverse inertia ill-conditioned?)")
    return p, regime, x_stop


KERNELS = ("compiled", "vectorised")
"""The two implementations of the real law in :func:`stronge_impulse` (``kernel``)."""


def stronge_impulse(W, u0, mu, e, *, derivatives: bool = False,
                    kernel: str = "compiled") -> dict[str, np.ndarray]:
    """Stronge's energetic frictional impact for N contacts (see the module notes).

    ``W``: N×3×3 contact-space inverse inertia (1/kg) in ``n, t, t'``; ``u0``: N×3
    pre-impact contact velocity (m/s, ``u0_n > 0``); ``mu`` >= 0 and ``e`` in [0, 1]
    (scalars or N-arrays). Returns ``p`` (N×3 compressive impulse, N s), ``u_post``
    (N×3, = u0 − W p), ``regime`` (codes of :data:`REGIMES`), ``x_stop`` (normal
    impulse at which the slip stopped, NaN if it did not), ``energy_change_J`` (ΔK =
    −u0·p + ½pᵀWp ≤ 0) and, with ``derivatives``, ``dp_dtheta`` (N×3×11 over
    :data:`THETA_NAMES`). ``kernel``: ``"compiled"`` (default; numba, one point at a
    time, :mod:`._stronge_kernel`) or ``"vectorised"`` (numpy over the batch; the one
    that carries the complex step of the derivatives) — the same algorithm, equal to
    ~1e-10 of the impulse scale."""
    if kernel not in KERNELS:
        raise ParameterError(f"kernel must be one of {KERNELS} (got {kernel!r})")
    W, u0, mu, e = _check(W, u0, mu, e)
    run = _run_compiled if kernel == "compiled" else _run
    p, regime, x_stop = run(W.copy(), u0.copy(), mu.copy(), e.copy())
    out = {"p": p, "regime": regime, "x_stop": x_stop, "u_post": u0 - _mv(W, p),
           "energy_change_J": -(u0 * p).sum(1) + 0.5 * (p * _mv(W, p)).sum(1)}
    if derivatives:
        out["dp_dtheta"] = _complex_step(W, u0, mu, e, p)
    return out


_H_CS = 1e-30


def _complex_step(W, u0, mu, e, p_real):
    """∂p/∂θ by forward-mode differentiation in the imaginary part, all 11 directions in
    one complex batch."""
    N = W.shape[0]
    K = len(THETA_NAMES)
    Wc = np.repeat(W[None], K, 0).astype(complex)
    uc = np.repeat(u0[None], K, 0).astype(complex)
    mc = np.repeat(mu[None], K, 0).astype(complex)
    ec = np.repeat(e[None], K, 0).astype(complex)
    h = 1j * _H_CS
    for k in range(3):
        uc[k, :, k] += h
    for j, (a, b) in enumerate(_SYM):
        Wc[3 + j, :, a, b] += h
        if a != b:
            Wc[3 + j, :, b, a] += h
    mc[9] += h
    ec[10] += h
    pc, _, _ = _run(Wc.reshape(K * N, 3, 3), uc.reshape(K * N, 3), mc.reshape(-1), ec.reshape(-1))
    d = (pc.imag / _H_CS).reshape(K, N, 3)
    return np.transpose(d, (1, 2, 0))
