"""The min–max hole placement problem shared by the IPOPT solver (:mod:`.placement`) and
the derivative-free search (:mod:`.placement_search`): SCARA inverse kinematics, the
problem (:class:`PlacementProblem`), its optimum (:class:`PlacementOptimum`), the
sampled worst case over φ (:func:`worst_over_phi`) and the feasibility check of the
table rectangle. Re-exported by :mod:`.placement`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..errors import ParameterError
from ..units import DEG
from .configuration import ImpactConditions, _eval, _objective_check, objective_value
from .nominal import D3_NOMINAL_M
from .scara import ScaraParameters

__all__ = ["inverse_kinematics", "PlacementProblem", "PlacementOptimum", "worst_over_phi"]


def inverse_kinematics(x_m, y_m, params: ScaraParameters | None = None, *, branch: int = 1):
    """SCARA planar IK for the tool axis at (x, y) in the base frame: (θ1, θ2) with
    ``θ2 = branch · acos((x² + y² − a1² − a2²) / (2 a1 a2))``. Raises ParameterError
    outside the reachable annulus."""
    if branch not in (1, -1):
        raise ParameterError(f"branch must be +1 or -1 (got {branch!r})")
    params = params or ScaraParameters()
    x, y = np.asarray(x_m, float), np.asarray(y_m, float)
    a1, a2 = params.a1_m, params.a2_m
    c = (x * x + y * y - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    if np.any(np.abs(c) > 1):
        raise ParameterError(f"hole position outside the reachable annulus {abs(a1 - a2):g} m <= r <= {a1 + a2:g} m")
    # with α2 = 180° the SCARA's planar position is the usual two-link arm in (θ1, θ2)
    t2 = branch * np.arccos(c)
    t1 = np.arctan2(y, x) - np.arctan2(a2 * np.sin(t2), a1 + a2 * np.cos(t2))
    return t1, t2


@dataclass(frozen=True)
class PlacementProblem:
    """Where to put the hole. ``x_range_m``/``y_range_m``: table rectangle (base frame);
    ``theta2_min_deg``: margin from the stretched/folded arm (|θ2| ∈ [m, 180° − m]);
    ``n_phi``: samples of φ in [0, 2π) for the worst case; ``objective`` "Pn", "gamma" or
    "weighted" (``weight`` on Pn/``Pn_ref_Ns`` + (1 − w) γ/``gamma_ref_rad``)."""

    cond: ImpactConditions = field(default_factory=ImpactConditions)
    x_range_m: tuple[float, float] = (0.2, 0.85)
    y_range_m: tuple[float, float] = (-0.6, 0.6)
    theta2_min_deg: float = 15.0
    n_phi: int = 24
    objective: str = "Pn"
    weight: float = 0.5
    Pn_ref_Ns: float = 1.0
    gamma_ref_rad: float = 1.0

    def __post_init__(self):
        for k in ("x_range_m", "y_range_m"):
            lo, hi = getattr(self, k)
            if not _v.finite(f"{k}[0]", lo) < _v.finite(f"{k}[1]", hi):
                raise ParameterError(f"{k} must be (lo, hi) with lo < hi (got {getattr(self, k)})")
        _v.in_range("theta2_min_deg", self.theta2_min_deg, 0.0, 90.0, lo_open=True, hi_open=True)
        n = _v.positive_int("n_phi", self.n_phi)
        if n < 4:
            raise ParameterError(f"n_phi must be >= 4 (got {n})")
        _objective_check(self.objective, self.weight)
        _v.positive("Pn_ref_Ns", self.Pn_ref_Ns)
        _v.positive("gamma_ref_rad", self.gamma_ref_rad)

    @property
    def phis(self) -> np.ndarray:
        return np.arange(self.n_phi) * 2 * math.pi / self.n_phi

    def combine(self, Pn, gamma):
        """This problem's objective (:func:`~.configuration.objective_value`)."""
        return objective_value(self.objective, Pn, gamma, weight=self.weight, Pn_ref_Ns=self.Pn_ref_Ns,
                               gamma_ref_rad=self.gamma_ref_rad)


@dataclass(frozen=True)
class PlacementOptimum:
    """Best hole placement: position (m), joint angles (rad), elbow branch (+1/−1).

    ``worst_objective`` is the **verified** worst case over the continuous φ ∈ [0, 2π)
    (dense check on ``n_check`` angles plus a zoom, :func:`~.phi_worst.verified_worst`),
    at ``worst_phi_rad``; ``worst_Pn_Ns`` / ``worst_gamma_rad`` are the maxima of Pn and
    γ over the same angles. ``sampled_worst_objective`` is the epigraph value the NLP saw
    (max over its ``n_phi_used`` samples), never above the verified one.
    ``refine_converged``: the exchange method met its tolerance within its iteration cap
    (if not, the verified worst case is still exact for the point returned).
    ``energy_gain``: at some φ the impact adds kinetic energy (paper's law only)."""

    x_m: float
    y_m: float
    theta1_rad: float
    theta2_rad: float
    theta4_rad: float
    branch: int
    worst_objective: float
    worst_Pn_Ns: float
    worst_gamma_rad: float
    solve_time_s: float
    mean_solve_time_s: float
    n_solves: int
    starts: pd.DataFrame = field(repr=False, compare=False, default=None)
    n_phi_used: int = 0
    sampled_worst_objective: float = math.nan
    worst_phi_rad: float = math.nan
    n_phi_checked: int = 0
    refine_converged: bool = True
    energy_gain: bool = False

    def to_dict(self) -> dict:
        return {"x_m": self.x_m, "y_m": self.y_m, "theta1_deg": self.theta1_rad / DEG,
                "theta2_deg": self.theta2_rad / DEG, "theta4_deg": self.theta4_rad / DEG,
                "branch": self.branch, "worst_objective": self.worst_objective,
                "worst_phi_deg": self.worst_phi_rad / DEG,
                "sampled_worst_objective": self.sampled_worst_objective,
                "worst_Pn_Ns": self.worst_Pn_Ns, "worst_gamma_deg": self.worst_gamma_rad / DEG,
                "solve_time_s": self.solve_time_s, "mean_solve_time_s": self.mean_solve_time_s,
                "n_solves": self.n_solves, "n_phi_used": self.n_phi_used, "n_phi_checked": self.n_phi_checked,
                "refine_converged": self.refine_converged, "energy_gain": self.energy_gain}


def _worst_full(problem: PlacementProblem, t2, t4, phis=None):
    """:func:`worst_over_phi` plus a fourth array: some φ sample adds kinetic energy."""
    cond = problem.cond
    phis = problem.phis if phis is None else np.asarray(phis, float)
    t2, t4 = np.atleast_1d(np.asarray(t2, float)), np.atleast_1d(np.asarray(t4, float))
    N, K = t2.size, phis.size
    q = np.column_stack([np.zeros(N), t2, np.full(N, D3_NOMINAL_M), t4])
    qq = np.repeat(q, K, axis=0)
    ph = np.tile(phis, N)
    out = _eval(qq, cond.alpha_rad, ph, cond)
    ok = (out["status"] == 0).reshape(N, K).all(axis=1)
    Pn, g = out["Pn"].reshape(N, K), out["gamma"].reshape(N, K)
    obj = problem.combine(Pn, g)
    with np.errstate(invalid="ignore"):
        res = obj.max(axis=1), Pn.max(axis=1), g.max(axis=1)
    gain = out["energy_gain"].reshape(N, K).any(axis=1)
    return tuple(np.where(ok, r, np.nan) for r in res) + (gain & ok,)


def worst_over_phi(problem: PlacementProblem, t2, t4, phis=None):
    """Worst case over the φ samples (default ``problem.phis``; a *sampled* worst case,
    see :func:`~.phi_worst.verified_worst` for the continuous one) at arrays of (θ2, θ4)
    in rad: the maxima (objective, Pn in N s, γ in rad); NaN where a sample is invalid."""
    return _worst_full(problem, t2, t4, phis)[:3]


_worst = worst_over_phi


def annulus_and_rectangle(problem: PlacementProblem) -> tuple[float, float, float, float]:
    """(r_lo, r_hi, d_min, d_max) in m: the radii of the feasible annulus
    r² = a1² + a2² + 2 a1 a2 cos θ2, |θ2| ∈ [θ2_min, 180° − θ2_min], and the nearest and
    farthest distances of the table rectangle from the base axis."""
    prm = problem.cond.params
    a1, a2 = prm.a1_m, prm.a2_m
    cmax = math.cos(problem.theta2_min_deg * DEG)
    r_lo = math.sqrt(max(a1 * a1 + a2 * a2 - 2 * a1 * a2 * cmax, 0.0))
    r_hi = math.sqrt(a1 * a1 + a2 * a2 + 2 * a1 * a2 * cmax)
    (x0, x1), (y0, y1) = problem.x_range_m, problem.y_range_m
    d_min = math.hypot(max(x0, 0.0, -x1), max(y0, 0.0, -y1))
    d_max = max(math.hypot(x, y) for x in (x0, x1) for y in (y0, y1))
    return r_lo, r_hi, d_min, d_max


def _feasible_region_check(problem: PlacementProblem) -> None:
    """Fail fast when the table rectangle misses the feasible annulus
    r² = a1² + a2² + 2 a1 a2 cos θ2, |θ2| ∈ [θ2_min, 180° − θ2_min]."""
    r_lo, r_hi, d_min, d_max = annulus_and_rectangle(problem)
    if d_min > r_hi or d_max < r_lo:
        raise ParameterError(
            f"placement region x_range_m={tuple(problem.x_range_m)}, y_range_m={tuple(problem.y_range_m)} "
            f"(distance {d_min:.4g}-{d_max:.4g} m from the base axis) is unreachable: with "
            f"|theta2| in [{problem.theta2_min_deg:g}, {180 - problem.theta2_min_deg:g}] deg the hole must lie "
            f"{r_lo:.4g} m <= r <= {r_hi:.4g} m from the base axis")
