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
1. the guaranteed upper bracket of an engagement-time statistic (``statistic``: P95 by
   default, or mean/median/worst) of a hole offset uniform over U, from the exact
   first-hit field of :func:`~pegvib_opt.search.coverage.first_hit_times` of the box
   shrunk by half a cell (cell side = Tx / ``resolution_div``, the chapter-3 study's
   choice); the estimate at the cell centres is reported beside it (:class:`SearchOutcome`);
2. the worst case of the normal impulse Pn (N s) over the contact location φ and the
   table's velocity at first contact (``moving_hole``; the impact model sees the
   relative velocity, :meth:`~pegvib_opt.impact.model.ImpactModel.relative_qd`);
3. the same worst case of the departure angle γ (deg).
φ runs over ``n_phi`` equally spaced values in [0, 2π); the velocities are the path's
velocity at the first-hit time of every offset of U (:class:`SearchOutcome`), paired with
φ as ``contact_spread_deg`` says (:func:`worst_case_impact`; default: every φ with every
velocity).

Constraints (``g ≤ 0``; a design is feasible when every ``g ≤ FEASIBILITY_TOL``)
-----------------------------------------------------------------------------
* ω ≤ min(Eq 3.7, Eq 3.9, Eq 3.10, robot maximum) and ω ≥ the robot minimum. The strict
  "<" of Eqs 3.9–3.10 is taken as "≤" (the supremum); give ``omega_fraction < 1`` for a
  margin. Eq 3.10 applies by default: ω_n = √(k/m) of the mount (``mount_stiffness_n_m``,
  ``mount_mass_kg``; not in the paper) unless ``natural_frequency_rad_s`` is given;
* part limits: α and w within their ranges, h = w tan α ≤ ``chamfer_height_max_m``;
* the peg must not leave the chamfer: worst-case γ ≤ ``gamma_escape_rad``. Criterion
  (derived here): Eq 3.8 asks that the peg's velocity along the chamfer surface point
  down the slope (v_t ≥ 0); applied to the post-impact velocity, whose angle with the
  surface is γ = atan2(−v_n', v_t') (Eq 2.22), it reads v_t' ≥ 0, i.e. γ ≤ 90°. Above 90°
  the peg rebounds up the slope, towards the chamfer's outer edge. With the hole moving
  γ is the angle of the velocity relative to the chamfer, the same relative velocity as
  the impact; it is stricter than Eq 3.9 (pre-impact v_t ≥ 0), since friction during
  the impact takes along-slope velocity away, and is the test that binds;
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
from dataclasses import dataclass, replace

from ..errors import ParameterError
from ..impact.placement import inverse_kinematics
from ..search.coverage import EngagementTimeStats, _first_hit, _grid  # noqa: F401
from ..search.vibration import amplitudes
from ..units import DEG, MM
from .definition import (
    CONSTRAINT_NAMES,
    FEASIBILITY_TOL,
    FRICTION_LAW,
    STATISTICS,
    CoDesignProblem,
    Design,
    _range,  # noqa: F401
    paper_design,
)
from .impact import (  # noqa: F401
    _PROBE_SPEED_M_S,
    _RESPONSE_OUTPUTS,
    STRONGE_LAW,
    ImpactResponse,
    ImpactWorstCase,
    _impact_direct,
    _impact_response,
    impact_over_velocities,
    worst_case_impact,
)
from .limits import OmegaLimits, omega_limits
from .search_field import (  # noqa: F401
    SearchOutcome,
    _hull_vertices,
    _reduce_contacts,
    _upper_statistic,
    search_outcome,
    search_statistics,
)

# (the private names above, this module's before its split, stay reachable from it)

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
    "ImpactResponse",
    "SearchOutcome",
    "evaluate_design",
    "impact_over_velocities",
    "search_outcome",
    "omega_limits",
    "worst_case_impact",
    "search_statistics",
    "paper_design",
]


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
    time_upper_s: float = math.nan
    fraction_engaged_upper: float = math.nan
    hole_speed_max_m_s: float = 0.0
    n_hole_velocities: int = 1

    @property
    def time_estimate_s(self) -> float:
        """The statistic over the cell centres (the estimate, not guaranteed)."""
        s = self.search
        return {"p95": s.p95_s, "median": s.median_s, "mean": s.mean_s, "worst": s.worst_s}[
            self.statistic]

    @property
    def time_objective_s(self) -> float:
        """The guaranteed upper bracket of the statistic over U (the objective)."""
        return self.time_upper_s

    @property
    def objectives(self) -> tuple[float, float, float]:
        """(upper bracket of the engagement-time statistic s, worst Pn N s, worst γ deg)
        — all minimised."""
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
            f"{self.statistic}_engagement_time_upper_s": self.time_upper_s,
            "fraction_engaged_upper": self.fraction_engaged_upper,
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
            "hole_speed_max_mm_s": self.hole_speed_max_m_s / MM,
            "n_hole_velocities": self.n_hole_velocities,
            "hole_vx_at_worst_Pn_mm_s": im.hole_velocity_at_worst_Pn_m_s[0] / MM,
            "hole_vy_at_worst_Pn_mm_s": im.hole_velocity_at_worst_Pn_m_s[1] / MM,
            "worst_Pn_at_rest_Ns": im.worst_Pn_at_rest_Ns,
            "worst_gamma_at_rest_deg": im.worst_gamma_at_rest_rad / DEG,
            "omega_n_eq3_10_rad_s": lim.resonance_rad_s * 2.0,
            "friction_law": (FRICTION_LAW[im.allow_energy_gain] if im.impact_law == "paper"
                             else STRONGE_LAW),
        }
        row.update({f"g_{k}": v for k, v in self.constraints})
        row["feasible"] = self.feasible
        row["violations"] = "; ".join(self.violations)
        return row


def _constraints(problem, d, h, lim, frac_engaged, im, theta2, stat_q):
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
        ("offsets_not_engaged_fraction", (1.0 - frac_engaged) - (1.0 - stat_q)
         if stat_q < 1.0 else 1.0 - frac_engaged),
        ("theta2_margin_cos", abs(math.cos(theta2)) - cmax),
        ("hole_outside_table_m", max(x_lo - d.hole_x_m, d.hole_x_m - x_hi,
                                     y_lo - d.hole_y_m, d.hole_y_m - y_hi)),
        ("impact_invalid_phi_samples", float(im.n_invalid)),
    )


def evaluate_design(problem: CoDesignProblem, design: Design, *,
                    outcome: SearchOutcome | None = None) -> DesignResult:
    """Evaluate one design: chapter-3 limits and engagement times, chapter-2 worst case
    over φ, every constraint. ``design.omega_rad_s = None`` takes the largest feasible ω
    (``omega_fraction`` × the upper limit); when the ω range is empty that is a
    :class:`ParameterError` naming the limits. ``outcome``: the design's
    :func:`search_outcome` when the caller has it already (it does not depend on the
    placement; ω must be resolved in ``design`` then)."""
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
    so = outcome if outcome is not None else search_outcome(
        problem, design.alpha_rad, design.chamfer_width_m, design.omega_rad_s, design.k,
        design.theta_rad)
    im = worst_case_impact(problem, design.alpha_rad, [t1, t2, problem.d3_m, design.theta4_rad],
                           so.hole_velocities_m_s, so.contact_dirs_rad)
    cons = _constraints(problem, design, ph.chamfer_height_m, lim, so.fraction_engaged_upper,
                        im, t2, STATISTICS[problem.statistic])
    viol = tuple(f"{k} = {v:.4g}" for k, v in cons if not v <= FEASIBILITY_TOL)
    return DesignResult(design, problem.statistic, ph.chamfer_height_m, tol.tx_m, amp.a_m,
                        amp.b_m, lim, t1, t2, so.stats, im, cons, not viol, viol, so.upper_s,
                        so.fraction_engaged_upper, so.hole_speed_max_m_s,
                        len(so.hole_velocities_m_s))
