"""CLI: ``pegvib-opt search-time`` — one evaluation of a search path of any family
under the robot limits (engagement-time figures with brackets, ratio to the lower
bound, the limit report), and ``pegvib-opt study-strategies``.

Options in mm, mm/s, degrees; the library works in SI. ``--json`` prints strict
JSON (no NaN/inf: a figure that is not reached is ``null`` with ``<key>_reason`` beside
it, the layout of every other command).
Work is bounded: t_max ≤ 600 s, at most 250,000 cells and the paths' sample budget
(:data:`pegvib_opt.paths.SAMPLE_BUDGET`); larger requests are refused up front.
"""

from __future__ import annotations

import math
from typing import Any

from .._args import PATH_FAMILIES
from ._common import add_study_command, emit, real

_MAX_T_S = 600.0
_MAX_CELLS = 250_000


def _reasons(out: dict[str, Any]) -> dict[str, str]:
    """Why a figure is missing: ``inf`` = not reached within t_max_s (a path that ends
    has no finite duration only if it is periodic)."""
    r: dict[str, str] = {}
    for k, v in out.items():
        if isinstance(v, float) and v == math.inf:
            r[k] = ("periodic path: it never ends" if k == "duration_s"
                    else "not reached within t_max_s")
    return r


_OPTION_OF = {"pitch_m": "--pitch-mm", "spacing_m": "--spacing-mm", "speed_m_s": "--speed-mm-s",
              "extend_m": "--extend-mm"}
"""The SI parameter of a path family behind each mm option of ``search-time``."""


def in_option_units(exc: Exception) -> str:
    """A path family's error message (SI: m, m/s) in the units of the command line's
    options (mm, mm/s): ``pitch_m must be <= 0.00318 m (got 0.05)`` becomes
    ``--pitch-mm must be <= 3.18 mm (got 50)``."""
    import re

    msg = str(exc)
    for name, opt in _OPTION_OF.items():
        if msg.startswith(name + " "):
            msg = opt + msg[len(name):]
            msg = re.sub(r"(?<![\w.])(-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?) m(/s)?\b",
                         lambda m: f"{float(m.group(1)) * 1e3:.6g} mm{m.group(2) or ''}", msg)
            msg = re.sub(r"(?<![\w.])(-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?) rad\b",
                         lambda m: f"{math.degrees(float(m.group(1))):.6g} deg", msg)
            msg = re.sub(r"\(got (-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)\)",
                         lambda m: f"(got {float(m.group(1)) * 1e3:.6g})", msg)
            break
    return msg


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
        raise ParameterError(f"--resolution-mm gives {cells} cells of U; the work budget is "
                             f"{_MAX_CELLS} cells (a coarser --resolution-mm or a smaller U)")
    limits = RobotLimits.from_peg_hole(
        ph, max_speed_m_s=_v.positive("--max-speed-mm-s", args.max_speed_mm_s) * 1e-3,
        max_accel_m_s2=_v.positive("--max-accel-mm-s2", args.max_accel_mm_s2) * 1e-3,
        max_jerk_m_s3=None if args.max_jerk_mm_s3 is None
        else _v.positive("--max-jerk-mm-s3", args.max_jerk_mm_s3) * 1e-3,
        stop_delay_s=_v.positive("--stop-delay-s", args.stop_delay_s),
        sensor_rate_hz=_v.positive("--sensor-rate-hz", args.sensor_rate_hz),
        insertion_speed_m_s=_v.positive("--insertion-speed-mm-s", args.insertion_speed_mm_s) * 1e-3,
        stop_rule=args.stop_rule, name="cli")
    scene = Scene(unc, tol, limits, trial_s=t_max)
    try:
        path = _design(args).build(scene)
    except ParameterError as exc:
        raise ParameterError(in_option_units(exc)) from None
    rep = limits.check(path, t_end_s=t_max)
    offsets = (OffsetModel.gaussian_mm(args.gaussian_sigma_mm)
               if args.gaussian_sigma_mm is not None else OffsetModel())
    fig = evaluate_path(path, scene, offsets=offsets, t_max_s=t_max,
                        target_fraction=_v.in_range("--coverage", args.coverage, 0.0, 1.0,
                                                    lo_open=True),
                        resolution_m=res, bracket=not args.no_bracket, capture=True)
    out: dict[str, Any] = {"path": args.path, "offsets": fig.offsets, "t_max_s": t_max}
    out.update({k: v for k, v in path.describe().items() if k != "family"})
    out.update(rep.to_dict())
    out.update(limits.to_dict())
    out.update(fig.to_dict())
    out["resolution_mm"] = fig.resolution_m * 1e3
    out["chord_error_um"] = fig.chord_error_m * 1e6
    out = {k: (v if isinstance(v, (int, float, str, bool)) or v is None else str(v))
           for k, v in out.items()}
    emit(out, args.json, _reasons(out))
    return 0


def register(sub) -> None:
    """Add ``search-time`` and ``study-strategies`` to the ``pegvib-opt`` parser."""
    p = sub.add_parser("search-time", help="engagement-time figures of one search path "
                       "(lissajous, spiral, raster, waypoints) under robot limits",
                       description="One evaluation of a search path: mean/median/P95/coverage "
                       "times with brackets, ratios to the lower bound, limit report.")
    p.add_argument("--path", choices=list(PATH_FAMILIES),
                   required=True, help="path family")
    p.add_argument("--uncertainty-mm", type=real("--uncertainty-mm", 0, 500, lo_open=True, unit="mm"), default=5.59,
                   help="half-width of U each side of the centre (mm)")
    p.add_argument("--uncertainty-y-mm", type=real("--uncertainty-y-mm", 0, 500, lo_open=True, unit="mm"), default=None, help="half-height of U (mm)")
    p.add_argument("--tolerance-mm", type=real("--tolerance-mm", 0, 500, lo_open=True, unit="mm"), default=None,
                   help="side of T (mm); default the Table 3.1 square (3.18 mm)")
    g = p.add_argument_group("family parameters")
    g.add_argument("--speed-mm-s", type=real("--speed-mm-s", 0, 10000, lo_open=True, unit="mm/s"), default=None,
                   help="cruise speed (spiral, raster, waypoints); default the limits' design speed")
    g.add_argument("--pitch-mm", type=real("--pitch-mm", 0, 500, lo_open=True, unit="mm"), default=None, help="spiral pitch (0 < p <= T)")
    g.add_argument("--mode", choices=["linear", "angular"], default="linear",
                   help="spiral: constant linear or constant angular speed")
    g.add_argument("--overshoot", type=real("--overshoot", 0, 5), default=1.0, help="spiral: extra end radius, pitches")
    g.add_argument("--start-angle-deg", type=real("--start-angle-deg", -360, 360, unit="deg"), default=0.0, help="spiral rotation (deg)")
    g.add_argument("--spacing-mm", type=real("--spacing-mm", 0, 500, lo_open=True, unit="mm"), default=None,
                   help="raster line spacing (0 < d <= footprint width)")
    g.add_argument("--orientation-deg", type=real("--orientation-deg", -180, 180, unit="deg"), default=0.0, help="raster line direction (deg)")
    g.add_argument("--extend-mm", type=real("--extend-mm", 0, 500, unit="mm"), default=None, help="raster: lines past E (mm)")
    g.add_argument("--waypoints", default=None, help="CSV with columns x_mm, y_mm")
    g.add_argument("--k", type=real("--k", 0, 100, lo_open=True), default=1.1, help="Lissajous frequency ratio")
    g.add_argument("--theta-deg", type=real("--theta-deg", -360, 360, unit="deg"), default=0.0, help="Lissajous phase (deg)")
    g.add_argument("--omega-rad-s", type=real("--omega-rad-s", 0, 10000, lo_open=True, unit="rad/s"), default=None,
                   help="Lissajous ω (rad/s); default the largest the limits allow")
    g.add_argument("--safety-factor", type=real("--safety-factor", 1, 10), default=1.0, help="Lissajous amplitude factor")
    lg = p.add_argument_group("robot limits")
    lg.add_argument("--max-speed-mm-s", type=real("--max-speed-mm-s", 0, 10000, lo_open=True, unit="mm/s"), default=100.0)
    lg.add_argument("--max-accel-mm-s2", type=real("--max-accel-mm-s2", 0, 1e6, lo_open=True, unit="mm/s^2"), default=500.0)
    lg.add_argument("--max-jerk-mm-s3", type=real("--max-jerk-mm-s3", 0, 1e8, lo_open=True, unit="mm/s^3"), default=10000.0)
    lg.add_argument("--stop-delay-s", type=real("--stop-delay-s", 0, 10, lo_open=True, unit="s"), default=0.19, help="t_d (s)")
    lg.add_argument("--sensor-rate-hz", type=real("--sensor-rate-hz", 0, 1e5, lo_open=True, unit="Hz"), default=25.0)
    lg.add_argument("--insertion-speed-mm-s", type=real("--insertion-speed-mm-s", 0, 10000, lo_open=True, unit="mm/s"), default=50.0, help="v_i (mm/s)")
    lg.add_argument("--stop-rule", choices=["paper", "capture", "capture_strict"],
                    default="paper",
                    help="stop-delay rule: 'paper' (travel in t_d <= D, Eq 3.7'), 'capture' "
                    "(travel in t_d + 1/f_s <= D/sqrt2; capture_fraction says how many hits "
                    "really stop inside T1) or 'capture_strict' (every hit stops inside T1 "
                    "whatever the direction of motion)")
    og = p.add_argument_group("objective")
    og.add_argument("--t-max-s", type=real("--t-max-s", 0, _MAX_T_S, lo_open=True, unit="s"), default=30.0, help=f"give up after (s, <= {_MAX_T_S:g})")
    og.add_argument("--coverage", type=real("--coverage", 0, 1, lo_open=True), default=0.999, help="fraction q of U to cover")
    og.add_argument("--resolution-mm", type=real("--resolution-mm", 0, 100, lo_open=True, unit="mm"), default=None,
                    help="cell side of the first-hit field (mm); default T/40")
    og.add_argument("--gaussian-sigma-mm", type=real("--gaussian-sigma-mm", 0, 500, lo_open=True, unit="mm"), default=None,
                    help="Gaussian offsets with this σ per axis (mm) instead of uniform")
    og.add_argument("--no-bracket", action="store_true", help="estimates only (3x faster)")
    p.add_argument("--json", action="store_true", help="print strict JSON")
    p.set_defaults(func=_cmd_search_time)

    add_study_command(sub, "study-strategies", main="pegvib_opt.workflows.strategies:main",
                      help="search strategies under robot limits (families x ratios, Optuna, "
                      "bench Monte Carlo, lower bound)",
                      default_config="studies/strategies.toml", default_out="results/strategies")
