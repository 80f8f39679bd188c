"""The impact's worst case with the hole moving (issue 23): the exact affine response
of the SCARA impact to the hole's velocity, Pn and γ over every (φ, velocity) pair and
their worst case; re-exported by :mod:`.problem`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..impact.scara import scara_impact_model
from ..impact.validity import ENERGY_RTOL
from ..units import DEG
from .definition import CoDesignProblem

__all__ = ["STRONGE_LAW", "ImpactResponse", "ImpactWorstCase", "impact_over_velocities",
           "worst_case_impact"]


@dataclass(frozen=True)
class ImpactWorstCase:
    """Worst case over the φ samples and the hole velocities (N s, rad) and the values at
    the nominal φ (worst over the velocities); ``n_invalid`` φ samples where the impact
    model is not valid at some hole velocity (their values excluded; a design with any
    is infeasible); ``n_energy_gain`` of the φ samples whose impact adds kinetic energy
    at some velocity (invalid, hence also in ``n_invalid``, unless the problem's
    ``cond.allow_energy_gain``); ``allow_energy_gain`` records which friction law was
    used; ``hole_velocity_at_worst_Pn_m_s`` the (x, y) hole velocity of the worst Pn;
    ``worst_Pn_at_rest_Ns``, ``worst_gamma_at_rest_rad`` the same worst case with the
    hole at rest (as before issue 23), for comparison."""

    worst_Pn_Ns: float
    worst_gamma_rad: float
    phi_at_worst_Pn_rad: float
    phi_at_worst_gamma_rad: float
    Pn_nominal_Ns: float
    gamma_nominal_rad: float
    n_invalid: int
    n_energy_gain: int = 0
    allow_energy_gain: bool = False
    hole_velocity_at_worst_Pn_m_s: tuple[float, float] = (0.0, 0.0)
    worst_Pn_at_rest_Ns: float = math.nan
    worst_gamma_at_rest_rad: float = math.nan
    impact_law: str = "paper"


STRONGE_LAW = "Stronge's energetic law with Coulomb stick-slip (never adds kinetic energy)"
"""The ``friction_law`` column under ``impact_law = "stronge"``."""


_RESPONSE_OUTPUTS = ("Pn", "vn_pre", "vt_pre", "vtp_pre", "vt_post")
_PROBE_SPEED_M_S = 1e-3


@dataclass(frozen=True)
class ImpactResponse:
    """The impact at one configuration for every φ sample (the problem's ``n_phi`` and
    the nominal φ last) as an exact affine function of the hole's horizontal velocity
    v = (vx, vy) (m/s): with the hole moving the model sees the relative contact
    velocity, a linear function of v (:meth:`~pegvib_opt.impact.model.ImpactModel.relative_qd`),
    and Pn, the pre-impact n-t-t' velocities and v_t' are linear in it, so
    ``X(v) = base[X] + slope[X] @ v`` exactly (probed at v = 0 and two velocities of
    1 mm/s through ``evaluate_batch(hole_velocity_m_s=...)``). The kinetic-energy change
    is ΔK = −Pn (v_n + μ v_t + μ' v_t') + ½ S Pn² with S = WᵀM⁻¹W per φ (from the probe
    at rest); ``static_ok`` the φ samples valid at rest apart from the velocity-dependent
    tests (approach, energy)."""

    base: dict
    slope: dict
    S: np.ndarray
    K_rest_J: np.ndarray
    static_ok: np.ndarray


@lru_cache(maxsize=4096)
def _impact_response(problem: CoDesignProblem, alpha_rad: float, q: tuple) -> ImpactResponse:
    m = scara_impact_model()
    c = problem.cond
    phis = np.append(problem.phis, problem.phi_nominal_rad)
    n = phis.size
    s = _PROBE_SPEED_M_S
    vh = np.zeros((3 * n, 3))
    vh[n:2 * n, 0] = s
    vh[2 * n:, 1] = s
    out = m.evaluate_batch(np.asarray(q, float), c.qd, alpha_rad=alpha_rad,
                           phi_rad=np.tile(phis, 3), e=c.e, mu=c.mu, mu_prime=c.mup,
                           dx_m=c.dx_m, dy_m=c.dy_m,
                           params=dict(zip(m.param_names, c.params.vector(), strict=True)),
                           on_invalid="mask", allow_energy_gain=True, hole_velocity_m_s=vh)
    st = out["status"].reshape(3, n)
    # statuses that do not depend on v: 1 singular kinematics, 3 system, 4 numbers
    static_ok = ~np.isin(st[0], (1, 3, 4))
    base, slope = {}, {}
    for k in _RESPONSE_OUTPUTS:
        x = out[k].reshape(3, n)
        base[k] = x[0]
        slope[k] = np.column_stack([(x[1] - x[0]) / s, (x[2] - x[0]) / s])
    mup = c.mu if c.mup is None else c.mup
    w0 = base["vn_pre"] + c.mu * base["vt_pre"] + mup * base["vtp_pre"]
    dK0 = (out["K_post"] - out["K_pre"]).reshape(3, n)[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        S = 2.0 * (dK0 + base["Pn"] * w0) / base["Pn"] ** 2
    static_ok &= np.all([np.isfinite(base[k]) & np.isfinite(slope[k]).all(axis=1)
                         for k in _RESPONSE_OUTPUTS], axis=0) & np.isfinite(S)
    return ImpactResponse(base, slope, S, out["K_pre"].reshape(3, n)[0], static_ok)


def impact_over_velocities(problem: CoDesignProblem, alpha_rad: float, q,
                           velocities_m_s) -> dict:
    """Pn, γ (rad), validity and energy gain at every (φ sample, hole velocity) pair:
    arrays (n_phi + 1) × H (the nominal φ last) from :class:`ImpactResponse`; ``valid``
    applies the model's own tests (static ones at rest, approach v_n > 0 and — unless
    ``cond.allow_energy_gain`` — no kinetic-energy gain beyond ``ENERGY_RTOL`` of the
    kinetic energy at rest)."""
    qa = tuple(float(x) for x in _v.finite_array("q", q).reshape(-1))
    if len(qa) != 4:
        raise ParameterError(f"q must have 4 entries (got {len(qa)})")
    r = _impact_response(problem, float(alpha_rad), qa)
    V = np.asarray(velocities_m_s, float).reshape(-1, 2)
    # ∂v_t/∂v_h = −t: its horizontal part points from the hole's axis to the contact
    side = np.arctan2(r.slope["vt_pre"][:, 1], r.slope["vt_pre"][:, 0])
    if problem.cond.impact_law != "paper":
        return _impact_direct(problem, float(alpha_rad), qa, V, side)
    X = {k: r.base[k][:, None] + r.slope[k] @ V.T for k in _RESPONSE_OUTPUTS}
    c = problem.cond
    mup = c.mu if c.mup is None else c.mup
    w = X["vn_pre"] + c.mu * X["vt_pre"] + mup * X["vtp_pre"]
    with np.errstate(invalid="ignore"):
        dK = -X["Pn"] * w + 0.5 * r.S[:, None] * X["Pn"] ** 2
        gain = dK > ENERGY_RTOL * r.K_rest_J[:, None]
        gamma = np.arctan2(c.e * X["vn_pre"], X["vt_post"])
        valid = r.static_ok[:, None] & (X["vn_pre"] > 0) & (X["Pn"] > 0)
    if not c.allow_energy_gain:
        valid &= ~gain
    energy_gain = gain & r.static_ok[:, None] & (X["vn_pre"] > 0)
    return {"Pn": X["Pn"], "gamma": gamma, "valid": valid, "energy_gain": energy_gain,
            "vn_pre": X["vn_pre"], "vt_post": X["vt_post"], "contact_side_rad": side}


def _impact_direct(problem: CoDesignProblem, alpha_rad: float, qa: tuple, V: np.ndarray,
                   side: np.ndarray) -> dict:
    """:func:`impact_over_velocities` under a law that is not affine in the hole's
    velocity (Stronge's: the stick-slip regime depends on it): every (φ sample, velocity)
    pair evaluated by the model itself, φ-major. ``side`` (the contact side of each φ) is
    geometry, the same under every law."""
    m = scara_impact_model()
    c = problem.cond
    phis = np.append(problem.phis, problem.phi_nominal_rad)
    n1, H = phis.size, V.shape[0]
    vh = np.zeros((n1 * H, 3))
    vh[:, :2] = np.tile(V, (n1, 1))
    out = m.evaluate_batch(np.asarray(qa, float), c.qd, alpha_rad=alpha_rad,
                           phi_rad=np.repeat(phis, H), e=c.e, mu=c.mu, mu_prime=c.mup,
                           dx_m=c.dx_m, dy_m=c.dy_m,
                           params=dict(zip(m.param_names, c.params.vector(), strict=True)),
                           on_invalid="mask", allow_energy_gain=True, hole_velocity_m_s=vh,
                           impact_law=c.impact_law)
    st = out["status"].reshape(n1, H)
    X = {k: np.asarray(out[k], float).reshape(n1, H) for k in ("Pn", "gamma", "vn_pre", "vt_post")}
    gain = np.asarray(out["energy_gain"], bool).reshape(n1, H)
    with np.errstate(invalid="ignore"):
        valid = (st == 0) & (X["Pn"] > 0)
    if not c.allow_energy_gain:
        valid &= ~gain
    return {"Pn": X["Pn"], "gamma": X["gamma"], "valid": valid, "energy_gain": gain & (st == 0),
            "vn_pre": X["vn_pre"], "vt_post": X["vt_post"], "contact_side_rad": side}


def worst_case_impact(problem: CoDesignProblem, alpha_rad: float, q,
                      velocities_m_s=None, contact_dirs_rad=None) -> ImpactWorstCase:
    """Pn and γ of the SCARA impact at joint configuration ``q`` (4 values), worst case
    over the φ samples of ``problem`` and the hole velocities ``velocities_m_s`` (H×2,
    m/s, base-frame x and y; None = at rest), and over the velocities at the nominal φ.

    Pairing of φ and velocity: with ``contact_dirs_rad`` (H, the side of the hole's axis
    each first contact happens on, see :class:`SearchOutcome`) a velocity is paired with
    the φ samples whose contact side (the horizontal direction from the hole's axis to
    the contact point, read off the model) lies within ``problem.contact_spread_deg``
    (plus half a bin, conservatively) of its direction — the peg meets the chamfer where
    it overlaps it, not anywhere; φ samples no first contact reaches do not count. With
    ``contact_dirs_rad`` None (or ``contact_spread_deg`` = 180) every φ with every
    velocity: the independent, most conservative pairing."""
    V = np.zeros((1, 2)) if velocities_m_s is None else np.asarray(velocities_m_s, float)
    if V.size == 0:
        V = np.zeros((1, 2))
    V = V.reshape(-1, 2)
    o = impact_over_velocities(problem, alpha_rad, q, V)
    rest = impact_over_velocities(problem, alpha_rad, q, np.zeros((1, 2)))
    n = problem.n_phi
    pair = np.ones(o["valid"].shape, bool)
    if contact_dirs_rad is not None and problem.contact_spread_deg < 180.0:
        d = np.asarray(contact_dirs_rad, float).reshape(1, -1) - o["contact_side_rad"][:, None]
        d = np.abs((d + math.pi) % (2 * math.pi) - math.pi)
        pair = d <= problem.contact_spread_deg * DEG + math.pi / problem.n_phi + 1e-12
    reached = pair[:n].any(axis=1)
    ok = np.where(pair, o["valid"], True)[:n] & reached[:, None]
    o = {**o, "valid": o["valid"] & pair, "energy_gain": o["energy_gain"] & pair}
    bad_phi = reached & ~ok.all(axis=1)
    ok = ok & pair[:n]
    gain_phi = o["energy_gain"][:n].any(axis=1)
    law = {"n_energy_gain": int(gain_phi.sum()), "allow_energy_gain": problem.cond.allow_energy_gain,
           "impact_law": problem.cond.impact_law}
    phis = problem.phis
    rok = rest["valid"][:n, 0]
    at_rest = {"worst_Pn_at_rest_Ns": float(rest["Pn"][:n, 0][rok].max()) if rok.any() else math.nan,
               "worst_gamma_at_rest_rad": float(rest["gamma"][:n, 0][rok].max()) if rok.any()
               else math.nan}
    if not ok.any():
        return ImpactWorstCase(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan,
                               n, **law, **at_rest)
    Ps = np.where(ok, o["Pn"][:n], -np.inf)
    gs = np.where(ok, o["gamma"][:n], -np.inf)
    i = np.unravel_index(int(np.argmax(Ps)), Ps.shape)
    j = np.unravel_index(int(np.argmax(gs)), gs.shape)
    nok = o["valid"][n]
    full = nok.any() and (nok == pair[n]).all()
    Pn_nom = float(o["Pn"][n][nok].max()) if full else math.nan
    g_nom = float(o["gamma"][n][nok].max()) if full else math.nan
    return ImpactWorstCase(float(Ps[i]), float(gs[j]), float(phis[i[0]]), float(phis[j[0]]),
                           Pn_nom, g_nom, int(bad_phi.sum()), **law,
                           hole_velocity_at_worst_Pn_m_s=(float(V[i[1], 0]), float(V[i[1], 1])),
                           **at_rest)
