"""Stronge's impact law inside a CasADi NLP (issue 26): the SCARA impact at fixed
conditions as a ``casadi.Callback`` ``(q, α, φ) → (Pn, γ, den0, K' − K(1 + rtol))``
with an exact Jacobian — the in-regime derivative of :meth:`ImpactModel.gradient`
(complex-step forward mode through the stick-slip integration, implicit at the events),
so IPOPT can optimise under the consistent law (limited-memory Hessian). The law is
only piecewise smooth: where a regime changes (slip starts to stop before the end, stick
becomes re-slide) the derivative jumps; the regime of the optimum is reported by
:meth:`ImpactModel.evaluate` (``regime``).

Used by :func:`~.configuration.optimise_configuration` when ``cond.impact_law ==
"stronge"``; the graph must be ``casadi.MX`` (a Callback cannot enter an SX graph).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import ModelError
from .validity import ENERGY_RTOL

__all__ = ["StrongeImpactCallback", "IPOPT_OPTIONS"]

IPOPT_OPTIONS = {"ipopt.hessian_approximation": "limited-memory"}
"""Extra IPOPT options with a Callback (no second derivatives)."""

_OUTPUTS = ("Pn", "gamma", "den", "gain")


def _values(cond, q, alpha, phi):
    from .scara import scara_impact_model

    m = scara_impact_model()
    o = m.evaluate_batch(np.asarray(q, float).reshape(1, 4), cond.qd, alpha_rad=alpha, phi_rad=phi, e=cond.e,
                         mu=cond.mu, mu_prime=None, dx_m=cond.dx_m, dy_m=cond.dy_m,
                         params=dict(zip(m.param_names, cond.params.vector(), strict=True)),
                         on_invalid="mask", allow_energy_gain=True, impact_law="stronge")
    return [float(o["Pn"][0]), float(o["gamma"][0]), float(o["den"][0]),
            float(o["K_post"][0] - o["K_pre"][0] * (1 + ENERGY_RTOL))], int(o["status"][0])


def _jacobian(cond, q, alpha, phi):
    """12 blocks: for each output (Pn, γ, den, gain) its derivative by q (1×4), α, φ."""
    from .scara import scara_impact_model

    m = scara_impact_model()
    kw = dict(alpha_rad=alpha, phi_rad=phi, e=cond.e, mu=cond.mu, dx_m=cond.dx_m, dy_m=cond.dy_m,
              params=cond.params.vector(), allow_energy_gain=True, impact_law="stronge")
    q = np.asarray(q, float).reshape(4)
    g = {k: m.gradient(k, q, cond.qd, **kw) for k in ("Pn", "gamma", "den0", "K_post", "K_pre")}
    g["den"] = g["den0"]
    g["gain"] = {k: g["K_post"][k] - (1 + ENERGY_RTOL) * g["K_pre"][k] for k in ("q", "alpha", "phi")}
    blocks = []
    for o in _OUTPUTS:
        blocks += [np.asarray(g[o]["q"]).reshape(1, 4), np.asarray(g[o]["alpha"]).reshape(1, 1),
                   np.asarray(g[o]["phi"]).reshape(1, 1)]
    return blocks


class _Jacobian(ca.Callback):
    def __init__(self, name, cond, opts):
        ca.Callback.__init__(self)
        self.cond = cond
        self.construct(name, opts)

    def get_n_in(self):
        return 3 + len(_OUTPUTS)

    def get_n_out(self):
        return 3 * len(_OUTPUTS)

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(4, 1) if i == 0 else ca.Sparsity.dense(1, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1, 4) if i % 3 == 0 else ca.Sparsity.dense(1, 1)

    def eval(self, arg):
        q = np.array(arg[0]).reshape(-1)
        try:
            return [ca.DM(b) for b in _jacobian(self.cond, q, float(arg[1]), float(arg[2]))]
        except ModelError:  # an invalid point: IPOPT treats NaN as an evaluation error and backs off
            return [ca.DM(np.full((1, 4) if i % 3 == 0 else (1, 1), np.nan)) for i in range(12)]


class StrongeImpactCallback(ca.Callback):
    """``(q (4), α, φ) → (Pn, γ, den0, K' − K(1 + rtol))`` of the SCARA under Stronge's
    law at the conditions ``cond`` (an :class:`~.configuration.ImpactConditions`);
    NaN where the point is not a valid impact. Keep a reference while a solver uses it."""

    def __init__(self, name, cond, opts=None):
        ca.Callback.__init__(self)
        self.cond = cond
        self._jac = None
        self.construct(name, opts or {})

    def get_n_in(self):
        return 3

    def get_n_out(self):
        return len(_OUTPUTS)

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(4, 1) if i == 0 else ca.Sparsity.dense(1, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1, 1)

    def eval(self, arg):
        vals, status = _values(self.cond, np.array(arg[0]).reshape(-1), float(arg[1]), float(arg[2]))
        return [ca.DM(v if status == 0 else np.nan) for v in vals]

    def has_jacobian(self, *args):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _Jacobian(name, self.cond, opts)
        return self._jac
