"""Configuration of the frequency-ratio study (private): every default in one dict,
merged with the study file and parsed once, before any work, by :func:`settings`.

(The contract helper replaces :data:`DEFAULTS` by the study's pydantic schema; the rest
of the workflow only sees :class:`Settings`.)
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validate as _v
from ..config import check_keys, merge_defaults
from ..errors import ParameterError
from ..geometry import PegHole, Uncertainty
from ..search.frequency_search import SweepProblem
from ..search.sweep import PaperReading

__all__ = ["DEFAULTS", "Settings", "axis", "settings"]

#: Every setting of the study (the values of ``studies/frequency_ratio.toml``).
DEFAULTS: dict[str, dict[str, Any]] = {
    "parts": {"hole_radius_mm": 12.7, "peg_radius_mm": 12.65, "chamfer_width_mm": 2.2,
              "chamfer_height_mm": 2.2},
    "sweep": {"omega_rad_s": 4.0, "t_max_s": 60.0, "criterion": "paper", "layout": "centered",
              "boundary": "uncertainty", "target_fraction": 0.999, "resolution_div": 40,
              "safety_factor": 1.0},
    "examples": {"example1_half_mm": 5.59, "example2_half_mm": 4.59, "k": 1.1,
                 "theta_deg": 0.0, "exact_safety_factor": 1.05},
    "maps": {  # free section: named maps, each {half_mm, k, theta_deg}
        "fig3_8": {"half_mm": 5.59, "k": [0.5, 1.5, 0.005], "theta_deg": [0.0, 180.0, 2.0]},
        "fig3_9": {"half_mm": 5.59, "k": [0.7, 1.3, 0.005], "theta_deg": [0.0, 90.0, 1.0]},
        "fig3_10": {"half_mm": 5.59, "k": [1.05, 1.25, 0.005], "theta_deg": [0.0, 90.0, 1.0]},
        "fig3_11": {"half_mm": 4.59, "k": [0.7, 1.3, 0.005], "theta_deg": [0.0, 90.0, 1.0]},
    },
    "coverage_map": {"enabled": True, "half_mm": 5.59, "k": [1.05, 1.25, 0.005],
                     "theta_deg": [0.0, 90.0, 3.0]},
    "ratio": {"ratios": [1.5, 2.0, 2.5, 3.0, 3.516, 4.0, 4.5, 5.0], "ratio_step": 0.05,
              "k": [0.5, 1.5, 0.005], "theta_deg": 0.0, "robust_k_range": [1.0, 1.5]},
    "optuna": {"ratios": [2.0, 3.0, 3.516, 4.0, 5.0], "n_trials": 300, "seed": 20261213,
               "storage": "", "k_range": [0.5, 1.5], "theta_deg_range": [0.0, 180.0],
               "grid_k_step": 0.005, "grid_theta_step_deg": 2.0},
    "paths": {"k": [1.0, 1.1, 1.2, 0.8, 1.5, 2.0], "half_mm": 5.59, "t_end_s": 6.0},
    "run": {"n_jobs": 2},
}


def axis(name: str, spec: Any) -> np.ndarray:
    """``[start, stop, step]`` → inclusive grid; a scalar → one value."""
    if isinstance(spec, (int, float)):
        return np.array([_v.finite(name, spec)])
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        raise ParameterError(f"{name} must be a number or [start, stop, step] (got {spec!r})")
    start, stop, step = (_v.finite(f"{name}[{i}]", s) for i, s in enumerate(spec))
    _v.positive(f"{name} step", step)
    if stop < start:
        raise ParameterError(f"{name}: stop must be >= start (got {spec!r})")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if n > 100_000:
        raise ParameterError(f"{name} has {n} points; must have <= 100000")
    return np.round(start + step * np.arange(n), 10)


@dataclass
class Settings:
    """The study's configuration, merged with :data:`DEFAULTS` and parsed once."""

    cfg: dict[str, dict[str, Any]]
    out: Path
    progress: bool
    parts: PegHole
    omega: float
    t_max: float
    criterion: str
    reading: PaperReading
    q: float
    res: float
    safety: float
    n_jobs: int

    @property
    def tol(self):
        return self.parts.tolerance_box()

    def problem(self, half_mm: float, criterion: str | None = None) -> SweepProblem:
        return SweepProblem(
            self.tol, Uncertainty.symmetric_mm(half_mm), omega_rad_s=self.omega,
            t_max_s=self.t_max, criterion=criterion or self.criterion,
            target_fraction=self.q, resolution_m=self.res, safety_factor=self.safety,
            reading=self.reading)

    def columns(self, prob: SweepProblem) -> dict[str, Any]:
        """The input columns every table row repeats (units in the names)."""
        a, b = prob.amplitudes_m
        return {
            "ux_half_mm": prob.uncertainty.ux2_m * 1e3, "uy_half_mm": prob.uncertainty.uy2_m * 1e3,
            "tx_mm": self.tol.tx_m * 1e3, "ty_mm": self.tol.ty_m * 1e3,
            "a_mm": a * 1e3, "b_mm": b * 1e3, "omega_rad_s": self.omega,
            "t_max_s": self.t_max, "criterion": prob.criterion,
            "reading": self.reading.label if prob.criterion == "paper" else f"q={self.q:g}",
        }


def settings(raw: Mapping[str, Any], out: Path, progress: bool) -> Settings:
    """Merge ``raw`` (the parsed TOML) with :data:`DEFAULTS`, check and parse it."""
    cfg = merge_defaults("study", raw, DEFAULTS, free_sections=("maps",))
    for name, m in cfg["maps"].items():
        if not isinstance(m, Mapping):
            raise ParameterError(f"[maps.{name}] must be a table")
        check_keys(f"maps.{name}", m, {"half_mm", "k", "theta_deg"})
    sw = cfg["sweep"]
    parts = PegHole.from_mm(**cfg["parts"])
    return Settings(
        cfg=cfg, out=out, progress=progress and sys.stderr.isatty(), parts=parts,
        omega=_v.positive("sweep.omega_rad_s", sw["omega_rad_s"]),
        t_max=_v.positive("sweep.t_max_s", sw["t_max_s"]), criterion=sw["criterion"],
        reading=PaperReading(sw["layout"], sw["boundary"]), q=sw["target_fraction"],
        res=parts.tolerance_box().tx_m / _v.positive("sweep.resolution_div",
                                                     sw["resolution_div"]),
        safety=sw["safety_factor"], n_jobs=int(cfg["run"]["n_jobs"]))
