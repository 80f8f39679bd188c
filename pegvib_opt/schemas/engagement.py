"""Schema of the chapter-4 engagement study file (``configs/engagement.toml``).

Units: mm, N, s, rad/s, degrees (the library is SI inside). The work budget of a
trial (sensor samples) and of the whole study is checked here, before any
computation, and the error gives the estimate.
"""

from typing import Literal

from pydantic import Field, StrictBool, StrictFloat, StrictInt, model_validator

from ..engagement.budget import MAX_SAMPLES_PER_TRIAL as MAX_SAMPLES_PER_TRIAL
from ..engagement.budget import trial_samples as trial_samples
from ._base import Real, Section, choice, flag, integer, num, nums, seed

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
    center_height_mm: list[Real(ge=0, le=1000)] = nums([30.0, 70.0], ge=0, le=1000,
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


__all__ = ["EngagementConfig", "trial_samples", "MAX_SAMPLES_PER_TRIAL", "choice"]
