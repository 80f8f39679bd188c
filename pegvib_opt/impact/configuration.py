"""Gradient-based choice of arm configuration and chamfer angle for the SCARA impact
model (IPOPT through ``casadi.nlpsol``), and the shared pieces of every chapter-2
optimisation: the impact conditions and the objectives.

* :func:`objective_value` — the one definition of the objectives ``Pn`` (N s), ``γ``
  (rad) and the weighted blend ``w Pn/Pn_ref + (1−w) γ/γ_ref`` (stated reference
  values); works on numbers, arrays and CasADi expressions.
* :func:`optimise_configuration` — minimise one objective, or ``Pn`` subject to
  ``γ ≤ ε``, over ``(θ2, θ4, α)`` within stated bounds, both elbow branches,
  multistart; :func:`pareto_front` sweeps ε; :func:`configuration_grid` evaluates a
  dense grid and :func:`grid_best` picks its best point (to check the NLP).

The arm's other joints are at their nominal values (θ1 = 0 — the impact does not
depend on it — and d3 = :data:`~pegvib_opt.impact.scara.D3_NOMINAL_M`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from .. import _validate as _v
from ..errors import ModelError, ParameterError
from ..units import DEG
from .laws import check_isotropic, check_law
from .model import ENERGY_RTOL
from .nominal import D3_NOMINAL_M
from .scara import ScaraParameters, scara_impact_model

__all__ = [
    "OBJECTIVES",
    "ImpactConditions",
    "ConfigurationBounds",
    "ConfigurationOptimum",
    "objective_value",
    "optimise_configuration",
    "pareto_front",
    "configuration_grid",
    "grid_best",
]

_IPOPT = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
          "ipopt.max_iter": 500}
OBJECTIVES = ("Pn", "gamma", "weighted")
_OBJECTIVES = OBJECTIVES
_OBJECTIVE_UNIT = {"Pn": "N s", "gamma": "rad", "weighted": "1 (Pn/Pn_ref and γ/γ_ref blend)"}


def objective_value(objective: str, Pn, gamma_rad, *, weight: float = 0.5, Pn_ref_Ns: float = 1.0,
                    gamma_ref_rad: float = 1.0):
    """The chapter-2 objectives, one definition for every optimisation and grid check:
    ``"Pn"`` → Pn (N s), ``"gamma"`` → γ (rad), ``"weighted"`` →
    ``weight · Pn/Pn_ref_Ns + (1 − weight) · γ/gamma_ref_rad`` (dimensionless). Works on
    numbers, NumPy/pandas arrays and CasADi expressions."""
    if objective == "Pn":
        return Pn
    if objective == "gamma":
        return gamma_rad
    if objective == "weighted":
        return weight * Pn / Pn_ref_Ns + (1 - weight) * gamma_rad / gamma_ref_rad
    raise ParameterError(f"objective must be one of {OBJECTIVES} (got {objective!r})")


def objective_unit(objective: str) -> str:
    """The unit of :func:`objective_value` for ``objective``."""
    _objective_check(objective, 0.5)
    return _OBJECTIVE_UNIT[objective]


@dataclass(frozen=True)
class ImpactConditions:
    """Everything but the decision variables: restitution, friction, contact location φ
    (configuration problem only), contact offsets, insertion speed (the other joints at
    rest before impact), chamfer angle (placement problem only), robot parameters.
    ``allow_energy_gain``: False (default) keeps every optimisation and grid to points
    where the impact does not add kinetic energy (an NLP constraint ``K' ≤ K``, grid
    points with a gain dropped); True takes the paper's friction law as printed and
    marks such points ``energy_gain``. ``impact_law``: ``"paper"`` (Eqs 2.11-2.14) or
    ``"stronge"`` (Stronge's energetic stick-slip law, :mod:`.stronge`; never adds energy,
    ``mu_prime`` must be None or equal ``mu``; :func:`optimise_configuration` runs IPOPT on
    it through a Callback with the in-regime Jacobian; the min-max placement NLP needs
    the paper's law, :func:`~.placement.optimise_placement` runs the derivative-free
    search of :mod:`.placement_search` under Stronge's; grids and worst cases work
    under both)."""

    e: float = 0.3
    mu: float = 0.2
    mu_prime: float | None = None
    phi_rad: float = 45 * DEG
    dx_m: float = 0.0
    dy_m: float = 0.0
    insertion_speed_m_s: float = 0.05
    alpha_rad: float = 45 * DEG
    params: ScaraParameters = field(default_factory=ScaraParameters)
    allow_energy_gain: bool = False
    impact_law: str = "paper"

    def __post_init__(self):
        check_law(self.impact_law)
        if self.impact_law == "stronge":
            check_isotropic(self.mu, self.mu_prime)
        if not isinstance(self.allow_energy_gain, bool):
            raise ParameterError(f"allow_energy_gain must be true or false (got {self.allow_energy_gain!r})")
        if not isinstance(self.params, ScaraParameters):
            raise ParameterError(f"params must be a ScaraParameters (got {type(self.params).__name__})")
        _v.in_range("e", self.e, 0.0, 1.0)
        _v.nonnegative("mu", self.mu)
        if self.mu_prime is not None:
            _v.nonnegative("mu_prime", self.mu_prime)
        for k in ("phi_rad", "dx_m", "dy_m"):
            _v.finite(k, getattr(self, k))
        _v.positive("insertion_speed_m_s", self.insertion_speed_m_s)
        _v.in_range("alpha_rad", self.alpha_rad, 0.0, math.pi / 2, lo_open=True, hi_open=True)

    @property
    def mup(self) -> float:
        return self.mu if self.mu_prime is None else self.mu_prime

    @property
    def qd(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.insertion_speed_m_s, 0.0])


def _objective_check(objective: str, weight: float) -> None:
    if objective not in _OBJECTIVES:
        raise ParameterError(f"objective must be one of {_OBJECTIVES} (got {objective!r})")
    _v.in_range("weight", weight, 0.0, 1.0)


@dataclass(frozen=True)
class ConfigurationBounds:
    """Bounds (degrees) of the configuration problem; ``theta2_deg`` bounds |θ2| (both
    elbow branches are searched), away from the stretched/folded singularities."""

    theta2_deg: tuple[float, float] = (15.0, 165.0)
    theta4_deg: tuple[float, float] = (-180.0, 180.0)
    alpha_deg: tuple[float, float] = (15.0, 75.0)

    def __post_init__(self):
        lo, hi = self.theta2_deg
        if not (0 < _v.finite("theta2_deg[0]", lo) < _v.finite("theta2_deg[1]", hi) < 180):
            raise ParameterError(f"theta2_deg bounds must satisfy 0 < lo < hi < 180 (got {self.theta2_deg})")
        lo, hi = self.alpha_deg
        if not (0 < _v.finite("alpha_deg[0]", lo) < _v.finite("alpha_deg[1]", hi) < 90):
            raise ParameterError(f"alpha_deg bounds must satisfy 0 < lo < hi < 90 (got {self.alpha_deg})")
        lo, hi = self.theta4_deg
        if not _v.finite("theta4_deg[0]", lo) < _v.finite("theta4_deg[1]", hi):
            raise ParameterError(f"theta4_deg bounds must satisfy lo < hi (got {self.theta4_deg})")


@dataclass(frozen=True)
class ConfigurationOptimum:
    """Result of :func:`optimise_configuration` (radians, N s)."""

    theta2_rad: float
    theta4_rad: float
    alpha_rad: float
    Pn_Ns: float
    gamma_rad: float
    objective_value: float
    success: bool
    solve_time_s: float
    n_starts: int
    energy_gain: bool = False

    def to_dict(self) -> dict:
        return {"theta2_deg": self.theta2_rad / DEG, "theta4_deg": self.theta4_rad / DEG,
                "alpha_deg": self.alpha_rad / DEG, "Pn_Ns": self.Pn_Ns, "gamma_deg": self.gamma_rad / DEG,
                "objective_value": self.objective_value, "success": self.success,
                "solve_time_s": self.solve_time_s, "n_starts": self.n_starts, "energy_gain": self.energy_gain}


def require_smooth_law(cond: ImpactConditions, what: str) -> None:
    """The min-max placement NLP needs the paper's smooth CasADi graph (its φ samples
    are one mapped SX function); under Stronge's law :func:`~.placement.optimise_placement`
    runs :func:`~.placement_search.search_placement` instead.
    :func:`optimise_configuration` works under both (a Callback under Stronge's)."""
    if cond.impact_law != "paper":
        raise ParameterError(f"{what} (IPOPT) needs impact_law='paper' (got {cond.impact_law!r}); "
                             "under Stronge's law use placement_grid / worst_over_phi or "
                             "law_comparison.placement_radius_optimum")


_CALLBACKS: dict = {}


def _sym_outputs(q, alpha, phi, cond: ImpactConditions):
    if cond.impact_law == "stronge":  # numerical law: a Callback with its in-regime Jacobian (MX graph)
        from .stronge_nlp import StrongeImpactCallback

        if cond not in _CALLBACKS:
            _CALLBACKS[cond] = StrongeImpactCallback(f"stronge_impact_{len(_CALLBACKS)}", cond)
        Pn, gam, den, gain = _CALLBACKS[cond](q, alpha, phi)
        return Pn, gam, den, gain
    m = scara_impact_model()
    res = m.function(q, cond.qd, alpha, phi, cond.dx_m, cond.dy_m, cond.e, cond.mu, cond.mup,
                     cond.params.vector())
    out = dict(zip(m.output_names, res, strict=False))
    return out["Pn"], out["gamma"], out["den"], out["K_post"] - out["K_pre"] * (1 + ENERGY_RTOL)


def _eval(q_rows, alpha, phi, cond: ImpactConditions):
    m = scara_impact_model()
    return m.evaluate_batch(q_rows, cond.qd, alpha_rad=alpha, phi_rad=phi, e=cond.e, mu=cond.mu,
                            mu_prime=cond.mup, dx_m=cond.dx_m, dy_m=cond.dy_m,
                            params=dict(zip(m.param_names, cond.params.vector(), strict=False)), on_invalid="mask",
                            allow_energy_gain=cond.allow_energy_gain, impact_law=cond.impact_law)


def configuration_grid(cond: ImpactConditions = ImpactConditions(), bounds: ConfigurationBounds = ConfigurationBounds(),
                       *, n: int = 25) -> pd.DataFrame:
    """Pn and γ on an n×n×n grid of (θ2 on both branches, θ4, α) within ``bounds``; only
    valid points are kept (with the strict friction law also no energy gain)."""
    n = _v.positive_int("n", n)
    t2 = np.linspace(*bounds.theta2_deg, n)
    t2 = np.concatenate([-t2[::-1], t2]) * DEG
    t4 = np.linspace(*bounds.theta4_deg, n) * DEG
    al = np.linspace(*bounds.alpha_deg, n) * DEG
    T2, T4, A = (a.ravel() for a in np.meshgrid(t2, t4, al, indexing="ij"))
    q = np.column_stack([np.zeros(T2.size), T2, np.full(T2.size, D3_NOMINAL_M), T4])
    out = _eval(q, A, cond.phi_rad, cond)
    df = pd.DataFrame({"theta2_deg": T2 / DEG, "theta4_deg": T4 / DEG, "alpha_deg": A / DEG,
                       "Pn_Ns": out["Pn"], "gamma_deg": out["gamma"] / DEG, "status": out["status"],
                       "energy_gain": out["energy_gain"]})
    return df[df.status == 0].reset_index(drop=True)


def optimise_configuration(cond: ImpactConditions = ImpactConditions(),
                           bounds: ConfigurationBounds = ConfigurationBounds(), *,
                           objective: str = "Pn", weight: float = 0.5,
                           gamma_max_rad: float | None = None, n_starts: int = 6,
                           seed: int = 0, Pn_ref_Ns: float = 1.0,
                           gamma_ref_rad: float = 1.0) -> ConfigurationOptimum:
    """IPOPT over (θ2, θ4, α). ``objective`` "Pn", "gamma" or "weighted" (``weight`` on
    ``Pn/Pn_ref_Ns``, ``1 − weight`` on ``γ/gamma_ref_rad``); ``gamma_max_rad`` adds the ε-constraint γ ≤ ε. Multistart:
    ``n_starts`` seeded random starts per elbow branch; the best feasible local optimum
    is returned. Raises :class:`ModelError` when no start converges to a feasible point."""
    _objective_check(objective, weight)
    n_starts = _v.positive_int("n_starts", n_starts)
    _v.positive("Pn_ref_Ns", Pn_ref_Ns)
    _v.positive("gamma_ref_rad", gamma_ref_rad)
    if gamma_max_rad is not None:
        _v.in_range("gamma_max_rad", gamma_max_rad, 0.0, math.pi, lo_open=True)
    stronge = cond.impact_law == "stronge"
    x = (ca.MX if stronge else ca.SX).sym("x", 3)  # |θ2|, θ4, α
    opts = _IPOPT
    if stronge:
        from .stronge_nlp import IPOPT_OPTIONS

        opts = {**_IPOPT, **IPOPT_OPTIONS}
    rng = np.random.default_rng(seed)
    best, t0 = None, time.perf_counter()
    lbx = [bounds.theta2_deg[0] * DEG, bounds.theta4_deg[0] * DEG, bounds.alpha_deg[0] * DEG]
    ubx = [bounds.theta2_deg[1] * DEG, bounds.theta4_deg[1] * DEG, bounds.alpha_deg[1] * DEG]
    starts = rng.uniform(lbx, ubx, size=(n_starts, 3))
    for branch in (1.0, -1.0):
        q = ca.vertcat(0, branch * x[0], D3_NOMINAL_M, x[1])
        Pn, gam, den, gain = _sym_outputs(q, x[2], cond.phi_rad, cond)
        f = objective_value(objective, Pn, gam, weight=weight, Pn_ref_Ns=Pn_ref_Ns,
                            gamma_ref_rad=gamma_ref_rad)
        g, lbg, ubg = [den], [1e-12], [ca.inf]
        if not cond.allow_energy_gain:  # physically admissible impacts only: K' <= K
            g.append(gain)
            lbg.append(-ca.inf)
            ubg.append(0.0)
        if gamma_max_rad is not None:
            g.append(gam)
            lbg.append(-ca.inf)
            ubg.append(gamma_max_rad)
        solver = ca.nlpsol("cfg", "ipopt", {"x": x, "f": f, "g": ca.vertcat(*g)}, opts)
        for s in starts:
            r = solver(x0=s, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            ok = solver.stats()["success"]
            xv = np.clip(np.array(r["x"]).ravel(), lbx, ubx)  # IPOPT relaxes bounds by ~1e-8
            val = float(r["f"])
            if ok and (best is None or val < best[0] - 1e-12):
                best = (val, branch, xv)
    if best is None:
        raise ModelError("configuration optimisation: IPOPT found no feasible optimum from any start "
                         "(is the ε-constraint on γ reachable within the bounds?)")
    val, branch, xv = best
    q = np.array([0, branch * xv[0], D3_NOMINAL_M, xv[1]])
    r = _eval(q.reshape(1, 4), xv[2], cond.phi_rad, cond)
    if r["status"][0] != 0:
        raise ModelError(f"configuration optimisation: the optimum is not a valid impact "
                         f"(status {int(r['status'][0])}: {scara_impact_model().status_name(int(r['status'][0]))})")
    return ConfigurationOptimum(branch * xv[0], xv[1], xv[2], float(r["Pn"][0]), float(r["gamma"][0]), val,
                                True, time.perf_counter() - t0, 2 * n_starts, bool(r["energy_gain"][0]))


def pareto_front(cond: ImpactConditions = ImpactConditions(), bounds: ConfigurationBounds = ConfigurationBounds(),
                 *, n_points: int = 12, n_starts: int = 4, seed: int = 0) -> pd.DataFrame:
    """Pn against γ by the ε-constraint method: min Pn s.t. γ ≤ ε for ε between the
    γ-optimum and the γ at the Pn-optimum. One row per ε (non-dominated points kept)."""
    n_points = _v.positive_int("n_points", n_points)
    a = optimise_configuration(cond, bounds, objective="Pn", n_starts=n_starts, seed=seed)
    b = optimise_configuration(cond, bounds, objective="gamma", n_starts=n_starts, seed=seed)
    rows = [a.to_dict() | {"epsilon_deg": float("nan")}]
    lo, hi = b.gamma_rad, a.gamma_rad
    if hi > lo + 1e-9:
        for eps in np.linspace(lo, hi, n_points)[:-1]:
            try:
                o = optimise_configuration(cond, bounds, objective="Pn", gamma_max_rad=max(eps, lo) + 1e-9,
                                           n_starts=n_starts, seed=seed)
            except ModelError:
                continue
            rows.append(o.to_dict() | {"epsilon_deg": eps / DEG})
    rows.append(b.to_dict() | {"epsilon_deg": float("nan")})
    df = pd.DataFrame(rows).sort_values("gamma_deg").reset_index(drop=True)
    keep, best = [], math.inf
    for i, r in df.iterrows():  # non-dominated: Pn strictly falls as γ grows
        if r.Pn_Ns < best - 1e-12:
            keep.append(i)
            best = r.Pn_Ns
    return df.loc[keep].reset_index(drop=True)


def grid_best(grid: pd.DataFrame, objective: str, *, weight: float = 0.5, Pn_ref_Ns: float = 1.0,
              gamma_ref_rad: float = 1.0) -> dict:
    """The best point of a :func:`configuration_grid` for ``objective`` (same
    definition as the NLP, :func:`objective_value`): ``grid_best`` (objective's unit),
    ``grid_best_theta2_deg``, ``grid_best_theta4_deg``, ``grid_best_alpha_deg``,
    ``grid_points``."""
    _objective_check(objective, weight)
    if len(grid) == 0:
        raise ModelError("configuration grid has no valid point (every point singular or without approach)")
    vals = objective_value(objective, grid.Pn_Ns, grid.gamma_deg * DEG, weight=weight,
                           Pn_ref_Ns=Pn_ref_Ns, gamma_ref_rad=gamma_ref_rad)
    i = int(np.argmin(np.asarray(vals, float)))
    return {"grid_best": float(np.asarray(vals)[i]), "grid_best_theta2_deg": grid.theta2_deg.iloc[i],
            "grid_best_theta4_deg": grid.theta4_deg.iloc[i], "grid_best_alpha_deg": grid.alpha_deg.iloc[i],
            "grid_points": len(grid)}
