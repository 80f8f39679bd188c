"""CLI subcommands for the vibration-assisted search (chapter 3).

Options are in mm and degrees, as in the paper; the library works in SI.
"""

from __future__ import annotations

import math

from ._common import add_study_command, emit


def _common(p) -> None:
    p.add_argument("--uncertainty-mm", type=float, default=5.59,
                   help="half-width of the uncertainty box U each side of the centre (mm)")
    p.add_argument("--uncertainty-y-mm", type=float, default=None,
                   help="half-height of U (mm); default: same as --uncertainty-mm")
    p.add_argument("--tolerance-mm", type=float, default=None,
                   help="side of the tolerance box T (mm); default: from the Table 3.1 parts")
    p.add_argument("--safety-factor", type=float, default=1.0,
                   help="amplitude safety factor on Eq 3.3, in [1, 10]")
    p.add_argument("--k", type=float, default=1.1, help="frequency ratio k (> 0)")
    p.add_argument("--json", action="store_true", help="print JSON")


def _setup(args):
    from ..geometry import PegHole, ToleranceBox, Uncertainty
    from ..search.vibration import amplitudes

    tol = (ToleranceBox.from_mm(args.tolerance_mm) if args.tolerance_mm is not None
           else PegHole().tolerance_box())
    unc = Uncertainty.symmetric_mm(args.uncertainty_mm, args.uncertainty_y_mm)
    amp = amplitudes(unc, tol, safety_factor=args.safety_factor)
    return tol, unc, amp


def _cmd_params(args) -> int:
    from ..search.vibration import frequency_limits

    tol, unc, amp = _setup(args)
    lim = frequency_limits(a_m=amp.a_m, b_m=amp.b_m, k=args.k, delay_s=args.delay_s,
                           insertion_speed_m_s=args.insertion_speed_mm_s * 1e-3,
                           chamfer_angle_rad=math.radians(args.chamfer_deg),
                           natural_frequency_rad_s=args.natural_frequency_rad_s)
    emit({
        "tx_mm": tol.tx_m * 1e3, "ty_mm": tol.ty_m * 1e3,
        "a_mm": amp.a_m * 1e3, "b_mm": amp.b_m * 1e3, "k": args.k,
        "omega_delay_rad_s": lim.delay_rad_s, "omega_chamfer_rad_s": lim.chamfer_rad_s,
        "omega_resonance_rad_s": lim.resonance_rad_s, "omega_rad_s": lim.omega_rad_s,
        "binding_limit": lim.binding,
    }, args.json)
    return 0


def _cmd_sweep(args) -> int:
    from ..path import LissajousPath
    from ..search.coverage import coverage_time, engagement_time_stats
    from ..search.sweep import PaperReading, paper_sweep_time

    tol, unc, amp = _setup(args)
    path = LissajousPath(amp.a_m, amp.b_m, args.omega_rad_s, args.k, math.radians(args.theta_deg))
    reading = PaperReading(args.layout, args.boundary)
    out = {"a_mm": amp.a_m * 1e3, "b_mm": amp.b_m * 1e3, "omega_rad_s": args.omega_rad_s,
           "k": args.k, "theta_deg": args.theta_deg, "t_max_s": args.t_max_s}
    if amp.a_m > 0 and amp.b_m > 0 or (amp.a_m == 0 and amp.b_m == 0):
        r = paper_sweep_time(path, tol, t_max_s=args.t_max_s, reading=reading)
        out.update({"paper_reading": reading.label, "paper_sweep_time_s": r.time_s,
                    "paper_covered": r.covered, "paper_n_lines": r.n_lines})
    res = None if args.resolution_mm is None else args.resolution_mm * 1e-3
    c = coverage_time(path, tol, unc, t_max_s=args.t_max_s, target_fraction=args.coverage,
                      resolution_m=res)
    out.update({"coverage_target": c.target_fraction, "coverage_time_s": c.estimate_s,
                "coverage_time_lower_s": c.time_lower_s, "coverage_time_upper_s": c.time_s,
                "coverage_fraction_at_t_max": c.fraction_at_t_max,
                "resolution_mm": c.resolution_m * 1e3})
    s = engagement_time_stats(path, tol, unc, t_max_s=args.t_max_s, resolution_m=res)
    out.update({"engagement_mean_s": s.mean_s, "engagement_median_s": s.median_s,
                "engagement_p95_s": s.p95_s, "engagement_worst_s": s.worst_s,
                "engagement_fraction": s.fraction_engaged})
    emit(out, args.json)
    return 0


def register(sub) -> None:
    """Add this area's subcommands to the ``pegvib-opt`` parser."""
    p = sub.add_parser("vibration-params", help="amplitudes (Eq 3.3) and frequency limits "
                       "(Eqs 3.7-3.11)", description="Vibration amplitudes and frequency.")
    _common(p)
    p.add_argument("--delay-s", type=float, default=0.19, help="stop delay t_d (s)")
    p.add_argument("--insertion-speed-mm-s", type=float, default=50.0,
                   help="insertion speed v_i (mm/s)")
    p.add_argument("--chamfer-deg", type=float, default=45.0, help="chamfer angle α (deg)")
    p.add_argument("--natural-frequency-rad-s", type=float, default=None,
                   help="first natural frequency ω_n (rad/s); omit if unknown")
    p.set_defaults(func=_cmd_params)

    p = sub.add_parser("sweep-time", help="sweep time of one Lissajous search (paper and "
                       "exact criteria) and its engagement-time distribution",
                       description="One sweep-time evaluation.")
    _common(p)
    p.add_argument("--omega-rad-s", type=float, default=4.0, help="x frequency ω (rad/s)")
    p.add_argument("--theta-deg", type=float, default=0.0, help="phase θ (deg)")
    p.add_argument("--t-max-s", type=float, default=60.0, help="give up after this time (s)")
    p.add_argument("--layout", choices=["centered", "aligned"], default="centered",
                   help="reading of the paper's line layout")
    p.add_argument("--boundary", choices=["uncertainty", "path"], default="uncertainty",
                   help="reading of the paper's boundary values")
    p.add_argument("--coverage", type=float, default=0.999,
                   help="exact criterion: fraction of U to cover, in (0, 1]")
    p.add_argument("--resolution-mm", type=float, default=None,
                   help="exact criterion cell size (mm); default min(Tx, Ty)/40")
    p.set_defaults(func=_cmd_sweep)

    add_study_command(sub, "study-frequency-ratio",
                      main="pegvib_opt.workflows.frequency_ratio:main",
                      help="chapter-3 study (Figs 3.8-3.13, Optuna, reproduction table)",
                      default_config="studies/frequency_ratio.toml",
                      default_out="results/frequency_ratio")
