"""CLI subcommands for the vibration-assisted search (chapter 3).

Options are in mm and degrees, as in the paper; the library works in SI. Every
option goes through :mod:`pegvib_opt._validate`; a ``sweep-time`` request whose
work (crossing events, coverage cells) exceeds the stated budget is refused up
front with the estimate.
"""

from __future__ import annotations

import math

from ._common import add_study_command, emit, real, refuse_budget

#: budget of ``sweep-time``: line-crossing events of the paper criterion
MAX_CROSSING_EVENTS = 2_000_000
#: budget of ``sweep-time``: cells of the exact criterion, and cells × path periods
MAX_CELLS = 4_000_000
MAX_CELL_PERIODS = 2e8


def _common(p) -> None:
    p.add_argument("--uncertainty-mm", type=real("uncertainty-mm", 1e-6, 1000,
                                                 unit="mm"), default=5.59,
                   help="half-width of the uncertainty box U each side of the centre (mm)")
    p.add_argument("--uncertainty-y-mm", type=real("uncertainty-y-mm", 1e-6, 1000,
                                                   unit="mm"), default=None,
                   help="half-height of U (mm); default: same as --uncertainty-mm")
    p.add_argument("--tolerance-mm", type=real("tolerance-mm", 1e-6, 100, unit="mm"),
                   default=None,
                   help="side of the tolerance box T (mm); default: from the Table 3.1 parts")
    p.add_argument("--safety-factor", type=real("safety-factor", 1, 10), default=1.0,
                   help="amplitude safety factor on Eq 3.3")
    p.add_argument("--k", type=real("k", 1e-3, 10), default=1.1,
                   help="frequency ratio k")
    p.add_argument("--json", action="store_true", help="print strict JSON")


def _setup(args):
    from ..geometry import PegHole, ToleranceBox, Uncertainty
    from ..search.vibration import amplitudes

    tol = (ToleranceBox.from_mm(args.tolerance_mm) if args.tolerance_mm is not None
           else PegHole().tolerance_box())
    unc = Uncertainty.symmetric_mm(args.uncertainty_mm, args.uncertainty_y_mm)
    amp = amplitudes(unc, tol, safety_factor=args.safety_factor)
    return tol, unc, amp


_NO_AMPLITUDE = ("no bound: U fits inside T along {axis} (amplitude 0), so no vibration "
                 "is needed along it")


def _cmd_params(args) -> int:
    from ..geometry import Chamfer
    from ..search.vibration import frequency_limits

    tol, unc, amp = _setup(args)
    lim = frequency_limits(a_m=amp.a_m, b_m=amp.b_m, k=args.k, delay_s=args.delay_s,
                           insertion_speed_m_s=args.insertion_speed_mm_s * 1e-3,
                           chamfer=Chamfer.from_angle(math.radians(args.chamfer_deg)),
                           natural_frequency_rad_s=args.natural_frequency_rad_s)
    axis = "x and y" if amp.a_m == 0 and amp.b_m == 0 else "x" if amp.a_m == 0 else "y"
    no_amp = _NO_AMPLITUDE.format(axis=axis)
    reasons = {"omega_delay_rad_s": no_amp, "omega_chamfer_rad_s": no_amp,
               "omega_resonance_rad_s": "no bound: --natural-frequency-rad-s not given",
               "omega_rad_s": "every limit is unbounded: " + no_amp}
    out = {
        "tx_mm": tol.tx_m * 1e3, "ty_mm": tol.ty_m * 1e3,
        "a_mm": amp.a_m * 1e3, "b_mm": amp.b_m * 1e3, "k": args.k,
        "omega_delay_rad_s": lim.delay_rad_s, "omega_chamfer_rad_s": lim.chamfer_rad_s,
        "omega_resonance_rad_s": lim.resonance_rad_s, "omega_rad_s": lim.omega_rad_s,
        "binding_limit": lim.binding if math.isfinite(lim.omega_rad_s) else None,
    }
    emit(out, args.json, reasons)
    return 0


def sweep_budget(tol, unc, amp, *, omega_rad_s: float, k: float, t_max_s: float,
                 resolution_m: float | None) -> dict[str, float]:
    """Work estimate of one ``sweep-time`` request (refused over budget).

    Crossing events: each line of the paper criterion is crossed twice per period
    of its coordinate; lines ≈ 2A/Tx + 3 (x) and 2B/Ty + 3 (y). Cells: U cut at
    ``resolution_m`` (default min(Tx, Ty)/40); the exact criterion visits each cell
    about once per path period."""
    periods = omega_rad_s * max(1.0, k) * t_max_s / (2 * math.pi) + 2
    lines = 2 * amp.a_m / tol.tx_m + 2 * amp.b_m / tol.ty_m + 6
    res = resolution_m if resolution_m is not None else min(tol.tx_m, tol.ty_m) / 40.0
    cells = math.ceil(2 * unc.ux2_m / res) * math.ceil(2 * unc.uy2_m / res)
    return {"events": 2 * lines * periods, "cells": cells, "cell_periods": cells * periods}


def _check_sweep_budget(est: dict[str, float]) -> None:
    hint = "reduce --uncertainty-mm, --omega-rad-s or --t-max-s, or coarsen --resolution-mm"
    refuse_budget("line-crossing events of the paper criterion", est["events"],
                  MAX_CROSSING_EVENTS, hint)
    refuse_budget("cells of the exact criterion", est["cells"], MAX_CELLS, hint)
    refuse_budget("cells × path periods of the exact criterion", est["cell_periods"],
                  MAX_CELL_PERIODS, hint)


def _cmd_sweep(args) -> int:
    from ..paths.trajectories import LissajousPath
    from ..search.coverage import coverage_time, engagement_time_stats
    from ..search.sweep import PaperReading, paper_sweep_time

    tol, unc, amp = _setup(args)
    res = None if args.resolution_mm is None else args.resolution_mm * 1e-3
    _check_sweep_budget(sweep_budget(tol, unc, amp, omega_rad_s=args.omega_rad_s, k=args.k,
                                     t_max_s=args.t_max_s, resolution_m=res))
    path = LissajousPath(amp.a_m, amp.b_m, args.omega_rad_s, args.k, math.radians(args.theta_deg))
    reading = PaperReading(args.layout, args.boundary)
    out = {"a_mm": amp.a_m * 1e3, "b_mm": amp.b_m * 1e3, "omega_rad_s": args.omega_rad_s,
           "k": args.k, "theta_deg": args.theta_deg, "t_max_s": args.t_max_s}
    not_cov = f"not covered within t_max_s = {args.t_max_s:g} s"
    reasons = {"paper_sweep_time_s": not_cov, "coverage_time_s": not_cov,
               "coverage_time_upper_s": not_cov + " (no guaranteed upper bound)",
               "coverage_time_lower_s": not_cov,
               "engagement_mean_s": "some cells are never engaged within t_max_s",
               "engagement_median_s": "fewer than half the cells are engaged within t_max_s",
               "engagement_p95_s": "fewer than 95 % of the cells are engaged within t_max_s",
               "engagement_worst_s": "some cells are never engaged within t_max_s"}
    if amp.a_m > 0 and amp.b_m > 0 or (amp.a_m == 0 and amp.b_m == 0):
        r = paper_sweep_time(path, tol, t_max_s=args.t_max_s, reading=reading)
        out.update({"paper_reading": reading.label, "paper_sweep_time_s": r.time_s,
                    "paper_covered": r.covered, "paper_n_lines": r.n_lines})
    c = coverage_time(path, tol, unc, t_max_s=args.t_max_s, target_fraction=args.coverage,
                      resolution_m=res)
    out.update({"coverage_target": c.target_fraction, "coverage_time_s": c.estimate_s,
                "coverage_time_lower_s": c.time_lower_s, "coverage_time_upper_s": c.time_s,
                "coverage_fraction_at_t_max": c.fraction_at_t_max,
                "coverage_status": c.status, "coverage_precision_met": c.precision_met,
                "coverage_rtol": c.rtol, "resolution_mm": c.resolution_m * 1e3})
    if c.covered is not True:  # not covered, or undecided within the work budget
        for key in ("coverage_time_s", "coverage_time_upper_s"):
            reasons[key] = c.reason
    s = engagement_time_stats(path, tol, unc, t_max_s=args.t_max_s, resolution_m=res)
    reasons["engagement_worst_s"] = s.worst_reason  # worst_s: guaranteed upper bound
    out.update({"engagement_mean_s": s.mean_s, "engagement_median_s": s.median_s,
                "engagement_p95_s": s.p95_s, "engagement_worst_s": s.worst_s,
                "engagement_fraction": s.fraction_engaged})
    emit(out, args.json, reasons)
    return 0


def register(sub) -> None:
    """Add this area's subcommands to the ``pegvib-opt`` parser."""
    p = sub.add_parser("vibration-params", help="amplitudes (Eq 3.3) and frequency limits "
                       "(Eqs 3.7-3.11)", description="Vibration amplitudes and frequency.")
    _common(p)
    p.add_argument("--delay-s", type=real("delay-s", 1e-6, 10, unit="s"),
                   default=0.19, help="stop delay t_d (s)")
    p.add_argument("--insertion-speed-mm-s", type=real("insertion-speed-mm-s", 1e-6, 1000, unit="mm/s"),
                   default=50.0, help="insertion speed v_i (mm/s)")
    p.add_argument("--chamfer-deg", type=real("chamfer-deg", 1e-6, 90, hi_open=True,
                                              unit="deg"),
                   default=45.0, help="chamfer angle α (deg)")
    p.add_argument("--natural-frequency-rad-s", type=real("natural-frequency-rad-s", 1e-6, 1e6, unit="rad/s"),
                   default=None, help="first natural frequency ω_n (rad/s); omit if unknown")
    p.set_defaults(func=_cmd_params)

    p = sub.add_parser("sweep-time", help="sweep time of one Lissajous search (paper and "
                       "exact criteria) and its engagement-time distribution",
                       description="One sweep-time evaluation. Requests over the work budget "
                       f"({MAX_CROSSING_EVENTS:.0e} crossing events, {MAX_CELLS:.0e} cells, "
                       f"{MAX_CELL_PERIODS:.0e} cell-periods) are refused up front.")
    _common(p)
    p.add_argument("--omega-rad-s", type=real("omega-rad-s", 1e-6, 1000,
                                              unit="rad/s"),
                   default=4.0, help="x frequency ω (rad/s)")
    p.add_argument("--theta-deg", type=real("theta-deg", -360, 360, unit="deg"), default=0.0,
                   help="phase θ (deg)")
    p.add_argument("--t-max-s", type=real("t-max-s", 1e-3, 3600, unit="s"),
                   default=60.0, help="give up after this time (s)")
    p.add_argument("--layout", choices=["centered", "aligned"], default="centered",
                   help="reading of the paper's line layout")
    p.add_argument("--boundary", choices=["uncertainty", "path"], default="uncertainty",
                   help="reading of the paper's boundary values")
    p.add_argument("--coverage", type=real("coverage", 0, 1, lo_open=True), default=0.999,
                   help="exact criterion: fraction of U to cover")
    p.add_argument("--resolution-mm", type=real("resolution-mm", 1e-6, 100,
                                                unit="mm"), default=None,
                   help="exact criterion cell size (mm); default min(Tx, Ty)/40")
    p.set_defaults(func=_cmd_sweep)

    add_study_command(sub, "study-frequency-ratio",
                      main="pegvib_opt.workflows.frequency_ratio:main",
                      help="chapter-3 study (Figs 3.8-3.13, Optuna, reproduction table)",
                      default_out="results/frequency_ratio")
