"""Schema of the chapter-4 engagement study file (``configs/engagement.toml``), and
what the workflow sees of it: :func:`settings` validates and completes the file
against the schema (the single source of every default) and parses it once into
:class:`EngagementSettings` (frozen): the objects every experiment shares — the
Lissajous path, the bench, the strategy — and :meth:`EngagementSettings.strategy_for`,
the strategy with its measured F_z,s and Eq 4.3 compliance.

Units: mm, N, s, rad/s, degrees (the library is SI inside). The work budget of a
trial (sensor samples) and of the whole study is checked here, before any
computation, and the error gives the estimate. (The science modules the settings
need are imported only when :func:`settings` runs, so validating a file stays light.)
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

from pydantic import Field, StrictBool, StrictFloat, StrictInt, model_validator

from ..engagement.budget import MAX_SAMPLES_PER_TRIAL as MAX_SAMPLES_PER_TRIAL
from ..engagement.budget import trial_samples as trial_samples
from ._base import Real, Section, choice, flag, integer, num, nums, seed

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd

    from ..engagement.bench import BenchParams, SimulatedBench
    from ..engagement.strategy import StrategyParams
    from ..geometry import PegHole, ToleranceBox, Uncertainty
    from ..paths.trajectories import LissajousPath
    from ..search.vibration import FrequencyLimits

#: sensor samples the whole study may take (all trials of every experiment)
MAX_STUDY_SAMPLES = 1_000_000_000


class RunSection(Section):
    seed: StrictInt = seed(20261213)
    n_jobs: StrictInt = integer(2, ge=1, le=256)
    progress: StrictBool = flag(True)


class Sweep(Section):
    uncertainty_side_mm: StrictFloat = num(11.18, gt=0, le=100, unit="mm")
    k: StrictFloat = num(1.1, gt=0, le=10)
    theta_deg: StrictFloat = num(0.0, ge=-360, le=360, unit="deg")
    omega_rad_s: Literal["eq3.11"] | Real(gt=0, le=1000) = Field(
        "eq3.11", description="\"eq3.11\" or a number in (0, 1000] rad/s")
    insertion_speed_mm_s: StrictFloat = num(50.0, gt=0, le=1000, unit="mm/s")
    t_max_s: StrictFloat = num(60.0, gt=0, le=600, unit="s")


class Bench(Section):
    friction_coefficient: StrictFloat = num(0.2, ge=0, le=2)
    stop_delay_s: StrictFloat = num(0.19, gt=0, le=10, unit="s")
    sample_rate_hz: StrictFloat = num(25.0, ge=1, le=1000, unit="Hz")
    force_noise_n: StrictFloat = num(1.0, ge=0, le=100, unit="N")
    moment_noise_nm: StrictFloat = num(0.02, ge=0, le=10, unit="N m")
    surface_slope_y: StrictFloat = num(0.00849, ge=-0.2, le=0.2)
    waviness_amplitude_mm: StrictFloat = num(0.003, ge=0, le=1, unit="mm")
    recalibrate_slope: StrictBool = flag(False)
    target_ptv_n: StrictFloat = num(42.0, gt=0, le=1000, unit="N")
    peg_tilt_deg: list[Real(ge=-10, le=10)] = nums([0.0, 0.1], ge=-10, le=10, unit="deg",
                                                  min_length=2, max_length=2)
    force_limit_n: StrictFloat = num(500.0, gt=0, le=100_000, unit="N")
    depth_limit_mm: StrictFloat = num(1.0, gt=0, le=100, unit="mm")
    max_step_ms: StrictFloat = num(20.0, gt=0, le=20, unit="ms")
    stop_rule: Literal["both", "paper", "force_limit"] = choice(
        "both", ("both", "paper", "force_limit"))
    contact_model: Literal["sampled", "converged"] = choice(
        "sampled", ("sampled", "converged"))


class Strategy(Section):
    h_t_mm: StrictFloat = num(0.3, gt=0, le=10, unit="mm")
    safety_factor: StrictFloat = num(0.2, ge=0, le=1)
    angular_error_max_deg: StrictFloat = num(1.0, gt=0, le=10, unit="deg")
    zero_force_n: StrictFloat = num(5.0, gt=0, le=1000, unit="N")
    step9_return: Literal["literal", "stop_height"] = choice(
        "stop_height", ("literal", "stop_height"))
    f_zs_n: Literal["measured"] | Real(gt=0, le=10000) = Field(
        "measured", description="\"measured\" or a number in (0, 10000] N")
    c33: Literal["effective", "identified"] | Real(gt=0, le=1) = Field(
        "effective", description="\"effective\" (press test), \"identified\" (mount c33) "
        "or a number in (0, 1] m/N")


class PressTest(Section):
    offset_mm: list[Real(ge=-100, le=100)] = nums([-30.0, 0.0], ge=-100, le=100, unit="mm",
                                                  min_length=2, max_length=2)
    depths_mm: list[Real(gt=0, le=2)] = nums([0.05, 0.1, 0.15, 0.2, 0.25], gt=0, le=2,
                                             unit="mm", min_length=2, max_length=100)


class Compliance(Section):
    n_records: StrictInt = integer(60, ge=6, le=100_000)
    n_few: StrictInt = integer(4, ge=1, le=100_000)
    n_few_seeds: StrictInt = integer(20, ge=1, le=10_000)


class ContactForce(Section):
    amplitudes_mm: list[Real(gt=0, le=100)] = nums([4.0, 8.0], gt=0, le=100, unit="mm",
                                                  max_length=100)
    omegas_rad_s: list[Real(gt=0, le=1000)] = nums([4.0, 5.0, 6.0], gt=0, le=1000,
                                                  unit="rad/s", max_length=100)
    depth_mm: StrictFloat = num(0.2, gt=0, le=10, unit="mm")
    duration_s: StrictFloat = num(10.0, gt=0, le=600, unit="s")


class MonteCarlo(Section):
    n_trials: StrictInt = integer(1000, ge=1, le=100_000)
    n_ablation_trials: StrictInt = integer(300, ge=1, le=100_000)
    batch: StrictInt = integer(25, ge=1, le=100_000)


class Readings(Section):
    """Every reading of Fig 4.4 run side by side (8 points + a Monte Carlo each)."""

    n_trials: StrictInt = integer(200, ge=1, le=100_000)
    zero_force_n: list[Real(gt=0, le=1000)] = nums([3.0, 5.0, 10.0], gt=0, le=1000, unit="N",
                                                   max_length=20)


class Convergence(Section):
    """The headline Monte Carlo at the default physics step and at finer steps."""

    n_trials: StrictInt = integer(300, ge=1, le=100_000)
    step_fractions: list[Real(gt=0, le=1)] = nums([1.0, 0.5, 0.25], gt=0, le=1,
                                                  min_length=1, max_length=10)
    converged_n_trials: StrictInt = integer(0, ge=0, le=100_000)


class Engines(Section):
    """The bench on both engines (ours, MuJoCo) on scripted scenarios → engines.csv."""

    run: StrictBool = flag(True)
    n_trials: StrictInt = integer(10, ge=1, le=100_000)
    n_points: StrictInt = integer(8, ge=1, le=8)
    sweep_amplitudes_mm: list[Real(gt=0, le=100)] = nums([4.0], gt=0, le=100, unit="mm",
                                                         min_length=1, max_length=10)
    sweep_duration_s: StrictFloat = num(5.0, gt=0, le=600, unit="s")
    approach_offsets_mm: list[Real(gt=0, le=5)] = nums([0.5, 1.0, 1.5], gt=0, le=5,
                                                       unit="mm", max_length=10)


class Sensitivity(Section):
    n_trials: StrictInt = integer(100, ge=1, le=10_000)
    angular_error_max_deg: list[Real(gt=0, le=10)] = nums([0.5, 0.75, 1.0], gt=0, le=10,
                                                          unit="deg", max_length=100)
    safety_factor: list[Real(ge=0, le=1)] = nums([0.1, 0.2, 0.5], ge=0, le=1, max_length=100)
    omega_scale: list[Real(gt=0, le=1)] = nums([0.5, 0.75, 1.0], gt=0, le=1, max_length=100)


class Bands(Section):
    friction_coefficient: list[Real(ge=0, le=2)] = nums([0.1, 0.3], ge=0, le=2,
                                                       max_length=100)
    center_height_mm: list[Real(gt=0, le=1000)] = nums([30.0, 70.0], gt=0, le=1000,
                                                      unit="mm", max_length=100)
    slope_scale: list[Real(ge=-10, le=10)] = nums([0.8, 1.2], ge=-10, le=10, max_length=100)


class EngagementConfig(Section):
    """The whole study file; every section and key optional."""

    run: RunSection = Field(default_factory=RunSection, description="a table")
    sweep: Sweep = Field(default_factory=Sweep, description="a table")
    bench: Bench = Field(default_factory=Bench, description="a table")
    strategy: Strategy = Field(default_factory=Strategy, description="a table")
    press_test: PressTest = Field(default_factory=PressTest, description="a table")
    compliance: Compliance = Field(default_factory=Compliance, description="a table")
    contact_force: ContactForce = Field(default_factory=ContactForce, description="a table")
    monte_carlo: MonteCarlo = Field(default_factory=MonteCarlo, description="a table")
    sensitivity: Sensitivity = Field(default_factory=Sensitivity, description="a table")
    readings: Readings = Field(default_factory=Readings, description="a table")
    convergence: Convergence = Field(default_factory=Convergence, description="a table")
    bands: Bands = Field(default_factory=Bands, description="a table")
    engines: Engines = Field(default_factory=Engines, description="a table")

    @model_validator(mode="after")
    def _measured_fzs_needs_the_study_amplitude(self):
        """F_z,s "measured" is read from the contact-force row at the study amplitude A."""
        if self.strategy.f_zs_n != "measured":
            return self
        from ..geometry import PegHole, Uncertainty
        from ..search.vibration import amplitudes

        a_mm = amplitudes(Uncertainty.symmetric_mm(self.sweep.uncertainty_side_mm / 2.0),
                          PegHole().tolerance_box()).a_m * 1e3
        if not any(abs(a - a_mm) <= 0.05 for a in self.contact_force.amplitudes_mm):
            raise ValueError(f"contact_force.amplitudes_mm = {self.contact_force.amplitudes_mm}"
                             f" must include the study amplitude {a_mm:.3f} mm (within 0.05 "
                             "mm) when strategy.f_zs_n = 'measured'; or give f_zs_n in N")
        return self

    @model_validator(mode="after")
    def _budget(self):
        per = trial_samples(self.sweep.t_max_s, self.bench.sample_rate_hz)
        if per > MAX_SAMPLES_PER_TRIAL:
            raise ValueError(f"sweep.t_max_s = {self.sweep.t_max_s:g} s at bench.sample_rate_hz"
                             f" = {self.bench.sample_rate_hz:g} Hz gives up to {per} samples "
                             f"per trial; the work budget is {MAX_SAMPLES_PER_TRIAL}")
        s = self.sensitivity
        n_settings = (len(s.angular_error_max_deg) * len(s.safety_factor)
                      + len(s.omega_scale))
        b = self.bands
        n_bands = 1 + len(b.friction_coefficient) + len(b.center_height_mm) + len(b.slope_scale)
        n_read = 2 * (1 + len(self.readings.zero_force_n))
        conv = sum(1.0 / f for f in self.convergence.step_fractions)
        # the converged contact model costs about 50 sampled trials per trial
        conv_c = 50 * self.convergence.converged_n_trials * conv
        # a MuJoCo trial costs about 100 quasi-static ones
        eng = 101 * (self.engines.n_points + self.engines.n_trials) if self.engines.run else 0
        trials = (8 * 6 + n_bands + eng + self.monte_carlo.n_trials
                  + 5 * self.monte_carlo.n_ablation_trials + n_settings * s.n_trials
                  + n_read * (8 + self.readings.n_trials)
                  + int(conv * self.convergence.n_trials) + int(conv_c))
        total = trials * per
        if total > MAX_STUDY_SAMPLES:
            raise ValueError(f"the study runs about {trials} trials of up to {per} samples "
                             f"= {total:.3g} samples; the work budget is {MAX_STUDY_SAMPLES:.0e} "
                             "(reduce monte_carlo / sensitivity n_trials or sweep.t_max_s)")
        return self


# ---------------------------------------------------------------- the parsed settings
@dataclass(frozen=True)
class EngagementSettings:
    """Everything the experiments share, built once from the completed study file
    (:func:`settings`; lengths in m, angles in rad inside)."""

    cfg: dict[str, dict[str, Any]]
    peg_hole: "PegHole"
    tolerance: "ToleranceBox"
    uncertainty: "Uncertainty"
    a_m: float
    b_m: float
    limits: "FrequencyLimits"
    path: "LissajousPath"
    t_max_s: float
    bench_params: "BenchParams"
    calibrated_slope: float | None
    bench: "SimulatedBench"
    strategy: "StrategyParams"
    seed: int
    n_jobs: int
    progress: bool

    @classmethod
    def from_config(cls, cfg: dict[str, dict[str, Any]]) -> "EngagementSettings":
        """The settings of a completed (validated) study configuration."""
        from .. import _validate as _v
        from ..engagement.bench import BenchParams, SimulatedBench, Surface, calibrate_slope
        from ..engagement.strategy import StrategyParams
        from ..errors import ParameterError
        from ..geometry import PegHole, Uncertainty
        from ..paths.trajectories import LissajousPath
        from ..search.vibration import amplitudes, frequency_limits
        from ..units import MM as _MM

        sw, bc, st = cfg["sweep"], cfg["bench"], cfg["strategy"]
        peg_hole = PegHole()
        tolerance = peg_hole.tolerance_box()
        half = _v.positive("uncertainty_side_mm", sw["uncertainty_side_mm"]) / 2.0
        uncertainty = Uncertainty.symmetric_mm(half)
        amp = amplitudes(uncertainty, tolerance)
        a_m, b_m = amp.a_m, amp.b_m
        k = _v.positive("k", sw["k"])
        theta = math.radians(_v.finite("theta_deg", sw["theta_deg"]))
        limits = frequency_limits(
            a_m=a_m, b_m=b_m, k=k, delay_s=_v.positive("stop_delay_s", bc["stop_delay_s"]),
            insertion_speed_m_s=_v.positive("insertion_speed_mm_s",
                                            sw["insertion_speed_mm_s"]) * _MM,
            chamfer=peg_hole.chamfer, peg_hole=peg_hole)
        om = sw["omega_rad_s"]
        omega = limits.omega_rad_s if om == "eq3.11" else _v.positive("omega_rad_s", om)
        path = LissajousPath(a_m, b_m, omega, k, theta)
        t_max_s = _v.positive("t_max_s", sw["t_max_s"])
        tilt = bc["peg_tilt_deg"]
        if not isinstance(tilt, (list, tuple)) or len(tilt) != 2:
            raise ParameterError("peg_tilt_deg must be [about x, about y]")
        surface = Surface(slope_y=_v.in_range("surface_slope_y", bc["surface_slope_y"], -0.2, 0.2),
                          waviness_amplitude_m=_v.nonnegative(
                              "waviness_amplitude_mm", bc["waviness_amplitude_mm"]) * _MM)
        bench_params = BenchParams(
            peg_hole=peg_hole, surface=surface,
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
        calibrated_slope = None
        if bc["recalibrate_slope"]:
            calibrated_slope = calibrate_slope(
                bench_params, LissajousPath(a_m, b_m, 4.0, k, 0.0),
                target_ptv_n=_v.positive("target_ptv_n", bc["target_ptv_n"]),
                depth_m=cfg["contact_force"]["depth_mm"] * _MM,
                duration_s=cfg["contact_force"]["duration_s"])
            bench_params = bench_params.replace(
                surface=surface.with_slope(0.0, calibrated_slope))
        strategy = StrategyParams(
            h_t_m=_v.positive("h_t_mm", st["h_t_mm"]) * _MM,
            safety_factor=st["safety_factor"],
            angular_error_max_rad=math.radians(_v.positive("angular_error_max_deg",
                                                           st["angular_error_max_deg"])),
            zero_force_n=st["zero_force_n"], peg_radius_m=peg_hole.peg_radius_m,
            step9_return=st["step9_return"],
        )
        return cls(cfg=cfg, peg_hole=peg_hole, tolerance=tolerance, uncertainty=uncertainty,
                   a_m=a_m, b_m=b_m, limits=limits, path=path, t_max_s=t_max_s,
                   bench_params=bench_params, calibrated_slope=calibrated_slope,
                   bench=SimulatedBench(bench_params), strategy=strategy,
                   seed=int(cfg["run"]["seed"]),
                   n_jobs=_v.positive_int("n_jobs", cfg["run"]["n_jobs"]),
                   progress=bool(cfg["run"]["progress"]))

    def points_m(self) -> "np.ndarray":
        """The 8 initial contact points (see :func:`~pegvib_opt.engagement.experiments.eight_points`)."""
        from ..engagement.experiments import eight_points

        return eight_points(self.a_m, self.b_m)

    def mc_args(self) -> dict[str, Any]:
        """Monte Carlo arguments shared by every experiment of the study."""
        u = self.uncertainty
        return dict(half_x_m=u.ux2_m, half_y_m=u.uy2_m, t_max_s=self.t_max_s,
                    batch=self.cfg["monte_carlo"]["batch"], n_jobs=self.n_jobs,
                    progress=self.progress)

    def strategy_for(self, cf: "pd.DataFrame", c_eff: float,
                     c33_id: float) -> "tuple[StrategyParams, float]":
        """The strategy with F_z,s ("measured" or given) and the Eq 4.3 compliance
        ("effective" from the press test, "identified" mount c33, or given in m/N)."""
        from .. import _validate as _v
        from ..engagement import experiments as ex
        from ..errors import ParameterError
        from ..units import MM as _MM

        st = self.cfg["strategy"]
        fzs_measured = ex.measured_f_zs(cf, self.a_m / _MM)
        if st["f_zs_n"] == "measured" and not math.isfinite(fzs_measured):
            raise ParameterError(f"[contact_force] amplitudes_mm must include the study "
                                 f"amplitude {self.a_m / _MM:.3f} mm (within 0.05 mm) when "
                                 f"[strategy] f_zs_n = 'measured'; or give f_zs_n in N")
        fzs = fzs_measured if st["f_zs_n"] == "measured" else _v.positive("f_zs_n", st["f_zs_n"])
        c33 = {"effective": c_eff, "identified": c33_id}.get(st["c33"])
        c33 = c33 if c33 is not None else _v.positive("c33", st["c33"])
        return self.strategy.replace(f_zs_n=fzs, c33_m_per_n=c33), fzs

    # ---- what the experiments read of the file (named, SI where a library call takes SI)
    @property
    def engines(self) -> Engines:
        """``[engines]`` (the MuJoCo comparison) as its frozen, validated section (offsets and
        amplitudes in mm, as the paper's figures)."""
        return Engines(**self.cfg["engines"])

    @property
    def compliance_n_records(self) -> int:
        return self.cfg["compliance"]["n_records"]

    @property
    def compliance_n_few(self) -> int:
        return self.cfg["compliance"]["n_few"]

    @property
    def compliance_n_few_seeds(self) -> int:
        return self.cfg["compliance"]["n_few_seeds"]

    @property
    def press_offset_m(self) -> tuple[float, ...]:
        """``[press_test] offset_mm`` in m."""
        from ..units import MM as _MM

        return tuple(float(x) * _MM for x in self.cfg["press_test"]["offset_mm"])

    @property
    def press_depths_m(self) -> list[float]:
        """``[press_test] depths_mm`` in m."""
        from ..units import MM as _MM

        return [float(x) * _MM for x in self.cfg["press_test"]["depths_mm"]]

    @property
    def contact_amplitudes_mm(self) -> list[float]:
        return self.cfg["contact_force"]["amplitudes_mm"]

    @property
    def contact_omegas_rad_s(self) -> list[float]:
        return self.cfg["contact_force"]["omegas_rad_s"]

    @property
    def contact_depth_mm(self) -> float:
        return self.cfg["contact_force"]["depth_mm"]

    @property
    def contact_depth_m(self) -> float:
        from ..units import MM as _MM

        return self.cfg["contact_force"]["depth_mm"] * _MM

    @property
    def contact_duration_s(self) -> float:
        return self.cfg["contact_force"]["duration_s"]

    @property
    def bands_friction_coefficients(self) -> list[float]:
        return self.cfg["bands"]["friction_coefficient"]

    @property
    def bands_center_heights_m(self) -> list[float]:
        """``[bands] center_height_mm`` in m."""
        from ..units import MM as _MM

        return [float(h) * _MM for h in self.cfg["bands"]["center_height_mm"]]

    @property
    def bands_slope_scales(self) -> list[float]:
        return self.cfg["bands"]["slope_scale"]

    @property
    def mc_n_trials(self) -> int:
        return self.cfg["monte_carlo"]["n_trials"]

    @property
    def n_ablation_trials(self) -> int:
        return self.cfg["monte_carlo"]["n_ablation_trials"]

    @property
    def c33_is_effective(self) -> bool:
        """``[strategy] c33 = "effective"`` (the ablation then also runs the mount c33)."""
        return self.cfg["strategy"]["c33"] == "effective"

    @property
    def readings_zero_force_n(self) -> list[float]:
        return self.cfg["readings"]["zero_force_n"]

    @property
    def readings_n_trials(self) -> int:
        return self.cfg["readings"]["n_trials"]

    @property
    def convergence_step_fractions(self) -> list[float]:
        return self.cfg["convergence"]["step_fractions"]

    @property
    def convergence_n_trials(self) -> int:
        return self.cfg["convergence"]["n_trials"]

    @property
    def convergence_converged_n_trials(self) -> int:
        return self.cfg["convergence"]["converged_n_trials"]

    @property
    def sensitivity_n_trials(self) -> int:
        return self.cfg["sensitivity"]["n_trials"]

    @property
    def sensitivity_angular_error_max_deg(self) -> list[float]:
        return self.cfg["sensitivity"]["angular_error_max_deg"]

    @property
    def sensitivity_safety_factors(self) -> list[float]:
        return self.cfg["sensitivity"]["safety_factor"]

    @property
    def sensitivity_omega_scales(self) -> list[float]:
        return self.cfg["sensitivity"]["omega_scale"]


def settings(raw: Mapping[str, Any], *, progress: bool | None = None) -> EngagementSettings:
    """Validate ``raw`` (the parsed TOML) against the schema, fill every default, parse.
    ``progress`` (when given) overrides ``[run] progress``."""
    from . import load_study_config

    cfg = load_study_config("engagement", raw)
    if progress is not None:
        cfg["run"]["progress"] = bool(progress)
    return EngagementSettings.from_config(cfg)


__all__ = ["EngagementConfig", "EngagementSettings", "settings", "trial_samples",
           "MAX_SAMPLES_PER_TRIAL", "choice"]
