"""CLI subcommands of the co-design problem (registered by :mod:`pegvib_opt.cli`).

* ``codesign-eval`` — one design's objectives and constraints (``--json``: strict JSON,
  ``inf``/``nan`` written as ``null`` with a ``<key>_reason`` beside it);
* ``study-codesign`` — the co-design study (Pareto front, grid check, claims table).
"""

from __future__ import annotations

import argparse
import json
import math

from ..errors import ParameterError
from ._common import add_study_command, emit, real


def _strict(row: dict) -> dict:
    """Replace non-finite floats by None and add ``<key>_reason``."""
    out = {}
    for k, v in row.items():
        if isinstance(v, bool) or not isinstance(v, float) or math.isfinite(v):
            out[k] = v.item() if hasattr(v, "item") else v
            continue
        out[k] = None
        out[f"{k}_reason"] = ("not limiting (no natural frequency given)" if "resonance" in k
                              else "not engaged within t_max_s" if "engagement" in k
                              else "infinite" if math.isinf(v) else "undefined (impact model invalid)")
    return out


def _cmd_eval(args) -> int:
    from ..codesign.problem import Design, evaluate_design
    from ..config import load_toml
    from ..workflows.codesign import problem_from_config

    cfg = load_toml(args.config) if args.config else {}
    problem = problem_from_config(cfg)
    if args.statistic:
        problem = problem.replace(statistic=args.statistic)
    for mm, m in (("hole_x_mm", "hole_x_m"), ("hole_y_mm", "hole_y_m")):
        if getattr(args, mm) is not None and getattr(args, m) is not None:
            raise ParameterError(f"give --{mm.replace('_', '-')} or --{m.replace('_', '-')}, "
                                 "not both")
    hx = args.hole_x_m if args.hole_x_mm is None else args.hole_x_mm * 1e-3
    hy = args.hole_y_m if args.hole_y_mm is None else args.hole_y_mm * 1e-3
    if (hx is None) != (hy is None):
        raise ParameterError("give both --hole-x-mm and --hole-y-mm, or neither (then the study "
                             "places the hole)")
    d = Design.from_units(alpha_deg=args.alpha_deg, chamfer_width_mm=args.chamfer_width_mm,
                          omega_rad_s=args.omega_rad_s, k=args.k, theta_deg=args.theta_deg,
                          hole_x_m=0.5 if hx is None else hx, hole_y_m=0.4 if hy is None else hy,
                          elbow=args.elbow, theta4_deg=args.theta4_deg)
    placed = "given"
    if hx is None:
        from dataclasses import replace

        from ..codesign.placement import rest_placement
        from ..codesign.solve import SolverSettings
        from ..codesign.space import evaluate_point
        from ..errors import ModelError

        pl = rest_placement(problem, SolverSettings(), args.alpha_deg)
        if pl is None:
            raise ModelError(f"no valid hole placement for alpha = {args.alpha_deg:g} deg")
        # the study's placement: the rest min-max, turned for this design's table velocities
        r0 = evaluate_point(problem, pl, alpha_deg=args.alpha_deg,
                            chamfer_width_mm=args.chamfer_width_mm, k=args.k,
                            theta_deg=args.theta_deg, omega_rad_s=d.omega_rad_s)
        d = r0.design if r0 is not None else replace(
            d, hole_x_m=pl.hole_x_m, hole_y_m=pl.hole_y_m, elbow=pl.elbow,
            theta4_rad=pl.theta4_rad)
        placed = "min-max placement (rest theta2, turned for the moving hole)"
    r = evaluate_design(problem, d)
    if args.strict and not r.feasible:
        raise ParameterError("design violates " + "; ".join(r.violations))
    row = {**r.to_row(), "placement": placed,
           "objective_columns": ", ".join(problem.objective_columns)}
    # inputs echoed as given (30, not 29.999999999999996 back from radians), lengths in mm
    row.update({"alpha_deg": args.alpha_deg, "chamfer_width_mm": args.chamfer_width_mm,
                "k": args.k, "theta_deg": args.theta_deg})
    if args.theta4_deg is not None and hx is not None:
        row["theta4_deg"] = args.theta4_deg
    row = {("hole_x_mm" if key == "hole_x_m" else "hole_y_mm" if key == "hole_y_m" else key):
           (v * 1e3 if key in ("hole_x_m", "hole_y_m") else v) for key, v in row.items()}
    if hx is not None:
        row["hole_x_mm"], row["hole_y_mm"] = hx * 1e3, hy * 1e3
        if args.hole_x_mm is not None:
            row["hole_x_mm"], row["hole_y_mm"] = args.hole_x_mm, args.hole_y_mm
    if args.json:
        print(json.dumps(_strict(row), indent=2, allow_nan=False))
    else:
        emit(row, False)
    return 0


def register(sub) -> None:
    """Add the co-design subcommands to the pegvib-opt parser."""
    p = sub.add_parser("codesign-eval", help="one co-design: engagement time, worst-case Pn and "
                       "γ over φ, ω limits (Eqs 3.7, 3.9, 3.10), every constraint",
                       description="Evaluate one design of the co-design problem (issue 11).")
    p.add_argument("--alpha-deg", type=real("--alpha-deg", 0, 90, lo_open=True, hi_open=True, unit="deg"), default=45.0, help="chamfer angle α in (0, 90) deg")
    p.add_argument("--chamfer-width-mm", type=real("--chamfer-width-mm", 0, 100, lo_open=True, unit="mm"), default=2.2, help="chamfer width w > 0 (mm); h = w tan α")
    p.add_argument("--omega-rad-s", type=real("--omega-rad-s", 0, 1000, lo_open=True, unit="rad/s"), default=None,
                   help="x frequency ω (rad/s); default: the largest feasible")
    p.add_argument("--k", type=real("--k", 0, 100, lo_open=True), default=1.1, help="frequency ratio k > 0")
    p.add_argument("--theta-deg", type=real("--theta-deg", -360, 360, unit="deg"), default=0.0, help="phase θ (deg)")
    p.add_argument("--hole-x-mm", type=real("--hole-x-mm", -5000, 5000, unit="mm"), default=None,
                   help="hole position x in the robot's base frame (mm); default: IPOPT placement")
    p.add_argument("--hole-y-mm", type=real("--hole-y-mm", -5000, 5000, unit="mm"), default=None,
                   help="hole position y (mm)")
    # the metre spellings of earlier releases, still accepted (not shown)
    p.add_argument("--hole-x-m", type=real("--hole-x-m", -5, 5, unit="m"), default=None,
                   help=argparse.SUPPRESS)
    p.add_argument("--hole-y-m", type=real("--hole-y-m", -5, 5, unit="m"), default=None,
                   help=argparse.SUPPRESS)
    p.add_argument("--elbow", type=int, default=1, choices=(1, -1), help="elbow branch")
    p.add_argument("--theta4-deg", type=real("--theta4-deg", -360, 360, unit="deg"), default=0.0, help="joint-4 angle (deg)")
    p.add_argument("--statistic", choices=("p95", "mean", "median", "worst"), default=None,
                   help="engagement-time objective (default: the study file's)")
    p.add_argument("--config", default=None, help="study TOML for part limits etc. "
                   "(default: the built-in defaults = studies/codesign.toml)")
    p.add_argument("--strict", action="store_true", help="exit 2 if any constraint is violated")
    p.add_argument("--json", action="store_true", help="print strict JSON")
    p.set_defaults(func=_cmd_eval)
    add_study_command(sub, "study-codesign", main="pegvib_opt.workflows.codesign:main",
                      help="co-design of chamfer, vibration and placement: Pareto front, grid "
                           "check, claims table",
                      default_config="studies/codesign.toml", default_out="results/codesign")
