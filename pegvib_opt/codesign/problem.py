"""The co-design problem: chamfer, vibration and hole placement as one design (issue 11).

Decision variables (:class:`Design`, SI inside)
-----------------------------------------------
* chamfer angle α (rad, measured from the horizontal part face, as in Eq 3.8/3.9 and the
  impact frame of chapter 2) and chamfer width w (m); the height follows, h = w tan α;
* the search: x frequency ω (rad/s), frequency ratio k and phase θ (rad) of the
  Lissajous path of Eq 3.1;
* the hole's placement in the SCARA's workspace: position (x, y) of the hole in the base
  frame (m), elbow branch (+1/−1, through the inverse kinematics of
  :func:`~pegvib_opt.impact.placement.inverse_kinematics`) and joint-4 angle θ4.

What a design changes
---------------------
The chamfer sets T1 = 2(w + cR), hence the tolerance box T (its inscribed square), the
amplitudes A, B of Eq 3.3, the three ω limits of Eqs 3.7, 3.9 (sign of Eq 3.8 corrected)
and 3.10, and every engagement time; α and the placement set the impulse Pn and the
departure angle γ of chapter 2.

Objectives (all minimised)
--------------------------
1. an engagement-time statistic (``statistic``: P95 by default, or mean/median/worst)
   of a hole offset uniform over U, from the exact first-hit field of
   :func:`~pegvib_opt.search.coverage.first_hit_times` (cell side = Tx / ``resolution_div``,
   the chapter-3 study's choice);
2. the worst case over the contact location φ of the normal impulse Pn (N s);
3. the worst case over φ of the departure angle γ (deg).
The worst case is the maximum over ``n_phi`` equally spaced φ in [0, 2π).

Constraints (``g ≤ 0``; a design is feasible when every ``g ≤ FEASIBILITY_TOL``)
-----------------------------------------------------------------------------
* ω ≤ min(Eq 3.7, Eq 3.9, Eq 3.10, robot maximum) and ω ≥ the robot minimum. The strict
  "<" of Eqs 3.9–3.10 is taken as "≤" (the supremum); give ``omega_fraction < 1`` for a
  margin;
* part limits: α and w within their ranges, h = w tan α ≤ ``chamfer_height_max_m``;
* the peg must not leave the chamfer: worst-case γ ≤ ``gamma_escape_rad``. Criterion
  (derived here): Eq 3.8 asks that the peg's velocity along the chamfer surface point
  down the slope (v_t ≥ 0); applied to the post-impact velocity, whose angle with the
  surface is γ = atan2(−v_n', v_t') (Eq 2.22), it reads v_t' ≥ 0, i.e. γ ≤ 90°. Above 90°
  the peg rebounds up the slope, towards the chamfer's outer edge;
* enough offsets engaged within ``t_max_s`` for the statistic to be finite;
* placement: reachable with |θ2| in [θ2_min, 180° − θ2_min], inside the table rectangle;
  every impact over φ valid (no singularity, the contact approaches the chamfer).

Bad *input* (α ∉ (0°, 90°), non-positive widths, an unreachable hole position, an empty ω
range where the design asks for the largest feasible ω) raises
:class:`~pegvib_opt.errors.ParameterError`; a design that merely violates a constraint
is evaluated and reported infeasible, with the violated constraints named.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import PegHole, Uncertainty
from ..impact.placement import ImpactConditions, inverse_kinematics
from ..impact.scara import scara_impact_model
from ..paths.trajectories import LissajousPath
from ..search.coverage import EngagementTimeStats, engagement_times
from ..search.vibration import amplitudes, frequency_limits
from ..units import DEG, MM

__all__ = [
    "CONSTRAINT_NAMES",
    "FEASIBILITY_TOL",
    "FRICTION_LAW",
    "STATISTICS",
    "CoDesignProblem",
    "Design",
    "DesignResult",
    "OmegaLimits",
    "ImpactWorstCase",
    "evaluate_design",
    "omega_limits",
    "worst_case_impact",
    "search_statistics",
    "paper_design",
]

FRICTION_LAW = {
    False: "paper's Eqs 2.12-2.13; impacts that add kinetic energy are invalid",
    True: "paper's Eqs 2.12-2.13 as printed; impacts that add kinetic energy are kept",
}
"""The ``friction_law`` column of :meth:`DesignResult.to_row`, by ``allow_energy_gain``."""

FEASIBILITY_TOL = 1e-9
"""A constraint ``g`` counts as satisfied when ``g ≤ FEASIBILITY_TOL`` (rounding)."""

CONSTRAINT_NAMES = (
    "omega_over_limit_rel", "omega_below_robot_min_rel", "alpha_outside_range_deg",
    "chamfer_width_outside_range_mm", "chamfer_height_over_max_mm", "gamma_over_escape_deg",
    "offsets_not_engaged_fraction", "theta2_margin_cos", "hole_outside_table_m",
    "impact_invalid_phi_samples",
)
"""Names of the constraints ``g ≤ 0`` of :meth:`DesignResult.constraints`, in order."""

STATISTICS = {"p95": 0.95, "median": 0.5, "mean": 1.0, "worst": 1.0}
"""Engagement-time statistics and the share of U that must be engaged for each to be finite."""


def _range(name: str, r, lo=-math.inf, hi=math.inf, *, open_ends=False) -> tuple[float, float]:
    if not isinstance(r, (tuple, list)) or len(r) != 2:
        raise ParameterError(f"{name} must be (low, high) (got {r!r})")
    a, b = (_v.finite(f"{name}[{i}]", x) for i, x in enumerate(r))
    ok = (lo < a if open_ends else lo <= a) and a < b and (b < hi if open_ends else b <= hi)
    if not ok:
        lb, rb = ("(", ")") if open_ends else ("[", "]")
        raise ParameterError(f"{name} must satisfy {lo:g} {'<' if open_ends else '<='} low < high "
                             f"{'<' if open_ends else '<='} {hi:g}, i.e. lie in {lb}{lo:g}, {hi:g}{rb} "
                             f"(got {tuple(r)})")
    return a, b


@dataclass(frozen=True)
class CoDesignProblem:
    """Everything but the decision variables (SI; angles in rad). Defaults: Table 3.1
    parts, Example 1's U (±5.59 mm), the bench of chapter 4 (t_d = 0.19 s, v_i = 50 mm/s)
    and Table 2.2's robot (through ``cond``; its ``alpha_rad`` is ignored, α is a
    decision variable). Part limits and the robot's ω range are choices of the study file.
    """

    hole_radius_m: float = 12.7 * MM
    peg_radius_m: float = 12.65 * MM
    alpha_range_rad: tuple[float, float] = (15 * DEG, 75 * DEG)
    chamfer_width_range_m: tuple[float, float] = (0.5 * MM, 4.0 * MM)
    chamfer_height_max_m: float = 4.0 * MM
    uncertainty: Uncertainty = field(default_factory=lambda: Uncertainty.symmetric_mm(5.59))
    k_range: tuple[float, float] = (0.5, 1.5)
    theta_range_rad: tuple[float, float] = (0.0, math.pi)
    omega_range_rad_s: tuple[float, float] = (0.5, 20.0)
    omega_fraction: float = 1.0
    delay_s: float = 0.19
    natural_frequency_rad_s: float | None = None
    t_max_s: float = 60.0
    resolution_div: int = 40
    safety_factor: float = 1.0
    statistic: str = "p95"
    cond: ImpactConditions = field(default_factory=ImpactConditions)
    d3_m: float = 0.2
    phi_nominal_rad: float = 45 * DEG
    n_phi: int = 72
    gamma_escape_rad: float = 90 * DEG
    x_range_m: tuple[float, float] = (0.2, 0.85)
    y_range_m: tuple[float, float] = (-0.6, 0.6)
    theta2_min_deg: float = 15.0

    def __post_init__(self) -> None:
        pos = ("hole_radius_m", "peg_radius_m", "chamfer_height_max_m", "delay_s", "t_max_s")
        for name in pos:
            object.__setattr__(self, name, _v.positive(name, getattr(self, name)))
        if self.peg_radius_m >= self.hole_radius_m:
            raise ParameterError(f"peg_radius_m must be < hole_radius_m = {self.hole_radius_m:g} m "
                                 f"(got {self.peg_radius_m:g})")
        object.__setattr__(self, "alpha_range_rad",
                           _range("alpha_range_rad", self.alpha_range_rad, 0.0, math.pi / 2,
                                  open_ends=True))
        object.__setattr__(self, "chamfer_width_range_m",
                           _range("chamfer_width_range_m", self.chamfer_width_range_m, 0.0,
                                  open_ends=True))
        object.__setattr__(self, "k_range", _range("k_range", self.k_range, 0.0, open_ends=True))
        object.__setattr__(self, "theta_range_rad", _range("theta_range_rad", self.theta_range_rad))
        object.__setattr__(self, "omega_range_rad_s",
                           _range("omega_range_rad_s", self.omega_range_rad_s, 0.0, open_ends=True))
        _v.in_range("omega_fraction", self.omega_fraction, 0.0, 1.0, lo_open=True)
        if self.natural_frequency_rad_s is not None:
            _v.positive("natural_frequency_rad_s", self.natural_frequency_rad_s)
        _v.positive_int("resolution_div", self.resolution_div)
        _v.in_range("safety_factor", self.safety_factor, 1.0, 10.0)
        if self.statistic not in STATISTICS:
            raise ParameterError(f"statistic must be one of {sorted(STATISTICS)} (got {self.statistic!r})")
        if not isinstance(self.uncertainty, Uncertainty):
            raise ParameterError("uncertainty must be an Uncertainty")
        if not isinstance(self.cond, ImpactConditions):
            raise ParameterError("cond must be an ImpactConditions")
        _v.finite("d3_m", self.d3_m)
        _v.finite("phi_nominal_rad", self.phi_nominal_rad)
        n = _v.positive_int("n_phi", self.n_phi)
        if n < 4:
            raise ParameterError(f"n_phi must be >= 4 (got {n})")
        _v.in_range("gamma_escape_rad", self.gamma_escape_rad, 0.0, math.pi, lo_open=True)
        object.__setattr__(self, "x_range_m", _range("x_range_m", self.x_range_m))
        object.__setattr__(self, "y_range_m", _range("y_range_m", self.y_range_m))
        _v.in_range("theta2_min_deg", self.theta2_min_deg, 0.0, 90.0, lo_open=True, hi_open=True)

    @property
    def objective_columns(self) -> tuple[str, str, str]:
        """Column names of the three objectives in :meth:`DesignResult.to_row`."""
        return (f"{self.statistic}_engagement_time_s", "worst_Pn_Ns", "worst_gamma_deg")

    @property
    def phis(self) -> np.ndarray:
        """The φ samples of the worst case (rad), the same as PlacementProblem.phis."""
        return np.arange(self.n_phi) * 2 * math.pi / self.n_phi

    def peg_hole(self, alpha_rad: float, chamfer_width_m: float) -> PegHole:
        """The parts of a design: h = w tan α."""
        return PegHole(self.hole_radius_m, self.peg_radius_m, chamfer_width_m,
                       chamfer_width_m * math.tan(alpha_rad))

    def replace(self, **kw) -> CoDesignProblem:
        return replace(self, **kw)


@dataclass(frozen=True)
class Design:
    """One design (SI, radians). ``omega_rad_s=None`` means "the largest feasible ω"
    (resolved by :func:`evaluate_design`); ``elbow`` is the IK branch (+1 or −1)."""

    alpha_rad: float
    chamfer_width_m: float
    omega_rad_s: float | None
    k: float
    theta_rad: float
    hole_x_m: float
    hole_y_m: float
    elbow: int = 1
    theta4_rad: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha_rad", _v.in_range(
            "alpha_rad (chamfer angle)", self.alpha_rad, 0.0, math.pi / 2, lo_open=True,
            hi_open=True, unit="rad"))
        object.__setattr__(self, "chamfer_width_m", _v.positive("chamfer_width_m",
                                                                self.chamfer_width_m))
        if self.omega_rad_s is not None:
            object.__setattr__(self, "omega_rad_s", _v.positive("omega_rad_s", self.omega_rad_s))
        object.__setattr__(self, "k", _v.positive("k", self.k))
        for name in ("theta_rad", "hole_x_m", "hole_y_m", "theta4_rad"):
            object.__setattr__(self, name, _v.finite(name, getattr(self, name)))
        if self.elbow not in (1, -1) or isinstance(self.elbow, bool):
            raise ParameterError(f"elbow must be +1 or -1 (got {self.elbow!r})")
        object.__setattr__(self, "elbow", int(self.elbow))

    @classmethod
    def from_units(cls, *, alpha_deg: float, chamfer_width_mm: float, omega_rad_s: float | None,
                   k: float, theta_deg: float, hole_x_m: float, hole_y_m: float, elbow: int = 1,
                   theta4_deg: float = 0.0) -> Design:
        """The paper's units (deg, mm) at the edge; α checked in degrees."""
        a = _v.in_range("alpha_deg (chamfer angle)", alpha_deg, 0.0, 90.0, lo_open=True,
                        hi_open=True, unit="deg")
        w = _v.positive("chamfer_width_mm", chamfer_width_mm)
        return cls(a * DEG, w * MM, omega_rad_s, k, _v.finite("theta_deg", theta_deg) * DEG,
                   hole_x_m, hole_y_m, elbow, _v.finite("theta4_deg", theta4_deg) * DEG)


def paper_design(omega_rad_s: float = 4.0) -> Design:
    """The paper's design: α = 45°, w = h = 2.2 mm (Table 3.1), ω = 4 rad/s, k = 1.1, θ = 0
    (chapters 3–4), the hole at the nominal configuration of chapter 2 (θ1 = 0, θ2 = 90°,
    θ4 = 0 of Table 2.2: (x, y) = (a1, a2) = (0.5, 0.4) m, elbow +1)."""
    return Design(45 * DEG, 2.2 * MM, omega_rad_s, 1.1, 0.0, 0.5, 0.4, 1, 0.0)


@dataclass(frozen=True)
class OmegaLimits:
    """Upper limits on ω (rad/s) for one (α, w, k): Eq 3.7 (stop delay), Eq 3.9
    (chamfer escape), Eq 3.10 (resonance, ``inf`` without ω_n), the robot's maximum, their
    minimum ``upper_rad_s`` and its name ``binding``; ``lower_rad_s`` the robot's minimum."""

    delay_rad_s: float
    chamfer_rad_s: float
    resonance_rad_s: float
    robot_rad_s: float
    upper_rad_s: float
    lower_rad_s: float
    binding: str

    @property
    def empty(self) -> bool:
        return self.upper_rad_s < self.lower_rad_s


def omega_limits(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                 k: float) -> OmegaLimits:
    """Eqs 3.7, 3.9, 3.10 (through :func:`~pegvib_opt.search.vibration.frequency_limits`)
    and the robot's ω range for a chamfer (α, w) and ratio k."""
    ph = problem.peg_hole(alpha_rad, chamfer_width_m)
    amp = amplitudes(problem.uncertainty, ph.tolerance_box(), safety_factor=problem.safety_factor)
    lim = frequency_limits(a_m=amp.a_m, b_m=amp.b_m, k=k, delay_s=problem.delay_s,
                           insertion_speed_m_s=problem.cond.insertion_speed_m_s,
                           chamfer_angle_rad=alpha_rad, peg_hole=ph,
                           natural_frequency_rad_s=problem.natural_frequency_rad_s)
    lo, hi = problem.omega_range_rad_s
    upper, binding = (lim.omega_rad_s, lim.binding) if lim.omega_rad_s < hi else (hi, "robot maximum")
    return OmegaLimits(lim.delay_rad_s, lim.chamfer_rad_s, lim.resonance_rad_s, hi, upper, lo,
                       binding)


def search_statistics(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                      omega_rad_s: float, k: float, theta_rad: float) -> EngagementTimeStats:
    """Engagement-time statistics of a hole offset uniform over U for one chamfer and
    path, from the exact first-hit field (cell side Tx / ``resolution_div``)."""
    ph = problem.peg_hole(alpha_rad, chamfer_width_m)
    tol = ph.tolerance_box()
    amp = amplitudes(problem.uncertainty, tol, safety_factor=problem.safety_factor)
    path = LissajousPath(amp.a_m, amp.b_m, omega_rad_s, k, theta_rad)
    # engagement_times: the statistics with the guaranteed worst-case bracket (search helper)
    return engagement_times(path, tol, problem.uncertainty, t_max_s=problem.t_max_s,
                            resolution_m=tol.tx_m / problem.resolution_div)[1]


@dataclass(frozen=True)
class ImpactWorstCase:
    """Worst case over the φ samples (N s, rad) and the values at the nominal φ;
    ``n_invalid`` φ samples where the impact model is not valid (their values excluded;
    a design with any is infeasible); ``n_energy_gain`` of the φ samples whose impact adds
    kinetic energy (invalid, hence also in ``n_invalid``, unless the problem's
    ``cond.allow_energy_gain``); ``allow_energy_gain`` records which friction law was used."""

    worst_Pn_Ns: float
    worst_gamma_rad: float
    phi_at_worst_Pn_rad: float
    phi_at_worst_gamma_rad: float
    Pn_nominal_Ns: float
    gamma_nominal_rad: float
    n_invalid: int
    n_energy_gain: int = 0
    allow_energy_gain: bool = False


def worst_case_impact(problem: CoDesignProblem, alpha_rad: float, q) -> ImpactWorstCase:
    """Pn and γ of the SCARA impact at joint configuration ``q`` (4 values) for every φ
    sample of ``problem`` and at the nominal φ (one batched CasADi evaluation; memoised,
    since a search evaluates many designs sharing one α and placement)."""
    qa = tuple(float(x) for x in _v.finite_array("q", q).reshape(-1))
    if len(qa) != 4:
        raise ParameterError(f"q must have 4 entries (got {len(qa)})")
    return _worst_case_impact(problem, float(alpha_rad), qa)


@lru_cache(maxsize=4096)
def _worst_case_impact(problem: CoDesignProblem, alpha_rad: float, q: tuple) -> ImpactWorstCase:
    m = scara_impact_model()
    c = problem.cond
    phis = np.append(problem.phis, problem.phi_nominal_rad)
    out = m.evaluate_batch(np.asarray(q, float), c.qd, alpha_rad=alpha_rad, phi_rad=phis, e=c.e,
                           mu=c.mu, mu_prime=c.mup, dx_m=c.dx_m, dy_m=c.dy_m,
                           params=dict(zip(m.param_names, c.params.vector(), strict=True)),
                           on_invalid="mask", allow_energy_gain=c.allow_energy_gain)
    ok = out["status"] == 0
    Pn, g = out["Pn"], out["gamma"]
    samp = slice(0, problem.n_phi)
    okk = ok[samp]
    # status 5 = energy gain refused (strict law); energy_gain = gain kept (allowed)
    gain = np.asarray(out["energy_gain"], bool) | (out["status"] == 5)
    law = {"n_energy_gain": int(gain[samp].sum()),
           "allow_energy_gain": c.allow_energy_gain}
    if not okk.any():
        return ImpactWorstCase(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan,
                               problem.n_phi, **law)
    Ps, gs = np.where(okk, Pn[samp], -np.inf), np.where(okk, g[samp], -np.inf)
    i, j = int(np.argmax(Ps)), int(np.argmax(gs))
    return ImpactWorstCase(float(Ps[i]), float(gs[j]), float(phis[i]), float(phis[j]),
                           float(Pn[-1]) if ok[-1] else math.nan,
                           float(g[-1]) if ok[-1] else math.nan, int((~okk).sum()), **law)


@dataclass(frozen=True)
class DesignResult:
    """Every objective and constraint of one design. ``design`` has ω resolved.
    ``constraints`` maps a name (unit in the name) to ``g`` (feasible when ``g ≤
    FEASIBILITY_TOL``); ``violations`` names the violated ones."""

    design: Design
    statistic: str
    chamfer_height_m: float
    tolerance_side_m: float
    a_m: float
    b_m: float
    limits: OmegaLimits
    theta1_rad: float
    theta2_rad: float
    search: EngagementTimeStats
    impact: ImpactWorstCase
    constraints: tuple[tuple[str, float], ...]
    feasible: bool
    violations: tuple[str, ...]

    @property
    def time_objective_s(self) -> float:
        s = self.search
        return {"p95": s.p95_s, "median": s.median_s, "mean": s.mean_s, "worst": s.worst_s}[
            self.statistic]

    @property
    def objectives(self) -> tuple[float, float, float]:
        """(engagement-time statistic s, worst Pn N s, worst γ deg) — all minimised."""
        return (self.time_objective_s, self.impact.worst_Pn_Ns,
                self.impact.worst_gamma_rad / DEG)

    def to_row(self) -> dict:
        """A flat record with units in the names (mm and deg at this edge)."""
        d, s, im, lim = self.design, self.search, self.impact, self.limits
        row = {
            "alpha_deg": d.alpha_rad / DEG, "chamfer_width_mm": d.chamfer_width_m / MM,
            "chamfer_height_mm": self.chamfer_height_m / MM, "omega_rad_s": d.omega_rad_s,
            "k": d.k, "theta_deg": d.theta_rad / DEG, "hole_x_m": d.hole_x_m,
            "hole_y_m": d.hole_y_m, "elbow": d.elbow, "theta4_deg": d.theta4_rad / DEG,
            "theta1_deg": self.theta1_rad / DEG, "theta2_deg": self.theta2_rad / DEG,
            "tolerance_side_mm": self.tolerance_side_m / MM, "a_mm": self.a_m / MM,
            "b_mm": self.b_m / MM,
            "omega_limit_delay_eq3_7_rad_s": lim.delay_rad_s,
            "omega_limit_chamfer_eq3_9_rad_s": lim.chamfer_rad_s,
            "omega_limit_resonance_eq3_10_rad_s": lim.resonance_rad_s,
            "omega_limit_robot_rad_s": lim.robot_rad_s, "omega_upper_rad_s": lim.upper_rad_s,
            "omega_binding": lim.binding,
            "engagement_statistic": self.statistic,
            "p95_engagement_time_s": s.p95_s, "mean_engagement_time_s": s.mean_s,
            "median_engagement_time_s": s.median_s,
            # the guaranteed bracket of the worst case over U (inf above: not bounded)
            "worst_engagement_time_s": s.worst_upper_s,
            "worst_engagement_time_lower_s": s.worst_lower_s,
            "fraction_engaged": s.fraction_engaged, "n_offsets": s.n_points,
            "worst_Pn_Ns": im.worst_Pn_Ns, "worst_gamma_deg": im.worst_gamma_rad / DEG,
            "phi_at_worst_Pn_deg": im.phi_at_worst_Pn_rad / DEG,
            "phi_at_worst_gamma_deg": im.phi_at_worst_gamma_rad / DEG,
            "Pn_at_phi_nominal_Ns": im.Pn_nominal_Ns,
            "gamma_at_phi_nominal_deg": im.gamma_nominal_rad / DEG,
            "n_phi_invalid": im.n_invalid, "n_phi_energy_gain": im.n_energy_gain,
            "friction_law": FRICTION_LAW[im.allow_energy_gain],
        }
        row.update({f"g_{k}": v for k, v in self.constraints})
        row["feasible"] = self.feasible
        row["violations"] = "; ".join(self.violations)
        return row


def _constraints(problem, d, h, lim, search, im, theta2, stat_q):
    a_lo, a_hi = problem.alpha_range_rad
    w_lo, w_hi = problem.chamfer_width_range_m
    x_lo, x_hi = problem.x_range_m
    y_lo, y_hi = problem.y_range_m
    cmax = math.cos(problem.theta2_min_deg * DEG)
    gam = im.worst_gamma_rad if math.isfinite(im.worst_gamma_rad) else math.pi
    return (
        ("omega_over_limit_rel", d.omega_rad_s / lim.upper_rad_s - 1.0),
        ("omega_below_robot_min_rel", 1.0 - d.omega_rad_s / lim.lower_rad_s),
        ("alpha_outside_range_deg", max(a_lo - d.alpha_rad, d.alpha_rad - a_hi) / DEG),
        ("chamfer_width_outside_range_mm",
         max(w_lo - d.chamfer_width_m, d.chamfer_width_m - w_hi) / MM),
        ("chamfer_height_over_max_mm", (h - problem.chamfer_height_max_m) / MM),
        ("gamma_over_escape_deg", (gam - problem.gamma_escape_rad) / DEG),
        ("offsets_not_engaged_fraction", (1.0 - search.fraction_engaged) - (1.0 - stat_q)
         if stat_q < 1.0 else 1.0 - search.fraction_engaged),
        ("theta2_margin_cos", abs(math.cos(theta2)) - cmax),
        ("hole_outside_table_m", max(x_lo - d.hole_x_m, d.hole_x_m - x_hi,
                                     y_lo - d.hole_y_m, d.hole_y_m - y_hi)),
        ("impact_invalid_phi_samples", float(im.n_invalid)),
    )


def evaluate_design(problem: CoDesignProblem, design: Design) -> DesignResult:
    """Evaluate one design: chapter-3 limits and engagement times, chapter-2 worst case
    over φ, every constraint. ``design.omega_rad_s = None`` takes the largest feasible ω
    (``omega_fraction`` × the upper limit); when the ω range is empty that is a
    :class:`ParameterError` naming the limits."""
    if not isinstance(problem, CoDesignProblem):
        raise ParameterError(f"problem must be a CoDesignProblem (got {type(problem).__name__})")
    if not isinstance(design, Design):
        raise ParameterError(f"design must be a Design (got {type(design).__name__})")
    lim = omega_limits(problem, design.alpha_rad, design.chamfer_width_m, design.k)
    if design.omega_rad_s is None:
        if lim.empty:
            raise ParameterError(
                f"infeasible omega range for alpha = {design.alpha_rad / DEG:g} deg, "
                f"w = {design.chamfer_width_m / MM:g} mm, k = {design.k:g}: the upper limit "
                f"{lim.upper_rad_s:.4g} rad/s ({lim.binding}) must be >= the robot minimum "
                f"{lim.lower_rad_s:g} rad/s")
        design = replace(design, omega_rad_s=problem.omega_fraction * lim.upper_rad_s)
    prm = problem.cond.params
    t1, t2 = inverse_kinematics(design.hole_x_m, design.hole_y_m, prm, branch=design.elbow)
    t1, t2 = float(t1), float(t2)
    ph = problem.peg_hole(design.alpha_rad, design.chamfer_width_m)
    tol = ph.tolerance_box()
    amp = amplitudes(problem.uncertainty, tol, safety_factor=problem.safety_factor)
    s = search_statistics(problem, design.alpha_rad, design.chamfer_width_m, design.omega_rad_s,
                          design.k, design.theta_rad)
    im = worst_case_impact(problem, design.alpha_rad, [t1, t2, problem.d3_m, design.theta4_rad])
    cons = _constraints(problem, design, ph.chamfer_height_m, lim, s, im, t2,
                        STATISTICS[problem.statistic])
    viol = tuple(f"{k} = {v:.4g}" for k, v in cons if not v <= FEASIBILITY_TOL)
    return DesignResult(design, problem.statistic, ph.chamfer_height_m, tol.tx_m, amp.a_m,
                        amp.b_m, lim, t1, t2, s, im, cons, not viol, viol)
