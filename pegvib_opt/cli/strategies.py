"""CLI: ``pegvib-opt search-time`` — one evaluation of a search path of any family
under the robot limits (engagement-time figures with brackets, ratio to the lower
bound, the limit report), and ``pegvib-opt study-strategies``.

Options in mm, mm/s, degrees; the library works in SI. ``--json`` prints strict
JSON (no NaN/inf: a figure that is not reached is ``null`` and ``reasons`` says why).
Work is bounded: t_max ≤ 600 s, at most 250,000 cells and the paths' sample budget
(:data:`pegvib_opt.paths.SAMPLE_BUDGET`); larger requests are refused up front.
"""

from __future__ import annotations

import json
import math
from typing import Any

from ._common import add_study_command

_MAX_T_S = 600.0
_MAX_CELLS = 250_000


def _strict(out: dict[str, Any]) -> dict[str, Any]:
    """inf/NaN → None with a reason per key."""
    reasons: dict[str, str] = {}
    clean: dict[str, Any] = {}
    for k, v in out.items():
        if isinstance(v, float) and not math.isfinite(v):
            reasons[k] = ("not reached within t_max_s" if v == math.inf else
                          "unbounded" if v == -math.inf else "undefined")
            clean[k] = None
        else:
            clean[k] = v
    clean["reasons"] = reasons
    return clean


def _design(args):
    from ..errors import ParameterError
    from ..paths import LissajousDesign, RasterDesign, SpiralDesign, WaypointDesign

    mm = 1e-3
    speed = None if args.speed_mm_s is None else args.speed_mm_s * mm
    if args.path == "spiral":
        if args.pitch_mm is None:
            raise ParameterError("--pitch-mm is required for --path spiral")
        return SpiralDesign(args.pitch_mm * mm, speed_m_s=speed, mode=args.mode,
                            overshoot=args.overshoot,
                            start_angle_rad=math.radians(args.start_angle_deg))
    if args.path == "raster":
        if args.spacing_mm is None:
            raise ParameterError("--spacing-mm is required for --path raster")
        return RasterDesign(args.spacing_mm * mm, math.radians(args.orientation_deg),
                            speed_m_s=speed,
                            extend_m=None if args.extend_mm is None else args.extend_mm * mm)
    if args.path == "waypoints":
        if not args.waypoints:
            raise ParameterError("--waypoints CSV is required for --path waypoints")
        return WaypointDesign.from_csv(args.waypoints, speed_m_s=speed)
    if speed is not None:
        raise ParameterError("--speed-mm-s does not apply to --path lissajous (use --omega-rad-s)")
    return LissajousDesign(args.k, math.radians(args.theta_deg), args.omega_rad_s,
                           args.safety_factor)


def _cmd_search_time(args) -> int:
    from .. import _validate as _v
    from ..errors import ParameterError
    from ..geometry import PegHole, ToleranceBox, Uncertainty
    from ..paths import RobotLimits, Scene
    from ..strategies.evaluate import OffsetModel, evaluate_path

    t_max = _v.in_range("--t-max-s", args.t_max_s, 0.0, _MAX_T_S, lo_open=True, unit="s")
    ph = PegHole()
    tol = (ToleranceBox.from_mm(args.tolerance_mm) if args.tolerance_mm is not None
           else ph.tolerance_box())
    unc = Uncertainty.symmetric_mm(args.uncertainty_mm, args.uncertainty_y_mm)
    res = None if args.resolution_mm is None else _v.positive("--resolution-mm",
                                                              args.resolution_mm) * 1e-3
    r_eff = res if res is not None else min(tol.tx_m, tol.ty_m) / 40.0
    cells = math.ceil(unc.width_m / r_eff) * math.ceil(unc.height_m / r_eff)
    if cells > _MAX_CELLS:
        raise ParameterError(f"--resolution-mm gives {cells} cells; must give <= {_MAX_CELLS}")
    limits = RobotLimits.from_peg_hole(
        ph, max_speed_m_s=_v.positive("--max-speed-mm-s", args.max_speed_mm_s) * 1e-3,
        max_accel_m_s2=_v.positive("--max-accel-mm-s2", args.max_accel_mm_s2) * 1e-3,
        max_jerk_m_s3=None if args.max_jerk_mm_s3 is None
        else _v.positive("--max-jerk-mm-s3", args.max_jerk_mm_s3) * 1e-3,
        stop_delay_s=_v.positive("--stop-delay-s", args.stop_delay_s),
        sensor_rate_hz=_v.positive("--sensor-rate-hz", args.sensor_rate_hz),
        insertion_speed_m_s=_v.positive("--insertion-speed-mm-s", args.insertion_speed_mm_s) * 1e-3,
        name="cli")
    scene = Scene(unc, tol, limits)
    path = _design(args).build(scene)
    rep = limits.check(path)
    offsets = (OffsetModel.gaussian_mm(args.gaussian_sigma_mm)
               if args.gaussian_sigma_mm is not None else OffsetModel())
    fig = evaluate_path(path, scene, offsets=offsets, t_max_s=t_max,
                        target_fraction=_v.in_range("--coverage", args.coverage, 0.0, 1.0,
                                                    lo_open=True),
                        resolution_m=res, bracket=not args.no_bracket)
    out: dict[str, Any] = {"path": args.path, "offsets": fig.offsets, "t_max_s": t_max}
    out.update({k: v for k, v in path.describe().items() if k != "family"})
    out.update(rep.to_dict())
    out.update(limits.to_dict())
    out.update(fig.to_dict())
    out["resolution_mm"] = fig.resolution_m * 1e3
    out["chord_error_um"] = fig.chord_error_m * 1e6
    if args.json:
        print(json.dumps(_strict(out), indent=2, allow_nan=False, default=str))
    else:
        width = max(len(k) for k in out)
        for k, v in out.items():
            v = f"{v:.6g}" if isinstance(v, float) else v
            print(f"{k:<{width}}  {v}")
    return 0


def register(sub) -> None:
    """Add ``search-time`` and ``study-strategies`` to the ``pegvib-opt`` parser."""
    p = sub.add_parser("search-time", help="engagement-time figures of one search path "
                       "(lissajous, spiral, raster, waypoints) under robot limits",
                       description="One evaluation of a search path: mean/median/P95/coverage "
                       "times with brackets, ratios to the lower bound, limit report.")
    p.add_argument("--path", choices=["lissajous", "spiral", "raster", "waypoints"],
                   required=True, help="path family")
    p.add_argument("--uncertainty-mm", type=float, default=5.59,
                   help="half-width of U each side of the centre (mm)")
    p.add_argument("--uncertainty-y-mm", type=float, default=None, help="half-height of U (mm)")
    p.add_argument("--tolerance-mm", type=float, default=None,
                   help="side of T (mm); default the Table 3.1 square (3.18 mm)")
    g = p.add_argument_group("family parameters")
    g.add_argument("--speed-mm-s", type=float, default=None,
                   help="cruise speed (spiral, raster, waypoints); default the limits' design speed")
    g.add_argument("--pitch-mm", type=float, default=None, help="spiral pitch (0 < p <= T)")
    g.add_argument("--mode", choices=["linear", "angular"], default="linear",
                   help="spiral: constant linear or constant angular speed")
    g.add_argument("--overshoot", type=float, default=1.0, help="spiral: extra end radius, pitches")
    g.add_argument("--start-angle-deg", type=float, default=0.0, help="spiral rotation (deg)")
    g.add_argument("--spacing-mm", type=float, default=None,
                   help="raster line spacing (0 < d <= footprint width)")
    g.add_argument("--orientation-deg", type=float, default=0.0, help="raster line direction (deg)")
    g.add_argument("--extend-mm", type=float, default=None, help="raster: lines past E (mm)")
    g.add_argument("--waypoints", default=None, help="CSV with columns x_mm, y_mm")
    g.add_argument("--k", type=float, default=1.1, help="Lissajous frequency ratio")
    g.add_argument("--theta-deg", type=float, default=0.0, help="Lissajous phase (deg)")
    g.add_argument("--omega-rad-s", type=float, default=None,
                   help="Lissajous ω (rad/s); default the largest the limits allow")
    g.add_argument("--safety-factor", type=float, default=1.0, help="Lissajous amplitude factor")
    lg = p.add_argument_group("robot limits")
    lg.add_argument("--max-speed-mm-s", type=float, default=100.0)
    lg.add_argument("--max-accel-mm-s2", type=float, default=500.0)
    lg.add_argument("--max-jerk-mm-s3", type=float, default=10000.0)
    lg.add_argument("--stop-delay-s", type=float, default=0.19, help="t_d (s)")
    lg.add_argument("--sensor-rate-hz", type=float, default=25.0)
    lg.add_argument("--insertion-speed-mm-s", type=float, default=50.0, help="v_i (mm/s)")
    og = p.add_argument_group("objective")
    og.add_argument("--t-max-s", type=float, default=30.0, help=f"give up after (s, <= {_MAX_T_S:g})")
    og.add_argument("--coverage", type=float, default=0.999, help="fraction q of U to cover")
    og.add_argument("--resolution-mm", type=float, default=None,
                    help="cell side of the first-hit field (mm); default T/40")
    og.add_argument("--gaussian-sigma-mm", type=float, default=None,
                    help="Gaussian offsets with this σ per axis (mm) instead of uniform")
    og.add_argument("--no-bracket", action="store_true", help="estimates only (3x faster)")
    p.add_argument("--json", action="store_true", help="print strict JSON")
    p.set_defaults(func=_cmd_search_time)

    add_study_command(sub, "study-strategies", main="pegvib_opt.workflows.strategies:main",
                      help="search strategies under robot limits (families x ratios, Optuna, "
                      "bench Monte Carlo, lower bound)",
                      default_config="studies/strategies.toml", default_out="results/strategies")
