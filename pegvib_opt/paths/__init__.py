"""Search-path families shared by chapters 3 and 4, under one set of robot limits.

* :class:`Path` — the protocol (position, velocity, acceleration at t; a sampled
  form for the exact first-hit field; a chord-error bound for its bracket);
* designs with an Optuna parameter space and ``build(scene) -> path``:
  :class:`LissajousDesign` (the paper's Eq 3.1), :class:`SpiralDesign`
  (Archimedean), :class:`RasterDesign` (boustrophedon), :class:`WaypointDesign`
  (a user's CSV, timed with ruckig);
* :class:`RobotLimits` — speed, acceleration, jerk, stop delay, sensor rate,
  capture circle, chamfer escape (Eqs 3.7 and 3.9 generalised to the path's speed);
  ``limits.check(path, t_end_s=trial)`` refuses a path that violates any of them
  anywhere in the trial, naming the limit, the amount and the time;
* :mod:`.capture` — the stop rule for motion in any direction (the chord of T1 ahead
  of a hit, and whether a stop lands inside T1) and the one capture rule of the bench
  and the field (:class:`~.capture.CaptureRule`, :func:`~.capture.capture_times`;
  its loop in ``_capture_kernel``; a tabulated path's compiled evaluation in
  ``_tab_kernel``);
* :mod:`.export` — a path as a robot trajectory (CSV, JSON, URScript), checked on
  its own samples (``pegvib-opt export-path``).
"""

from .base import SAMPLE_BUDGET, ParamSpec, Path, Scene, TabulatedPath
from .families import FAMILIES, design
from .limits import STOP_RULES, LimitReport, LimitViolation, RobotLimits
from .lissajous import LissajousDesign, LissajousTrajectory
from .raster import RasterDesign
from .spiral import SpiralDesign
from .waypoints import WaypointDesign, read_waypoints_csv

__all__ = [
    "FAMILIES", "SAMPLE_BUDGET", "STOP_RULES", "LimitReport", "LimitViolation", "LissajousDesign",
    "LissajousTrajectory", "ParamSpec", "Path", "RasterDesign", "RobotLimits", "Scene",
    "SpiralDesign", "TabulatedPath", "WaypointDesign", "design", "read_waypoints_csv",
]
