"""Setup of the engagement study (private): the study file validated and completed by
its schema (:mod:`pegvib_opt.schemas.engagement`, the single source of every default),
then turned into the objects every experiment shares (:class:`Setup`), and the
strategy with its measured F_z,s and Eq 4.3 compliance (:func:`strategy_for`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..engagement import experiments as ex
from ..engagement.bench import BenchParams, SimulatedBench, Surface, calibrate_slope
from ..engagement.experiments import eight_points
from ..engagement.strategy import StrategyParams
from ..errors import ParameterError
from ..geometry import PegHole, Uncertainty
from ..paths.trajectories import LissajousPath
from ..schemas import load_study_config
from ..search.vibration import amplitudes, frequency_limits
from ..units import MM as _MM

__all__ = ["Setup", "build_setup", "merge", "strategy_for"]


def merge(cfg: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    return load_study_config("engagement", cfg)


# ---------------------------------------------------------------------------- setup
class Setup:
    """Everything the experiments share (built from the merged config)."""

    def __init__(self, cfg: dict[str, dict[str, Any]]) -> None:
        sw, bc, st = cfg["sweep"], cfg["bench"], cfg["strategy"]
        self.cfg = cfg
        self.peg_hole = PegHole()
        self.tolerance = self.peg_hole.tolerance_box()
        half = _v.positive("uncertainty_side_mm", sw["uncertainty_side_mm"]) / 2.0
        self.uncertainty = Uncertainty.symmetric_mm(half)
        amp = amplitudes(self.uncertainty, self.tolerance)
        self.a_m, self.b_m = amp.a_m, amp.b_m
        k = _v.positive("k", sw["k"])
        theta = math.radians(_v.finite("theta_deg", sw["theta_deg"]))
        self.limits = frequency_limits(
            a_m=self.a_m, b_m=self.b_m, k=k, delay_s=_v.positive("stop_delay_s",
                                                                 bc["stop_delay_s"]),
            insertion_speed_m_s=_v.positive("insertion_speed_mm_s",
                                            sw["insertion_speed_mm_s"]) * _MM,
            chamfer=self.peg_hole.chamfer, peg_hole=self.peg_hole)
        om = sw["omega_rad_s"]
        omega = self.limits.omega_rad_s if om == "eq3.11" else _v.positive("omega_rad_s", om)
        self.path = LissajousPath(self.a_m, self.b_m, omega, k, theta)
        self.t_max_s = _v.positive("t_max_s", sw["t_max_s"])
        tilt = bc["peg_tilt_deg"]
        if not isinstance(tilt, (list, tuple)) or len(tilt) != 2:
            raise ParameterError("peg_tilt_deg must be [about x, about y]")
        surface = Surface(slope_y=_v.in_range("surface_slope_y", bc["surface_slope_y"], -0.2, 0.2),
                          waviness_amplitude_m=_v.nonnegative(
                              "waviness_amplitude_mm", bc["waviness_amplitude_mm"]) * _MM)
        self.bench_params = BenchParams(
            peg_hole=self.peg_hole, surface=surface,
            friction_coefficient=bc["friction_coefficient"], stop_delay_s=bc["stop_delay_s"],
            sample_rate_hz=bc["sample_rate_hz"], force_noise_n=bc["force_noise_n"],
            moment_noise_nm=bc["moment_noise_nm"],
            peg_tilt_rad=tuple(math.radians(_v.finite("peg_tilt_deg", x)) for x in tilt),
            force_limit_n=bc["force_limit_n"],
            depth_limit_m=_v.positive("depth_limit_mm", bc["depth_limit_mm"]) * _MM,
            dt_max_s=_v.in_range("max_step_ms", bc["max_step_ms"], 0.0, 20.0, lo_open=True)
            * 1e-3,
            stop_rule=bc["stop_rule"], contact_model=bc["contact_model"],
        )
        self.calibrated_slope = None
        if bc["recalibrate_slope"]:
            self.calibrated_slope = calibrate_slope(
                self.bench_params, LissajousPath(self.a_m, self.b_m, 4.0, k, 0.0),
                target_ptv_n=_v.positive("target_ptv_n", bc["target_ptv_n"]),
                depth_m=cfg["contact_force"]["depth_mm"] * _MM,
                duration_s=cfg["contact_force"]["duration_s"])
            self.bench_params = self.bench_params.replace(
                surface=surface.with_slope(0.0, self.calibrated_slope))
        self.bench = SimulatedBench(self.bench_params)
        self.strategy = StrategyParams(
            h_t_m=_v.positive("h_t_mm", st["h_t_mm"]) * _MM,
            safety_factor=st["safety_factor"],
            angular_error_max_rad=math.radians(_v.positive("angular_error_max_deg",
                                                           st["angular_error_max_deg"])),
            zero_force_n=st["zero_force_n"], peg_radius_m=self.peg_hole.peg_radius_m,
            step9_return=st["step9_return"],
        )
        self.seed = int(cfg["run"]["seed"])
        self.n_jobs = _v.positive_int("n_jobs", cfg["run"]["n_jobs"])
        self.progress = bool(cfg["run"]["progress"])

    def points_m(self) -> np.ndarray:
        """The 8 initial contact points (see :func:`~pegvib_opt.engagement.experiments.eight_points`)."""
        return eight_points(self.a_m, self.b_m)

    def mc_args(self) -> dict[str, Any]:
        """Monte Carlo arguments shared by every experiment of the study."""
        u = self.uncertainty
        return dict(half_x_m=u.ux2_m, half_y_m=u.uy2_m, t_max_s=self.t_max_s,
                    batch=self.cfg["monte_carlo"]["batch"], n_jobs=self.n_jobs,
                    progress=self.progress)


def build_setup(cfg: Mapping[str, Any]) -> Setup:
    return Setup(merge(cfg))


def strategy_for(s: Setup, cf: pd.DataFrame, c_eff: float,
              c33_id: float) -> tuple[StrategyParams, float]:
    """The strategy with F_z,s ("measured" or given) and the Eq 4.3 compliance
    ("effective" from the press test, "identified" mount c33, or given in m/N)."""
    st = s.cfg["strategy"]
    fzs_measured = ex.measured_f_zs(cf, s.a_m / _MM)
    if st["f_zs_n"] == "measured" and not math.isfinite(fzs_measured):
        raise ParameterError(f"[contact_force] amplitudes_mm must include the study amplitude "
                             f"{s.a_m / _MM:.3f} mm (within 0.05 mm) when [strategy] f_zs_n = "
                             f"'measured'; or give f_zs_n in N")
    fzs = fzs_measured if st["f_zs_n"] == "measured" else _v.positive("f_zs_n", st["f_zs_n"])
    c33 = {"effective": c_eff, "identified": c33_id}.get(st["c33"])
    c33 = c33 if c33 is not None else _v.positive("c33", st["c33"])
    return s.strategy.replace(f_zs_n=fzs, c33_m_per_n=c33), fzs
