"""Bench parameters and results (SI units inside)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import PegHole
from ..units import MM as _MM
from .mount import (
    DEFAULT_COMPLIANCE,
    DEFAULT_CONTACT_STIFFNESS_N_M,
    _rim_compliance,
    check_compliance,
)
from .protocol import TrialEvent
from .surface import Surface

__all__ = ["BenchParams", "TrialResult", "ContactForceRecord", "STOP_RULES", "CONTACT_MODELS",
           "STEP_CONTROLS"]

#: Contact models of the bench (see :class:`BenchParams`).
CONTACT_MODELS = ("sampled", "converged")
#: Substep rules of the converged contact model (see :class:`BenchParams`).
STEP_CONTROLS = ("events", "events_move", "move")
#: Robot protections a trial can end on (see :class:`BenchParams`).
STOP_RULES = ("both", "paper", "force_limit")


@dataclass(frozen=True, eq=False)
class BenchParams:
    """Everything the bench needs (SI). Defaults are the paper's where it gives them
    (Table 3.1, t_d = 0.19 s, 25 Hz, 280 N / ~5 s, 50 mm/s) and otherwise stated:

    ``friction_coefficient`` 0.2 (the paper's μ of chapter 2); ``peg_tilt_rad``
    (0, 1.75e-3): a 0.1° initial angular error of the peg about y;
    ``force_noise_n`` 1 N and ``moment_noise_nm`` 0.02 N·m per sample (a strain-gauge
    wrist sensor of the period with robot vibration; the controller's zero-force
    threshold of 5 N is 5σ); ``dt_max_s`` 20 ms physics step while only the table
    moves (at most 0.5 mm per step: the contact solve is exact at each step and the
    stop delay is resolved to 1/8 of a step), up to eight times finer while the robot
    moves in z (z steps ≤ 0.1 mm, so the insertion follows the chamfer).

    Robot limits (what a real cell does instead of crushing the part):
    ``force_limit_n`` 500 N, a protective stop as soon as the contact force exceeds
    it (during the search: ``shutdown``; during the insertion: ``false_insert``, the
    peg hit the surface); ``depth_limit_m`` 1 mm, the lowest search height below the
    nominal surface the robot accepts (deeper targets are clamped and logged);
    ``insertion_overtravel_m`` 1 mm: the Step-10 insertion moves the robot down by
    the chamfer height plus this. ``local_compliance_m_per_n`` 1e-9 m/N: per-point
    contact compliance that makes several simultaneous contacts well-posed (2e-4 of
    the series compliance; 0.1 µm at 100 N).

    ``contact_model``: ``"sampled"`` (default, :mod:`.contact_kernel`): the face's rim
    sampled at ``n_rim_points`` (64) points, each instant an exact LCP
    linearised about the previous one, friction along the table velocity; fast.
    ``"converged"`` (:mod:`.contact_step`): analytic contact points, the solve iterated
    to a tolerance, Coulomb friction with stick–slip on the actual slip (also during
    vertical moves), steps subdivided at contact events (``step_control``); it is the
    reference the sampled model is checked against (``convergence.csv``), and still
    10–25× slower per trial.

    Contact of the converged model (issue 19): ``edge_radius_m`` 0.1 mm, the fillet
    where the top surface meets the chamfer (a machined edge is never sharp; it makes
    the contact normal continuous across the lip); ``n_rim_brackets`` 16 coarse rim
    angles that bracket the rim's gap minima (the minima themselves are located to
    1e-6 rad, so results do not depend on this count; the coarse points also carry
    the load when the face sits flat); ``contact_tol_m`` 1e-8 m, the contact solve's
    tolerance (face-point motion between iterations and friction fixed point);
    ``step_control`` how the converged model subdivides a physics step (down to 1/64
    of it): ``"events"`` (default) at contact events only — the contact signature (the
    support surfaces touched: top, fillet, cone, none; and how many located rim/arc
    minima carry load) differs between the start and the end of a step, i.e. a lip
    crossing, a change of surface, a contact made or lost — located to 1/64 of the
    step; ``"events_move"`` also bounds the face's move by ``max_step_move_m`` (20 µm)
    off the flat top (fillet, cone); ``"move"`` (the rule before issue 19's speed-up)
    bounds it everywhere, which subdivides every step of a stick phase on the plate
    (the mount's deflection follows the table) for nothing. A controller carries the
    substep from step to step and sizes it from the last solve's face move.

    ``stop_rule`` — which robot protection ends a trial (issue 19; both are checked at
    every physics step, and the instant the force limit is crossed is located inside
    the step, so the reported force is the limit, not where the step ended):

    * ``"paper"``: the paper's rule only — "The Adept-One robot will shut down in a
      few seconds (around 5 seconds) to protect the robot from damage if the force at
      the end-effecter of the robot is greater than 280 Newtons" (Problem 1, 4.2):
      shutdown once |f| has stayed above ``shutdown_force_n`` for ``shutdown_hold_s``.
    * ``"force_limit"``: only an instant protective stop above ``force_limit_n``
      (500 N). The paper gives no such limit; it is the bench's stand-in for a real
      cell's hard force/current limit, without which a false insertion would press on
      for 5 s at any force.
    * ``"both"`` (default): whichever comes first.
    """

    peg_hole: PegHole = field(default_factory=PegHole)
    surface: Surface = field(default_factory=Surface)
    compliance: np.ndarray = field(default_factory=lambda: DEFAULT_COMPLIANCE)
    contact_stiffness_n_m: float = DEFAULT_CONTACT_STIFFNESS_N_M
    friction_coefficient: float = 0.2
    peg_tilt_rad: tuple[float, float] = (0.0, 1.75e-3)
    stop_delay_s: float = 0.19
    sample_rate_hz: float = 25.0
    force_noise_n: float = 1.0
    moment_noise_nm: float = 0.02
    shutdown_force_n: float = 280.0
    shutdown_hold_s: float = 5.0
    z_speed_m_s: float = 0.05
    dt_max_s: float = 2e-2
    friction_smoothing_m_s: float = 1e-3
    n_rim_points: int = 64
    contact_model: str = "sampled"
    n_rim_brackets: int = 16
    force_limit_n: float = 500.0
    depth_limit_m: float = 1.0e-3
    insertion_overtravel_m: float = 1.0e-3
    local_compliance_m_per_n: float = 1e-9
    stop_rule: str = "both"
    edge_radius_m: float = 0.1e-3
    contact_tol_m: float = 1e-8
    max_step_move_m: float = 2e-5
    step_control: str = "events"

    def __post_init__(self) -> None:
        if not isinstance(self.peg_hole, PegHole):
            raise ParameterError("peg_hole must be a PegHole")
        if not isinstance(self.surface, Surface):
            raise ParameterError("surface must be a Surface")
        object.__setattr__(self, "compliance", check_compliance("compliance", self.compliance))
        object.__setattr__(self, "contact_stiffness_n_m",
                           _v.positive("contact_stiffness_n_m", self.contact_stiffness_n_m))
        object.__setattr__(self, "friction_coefficient",
                           _v.in_range("friction_coefficient", self.friction_coefficient, 0.0, 2.0))
        tilt = tuple(_v.in_range("peg_tilt_rad", x, -0.1, 0.1, unit="rad")
                     for x in self.peg_tilt_rad)
        if len(tilt) != 2:
            raise ParameterError("peg_tilt_rad must be (about x, about y)")
        object.__setattr__(self, "peg_tilt_rad", tilt)
        object.__setattr__(self, "stop_delay_s", _v.nonnegative("stop_delay_s", self.stop_delay_s))
        object.__setattr__(self, "sample_rate_hz", _v.positive("sample_rate_hz", self.sample_rate_hz))
        for name in ("force_noise_n", "moment_noise_nm"):
            object.__setattr__(self, name, _v.nonnegative(name, getattr(self, name)))
        for name in ("shutdown_force_n", "shutdown_hold_s", "z_speed_m_s",
                     "friction_smoothing_m_s", "force_limit_n", "depth_limit_m",
                     "insertion_overtravel_m", "local_compliance_m_per_n"):
            object.__setattr__(self, name, _v.positive(name, getattr(self, name)))
        object.__setattr__(self, "dt_max_s",
                           _v.in_range("dt_max_s", self.dt_max_s, 0.0, 0.02, lo_open=True,
                                       unit="s"))
        if self.contact_model not in CONTACT_MODELS:
            raise ParameterError(f"contact_model must be one of {', '.join(CONTACT_MODELS)} "
                                 f"(got {self.contact_model!r})")
        if _v.positive_int("n_rim_brackets", self.n_rim_brackets) < 8:
            raise ParameterError(f"n_rim_brackets must be >= 8 (got {self.n_rim_brackets})")
        if self.step_control not in STEP_CONTROLS:
            raise ParameterError(f"step_control must be one of {', '.join(STEP_CONTROLS)} "
                                 f"(got {self.step_control!r})")
        if self.stop_rule not in STOP_RULES:
            raise ParameterError(f"stop_rule must be one of {', '.join(STOP_RULES)} "
                                 f"(got {self.stop_rule!r})")
        n = _v.positive_int("n_rim_points", self.n_rim_points)
        if n < 16:
            raise ParameterError(f"n_rim_points must be >= 16 (got {n})")
        object.__setattr__(self, "edge_radius_m", _v.in_range(
            "edge_radius_m", self.edge_radius_m, 0.0, 0.5e-3, unit="m"))
        object.__setattr__(self, "contact_tol_m", _v.in_range(
            "contact_tol_m", self.contact_tol_m, 0.0, 1e-6, lo_open=True, unit="m"))
        object.__setattr__(self, "max_step_move_m", _v.in_range(
            "max_step_move_m", self.max_step_move_m, 0.0, 1e-3, lo_open=True, unit="m"))

    @property
    def sample_period_s(self) -> float:
        return 1.0 / self.sample_rate_hz

    @property
    def rim_stiffness_n_m(self) -> float:
        """Force per depth at a rim contact: 1/(1/k_c + c33 + r² c44) (≈ 42 N per 0.1 mm)."""
        r = self.peg_hole.peg_radius_m
        return 1.0 / (1.0 / self.contact_stiffness_n_m + _rim_compliance(self.compliance, r))

    @property
    def effective_compliance_m_per_n(self) -> float:
        """The series compliance a press test into the flat surface measures at a rim
        contact: 1/k_c + c33 + r² c44 (the paper's 0.1 mm / 42 N)."""
        return 1.0 / self.rim_stiffness_n_m

    @property
    def capture_radius_m(self) -> float:
        """w + cR: the largest tip offset with the bottom face inside the chamfer mouth
        (the old circle rule, kept as a comparison)."""
        return self.peg_hole.chamfer_width_m + self.peg_hole.clearance_m

    def replace(self, **changes) -> BenchParams:
        kw = {f: getattr(self, f) for f in self.__dataclass_fields__}
        kw.update(changes)
        return BenchParams(**kw)


@dataclass(frozen=True, eq=False)
class TrialResult:
    """One simulated trial. Times in s, forces N, lengths m.

    ``outcome``: "engaged" (the Step-10 insertion brought the peg's bottom into the
    bore), "false_insert" (the insertion did not: the peg hit the surface, i.e. the
    force limit, or the robot reached its insertion depth without entering),
    "shutdown" (during the search: above the force limit, or above the shutdown force
    for the hold time) or "timeout". ``engaged_by_circle_rule``: the old rule at the
    commit (|e| ≤ w + c), None without a commit; ``shutdown_cause`` "force_limit" /
    "force_hold" / ""; ``fz_after_lift_n`` the sensed f_z when the table starts after
    the first Step-4 lift (NaN if none); ``n_depth_limited`` targets clamped at the
    robot's depth limit; ``max_contact_residual_m`` the largest LCP residual.
    ``search_time_s``: table clock at the last stop command (the table's moving time
    up to the detection that ended the search, paper's "search time");
    ``table_time_s``: total table moving time including stop delays;
    ``engagement_time_s``: bench time from the first sample to Step 10.
    Ground-truth diagnosis of every zero-force stop: ``n_lost_contact_outside`` the
    peg was *not* inside the mouth when the controller saw zero force (Problem 1);
    ``n_overshoots`` it was inside but the table carried it out during the stop
    delay t_d. ``n_false_detections`` counts the controller's own Step-9 rejections.
    ``samples``: (t, fx, fy, fz, mx, my, mz) sensor samples as an (n, 7) array;
    ``trace``: ground truth per physics step, columns ``TRACE_COLUMNS``;
    ``events``: (t, note) pairs for people; ``event_log``: the same entries with the
    :class:`~.protocol.Event` members they carry (count these, never the notes).
    """

    outcome: str
    offset_m: tuple[float, float]
    search_time_s: float
    table_time_s: float
    engagement_time_s: float
    n_search_movements: int
    n_false_detections: int
    n_lost_contact_outside: int
    n_overshoots: int
    first_contact_fz_n: float
    peak_force_n: float
    peak_sensor_fz_n: float
    max_lateral_deflection_m: float
    max_tilt_rad: float
    final_offset_m: float
    samples: np.ndarray = field(repr=False)
    trace: np.ndarray = field(repr=False)
    events: tuple[tuple[float, str], ...] = field(repr=False, default=())
    event_log: tuple[TrialEvent, ...] = field(repr=False, default=())
    engaged_by_circle_rule: bool | None = None
    shutdown_cause: str = ""
    fz_after_lift_n: float = math.nan
    n_depth_limited: int = 0
    max_contact_residual_m: float = 0.0
    peak_search_fz_n: float = 0.0
    friction_work_j: float = 0.0
    max_step_friction_work_j: float = 0.0
    n_unconverged_steps: int = 0
    n_physics_steps: int = 0

    TRACE_COLUMNS = ("t_s", "tau_s", "ex_m", "ey_m", "z_m", "fx_n", "fy_n", "fz_n",
                     "mx_Nm", "my_Nm", "mz_Nm", "tilt_rad")

    @property
    def success(self) -> bool:
        return self.outcome == "engaged"

    def summary(self) -> dict:
        return {
            "outcome": self.outcome, "success": self.success,
            "offset_x_mm": self.offset_m[0] / _MM, "offset_y_mm": self.offset_m[1] / _MM,
            "search_time_s": self.search_time_s, "table_time_s": self.table_time_s,
            "engagement_time_s": self.engagement_time_s,
            "n_search_movements": self.n_search_movements,
            "n_false_detections": self.n_false_detections,
            "n_lost_contact_outside": self.n_lost_contact_outside,
            "n_overshoots": self.n_overshoots,
            "first_contact_fz_n": self.first_contact_fz_n,
            "peak_force_n": self.peak_force_n, "peak_sensor_fz_n": self.peak_sensor_fz_n,
            "max_lateral_deflection_mm": self.max_lateral_deflection_m / _MM,
            "max_tilt_deg": math.degrees(self.max_tilt_rad),
            "final_offset_mm": self.final_offset_m / _MM,
            "circle_rule_engaged": (math.nan if self.engaged_by_circle_rule is None
                                    else self.engaged_by_circle_rule),
            "shutdown_cause": self.shutdown_cause,
            "fz_after_lift_n": self.fz_after_lift_n,
            "n_depth_limited": self.n_depth_limited,
            "peak_search_fz_n": self.peak_search_fz_n,
            "friction_work_j": self.friction_work_j,
            "max_step_friction_work_j": self.max_step_friction_work_j,
            "n_unconverged_steps": self.n_unconverged_steps,
        }


@dataclass(frozen=True, eq=False)
class ContactForceRecord:
    """Open-loop contact-force experiment (Figs 4.13–4.18): sensor samples
    (t, fx, fy, fz, mx, my, mz), the noise-free f_z at the same sample times, and
    peak-to-valley values (N)."""

    samples: np.ndarray = field(repr=False)
    true_fz_n: np.ndarray = field(repr=False)
    ptv_fz_n: float
    ptv_true_fz_n: float
    ptv_fx_n: float
    ptv_fy_n: float
    lost_contact: bool

