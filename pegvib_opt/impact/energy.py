"""How much kinetic energy the paper's friction law can add (issue 9, "physics guard").

Eqs 2.12–2.13 fix the friction impulses to ``P_t = μ P_n``, ``P_t' = μ' P_n`` whatever
the sliding does, so friction can do positive work. :func:`energy_gain_survey` measures
it on random SCARA configurations: the share of valid impacts whose post-impact kinetic
energy exceeds the pre-impact one (beyond :data:`~.validity.ENERGY_RTOL`) and the
largest relative gain ``(K' − K)/K``, the latter refined by a bounded local search
(Nelder–Mead from the best few samples), so it is a *lower bound* of the supremum
(every reported configuration is a real, valid impact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..units import DEG
from .nominal import D3_NOMINAL_M
from .scara import PARAMETER_NAMES, ScaraParameters, scara_impact_model
from .validity import ENERGY_RTOL

__all__ = ["EnergyGainSurvey", "energy_gain_survey"]

# sample box: θ2 (both branches), θ4, φ, α, e, and the joint speeds when moving
_W_MAX = (0.5, 0.5, 2.0)  # |θ̇1|, |θ̇2| (rad/s), |θ̇4| (rad/s) when the other joints move


@dataclass(frozen=True)
class EnergyGainSurvey:
    """Result of :func:`energy_gain_survey`. ``share`` of the ``n_valid`` valid impacts
    with an energy gain; ``max_relative_gain`` the largest (K' − K)/K found (a lower
    bound of the supremum), at ``argmax`` (θ2, θ4, φ, α in rad, e, θ̇1, θ̇2, θ̇4);
    ``sampled_max_relative_gain`` before the local search."""

    mu: float
    alpha_deg: tuple[float, float]
    theta2_deg: tuple[float, float]
    joints_moving: bool
    n_samples: int
    n_valid: int
    share: float
    max_relative_gain: float
    sampled_max_relative_gain: float
    argmax: tuple[float, ...]

    def to_dict(self) -> dict:
        names = ("theta2_deg", "theta4_deg", "phi_deg", "alpha_deg", "e", "theta1_dot_rad_s",
                 "theta2_dot_rad_s", "theta4_dot_rad_s")
        vals = [a / DEG if i < 4 else a for i, a in enumerate(self.argmax)]
        return {"mu": self.mu, "alpha_min_deg": self.alpha_deg[0], "alpha_max_deg": self.alpha_deg[1],
                "theta2_min_deg": self.theta2_deg[0], "theta2_max_deg": self.theta2_deg[1],
                "joints_moving": self.joints_moving, "n_samples": self.n_samples, "n_valid": self.n_valid,
                "share_with_gain": self.share, "max_relative_gain": self.max_relative_gain,
                "sampled_max_relative_gain": self.sampled_max_relative_gain,
                **{f"argmax_{k}": v for k, v in zip(names, vals, strict=True)}}


def _relative_gain(X: np.ndarray, mu: float, speed: float, params: dict,
                   impact_law: str = "paper") -> tuple[np.ndarray, np.ndarray]:
    """(K' − K)/K and validity at rows X = (θ2, θ4, φ, α, e, θ̇1, θ̇2, θ̇4)."""
    N = X.shape[0]
    q = np.column_stack([np.zeros(N), X[:, 0], np.full(N, D3_NOMINAL_M), X[:, 1]])
    qd = np.column_stack([X[:, 5], X[:, 6], np.full(N, speed), X[:, 7]])
    o = scara_impact_model().evaluate_batch(q, qd, alpha_rad=X[:, 3], phi_rad=X[:, 2], e=X[:, 4], mu=mu,
                                            mu_prime=mu, params=params, on_invalid="mask",
                                            allow_energy_gain=True, impact_law=impact_law)
    ok = o["status"] == 0
    return np.where(ok, (o["K_post"] - o["K_pre"]) / o["K_pre"], -np.inf), ok


def _box(alpha_deg, theta2_deg, joints_moving):
    w = _W_MAX if joints_moving else (0.0, 0.0, 0.0)
    lo = np.array([theta2_deg[0] * DEG, -math.pi, 0.0, alpha_deg[0] * DEG, 0.0, -w[0], -w[1], -w[2]])
    hi = np.array([theta2_deg[1] * DEG, math.pi, 2 * math.pi, alpha_deg[1] * DEG, 1.0, w[0], w[1], w[2]])
    return lo, hi


def energy_gain_survey(*, mu: float = 0.2, alpha_deg: tuple[float, float] = (5.0, 85.0),
                       theta2_deg: tuple[float, float] = (10.0, 170.0), joints_moving: bool = False, n_samples: int = 20000, seed: int = 0,
                       insertion_speed_m_s: float = 0.05, n_refine: int = 5,
                       params: ScaraParameters | None = None, impact_law: str = "paper") -> EnergyGainSurvey:
    """Survey the energy gain of the paper's friction law on ``n_samples`` random SCARA
    configurations: |θ2| uniform in ``theta2_deg`` (both branches; (90, 90) for the
    nominal arm), θ4, φ uniform, α uniform in
    ``alpha_deg``, e ∈ [0, 1], the peg moving down at ``insertion_speed_m_s``; with
    ``joints_moving`` also θ̇1, θ̇2 ∈ [−0.5, 0.5] rad/s and θ̇4 ∈ [−2, 2] rad/s. Contact
    on the joint-4 axis, μ = μ' = ``mu``. The largest gain is refined from the best
    ``n_refine`` samples by Nelder–Mead inside the box (at most 400 evaluations each).
    ``impact_law="stronge"`` surveys Stronge's energetic law instead (never a gain: the
    "largest gain" is then the least loss, ≤ 0)."""
    from scipy.optimize import minimize

    mu = _v.nonnegative("mu", mu)
    n_samples = _v.positive_int("n_samples", n_samples)
    lo_a, hi_a = (_v.in_range("alpha_deg", a, 0.0, 90.0, lo_open=True, hi_open=True) for a in alpha_deg)
    if not lo_a < hi_a:
        raise ParameterError(f"alpha_deg must be (lo, hi) with lo < hi (got {alpha_deg})")
    prm = params or ScaraParameters()
    pmap = dict(zip(PARAMETER_NAMES, prm.vector(), strict=True))
    speed = _v.positive("insertion_speed_m_s", insertion_speed_m_s)
    t2lo, t2hi = (_v.in_range("theta2_deg", a, 0.0, 180.0, lo_open=True, hi_open=True) for a in theta2_deg)
    if not t2lo <= t2hi:
        raise ParameterError(f"theta2_deg must be (lo, hi) with lo <= hi (got {theta2_deg})")
    lo, hi = _box((lo_a, hi_a), (t2lo, t2hi), joints_moving)
    rng = np.random.default_rng(seed)
    X = rng.uniform(lo, hi, size=(n_samples, lo.size))
    X[:, 0] *= rng.choice([-1.0, 1.0], n_samples)
    rel, ok = _relative_gain(X, mu, speed, pmap, impact_law)
    share = float(np.mean(rel[ok] > ENERGY_RTOL)) if ok.any() else math.nan
    k0 = int(np.argmax(rel))
    best_x, best = X[k0].copy(), float(rel[k0])
    sampled = best
    free = hi > lo
    for k in np.argsort(rel)[-_v.positive_int("n_refine", n_refine):]:
        sign = 1.0 if X[k, 0] > 0 else -1.0

        def f(z, sign=sign, k=k):
            x = X[k].copy()
            x[free] = np.clip(z, lo[free], hi[free])
            x[0] = sign * abs(x[0])
            r, _ = _relative_gain(x.reshape(1, -1), mu, speed, pmap, impact_law)
            return -float(r[0]) if np.isfinite(r[0]) else 1e3

        z0 = X[k].copy()
        z0[0] = abs(z0[0])
        res = minimize(f, z0[free], method="Nelder-Mead", options={"maxfev": 400, "xatol": 1e-6, "fatol": 1e-9})
        if -res.fun > best:
            x = X[k].copy()
            x[free] = np.clip(res.x, lo[free], hi[free])
            x[0] = sign * abs(x[0])
            best, best_x = float(-res.fun), x
    return EnergyGainSurvey(mu, (lo_a, hi_a), (t2lo, t2hi), bool(joints_moving), n_samples, int(ok.sum()), share, best,
                            sampled, tuple(float(v) for v in best_x))
