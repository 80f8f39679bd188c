"""Configuration of the strategies study (private to the workflow): its defaults, the
study file checked and completed (:func:`merge`) and parsed once into :class:`Ctx`,
which a worker rebuilds from the merged config."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validate as _v
from ..config import check_keys
from ..errors import ParameterError
from ..geometry import PegHole
from ..paths import RobotLimits, Scene
from ..search.frequency_search import uncertainty_for_ratio
from ..search.strategies import OBJECTIVES, OffsetModel

__all__ = ["DEFAULTS", "Ctx", "merge"]

DEFAULTS: dict[str, dict[str, Any]] = {
    "parts": {"hole_radius_mm": 12.7, "peg_radius_mm": 12.65, "chamfer_width_mm": 2.2,
              "chamfer_height_mm": 2.2},
    "study": {"families": ["lissajous", "spiral", "raster", "waypoints"],
              "ratios": [2.5, 3.516, 5.0], "main_ratio": 3.516, "objective": "p95",
              "target_fraction": 0.999, "t_max_s": 30.0, "resolution_div": 40,
              "gaussian_sigma_mm": 2.0},
    "limits": {"paper_bench": {}},
    "optuna": {"n_trials": 25, "seed": 0, "storage": "", "multi_objective": "p95-peak_speed",
               "verify_starts": 12, "verify_local": 24},
    "waypoints": {"points_mm": [[0.0, 0.0], [1.5, 0.0], [1.5, 1.5], [-1.5, 1.5], [-1.5, -1.5],
                                [4.0, -1.5], [4.0, 4.0], [-4.0, 4.0], [-4.0, -4.0], [4.0, -4.0],
                                [4.0, -1.5]],
                  "csv": "", "reference_ratio": 3.516, "scale_with_ratio": True},
    "paper": {"k": 1.1, "theta_deg": 0.0, "omega_rad_s": 4.0, "limits": "paper_bench"},
    "bench": {"enabled": True, "n_trials": 1000, "paper_n_trials": 1000, "seed": 0,
              "limits": ["paper_bench"], "t_max_s": 15.0, "n_jobs": 2},
    "run": {"n_jobs": 2},
}

_LIMIT_KEYS = {"max_speed_mm_s", "max_accel_mm_s2", "max_jerk_mm_s3", "stop_delay_s",
               "sensor_rate_hz", "insertion_speed_mm_s", "stop_rule"}


def merge(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """``cfg`` (the parsed TOML) checked key by key and completed by :data:`DEFAULTS`."""
    check_keys("study-strategies", cfg, DEFAULTS)
    out = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in DEFAULTS.items()}
    for sec, table in cfg.items():
        if not isinstance(table, Mapping):
            raise ParameterError(f"[{sec}] must be a table")
        if sec == "limits":
            out["limits"] = {}
            for name, lim in table.items():
                if not isinstance(lim, Mapping):
                    raise ParameterError(f"[limits.{name}] must be a table")
                check_keys(f"limits.{name}", lim, _LIMIT_KEYS)
                out["limits"][name] = dict(lim)
        else:
            check_keys(sec, table, DEFAULTS[sec])
            out[sec].update(table)
    if not out["limits"]:
        raise ParameterError("[limits] must define at least one limit set")
    return out


class Ctx:
    """The parsed study: parts, tolerance, families, ratios, limit sets, offsets and
    Optuna settings, every value checked (a ParameterError names the bad key)."""

    def __init__(self, cfg: dict[str, Any], out: Path):
        self.cfg = cfg
        self.out = out
        self.parts = PegHole.from_mm(**cfg["parts"])
        self.tol = self.parts.tolerance_box()
        st = cfg["study"]
        self.families = list(st["families"])
        for fam in self.families:
            if fam not in ("lissajous", "spiral", "raster", "waypoints"):
                raise ParameterError(f"study.families: unknown family {fam!r}")
        self.ratios = [float(_v.positive("study.ratios", r)) for r in st["ratios"]]
        self.main_ratio = _v.positive("study.main_ratio", st["main_ratio"])
        if self.main_ratio not in self.ratios:
            self.ratios.append(self.main_ratio)
        self.objective = st["objective"]
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"study.objective must be one of {OBJECTIVES} "
                                 f"(got {self.objective!r})")
        self.q = _v.in_range("study.target_fraction", st["target_fraction"], 0.0, 1.0,
                             lo_open=True)
        self.t_max = _v.positive("study.t_max_s", st["t_max_s"])
        self.res = self.tol.tx_m / _v.positive("study.resolution_div", st["resolution_div"])
        sig = _v.nonnegative("study.gaussian_sigma_mm", st["gaussian_sigma_mm"])
        self.gauss = OffsetModel.gaussian_mm(sig) if sig > 0 else None
        self.limits = {name: RobotLimits.from_peg_hole(self.parts, name=name,
                                                       **_limit_si(name, kw))
                       for name, kw in cfg["limits"].items()}
        self.n_jobs = int(cfg["run"]["n_jobs"])
        oc = cfg["optuna"]
        self.storage = oc["storage"] or f"sqlite:///{(out / 'optuna.db').resolve()}"
        self.seed = int(oc["seed"])

    def scene(self, ratio: float, limits: str) -> Scene:
        return Scene(uncertainty_for_ratio(ratio, self.tol), self.tol, self.limits[limits],
                     trial_s=self.t_max)

    def waypoints(self, ratio: float) -> np.ndarray:
        wc = self.cfg["waypoints"]
        if wc["csv"]:
            from ..paths import read_waypoints_csv

            pts = read_waypoints_csv(wc["csv"])
        else:
            pts = _v.finite_array("waypoints.points_mm", wc["points_mm"]) * 1e-3
        if wc["scale_with_ratio"]:
            pts = pts * ratio / _v.positive("waypoints.reference_ratio", wc["reference_ratio"])
        return pts


def _limit_si(name: str, kw: Mapping[str, Any]) -> dict[str, Any]:
    conv = {"max_speed_mm_s": "max_speed_m_s", "max_accel_mm_s2": "max_accel_m_s2",
            "max_jerk_mm_s3": "max_jerk_m_s3", "insertion_speed_mm_s": "insertion_speed_m_s"}
    out = {}
    for k, v in kw.items():
        if v is None:  # unset in the schema: the RobotLimits default
            continue
        if k in conv:
            out[conv[k]] = _v.finite(f"limits.{name}.{k}", v) * 1e-3
        else:
            out[k] = v
    return out
