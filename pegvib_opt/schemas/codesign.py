"""Schema of the co-design study file (``configs/codesign.toml``, issue 11).

Lengths in mm and angles in degrees where the paper uses them; SI otherwise. The
library re-checks every value when it builds the design problem.
"""

from typing import Literal, Optional

from pydantic import Field, StrictBool, StrictFloat, StrictInt, model_validator

from ._base import IntChoice, PairOf, Real, Section, choice, integer, num, pair, seed
from .impact import Robot

Opt = Optional  # noqa: UP045 - evaluated at runtime on py3.10

#: largest grid of the exhaustive check (search points α × w × k × θ)
MAX_GRID_POINTS = 200_000


class Parts(Section):
    hole_radius_mm: StrictFloat = num(12.7, gt=0, le=1000, unit="mm")
    peg_radius_mm: StrictFloat = num(12.65, gt=0, le=1000, unit="mm")
    alpha_deg: PairOf(gt=0, lt=90) = pair([15.0, 75.0], gt=0, lt=90, unit="deg")
    chamfer_width_mm: PairOf(gt=0, le=100) = pair([0.5, 4.0], gt=0, le=100, unit="mm")
    chamfer_height_max_mm: StrictFloat = num(4.0, gt=0, le=100, unit="mm")

    @model_validator(mode="after")
    def _peg_fits(self):
        if not self.peg_radius_mm < self.hole_radius_mm:
            raise ValueError(f"peg_radius_mm must be < hole_radius_mm = {self.hole_radius_mm:g} "
                             f"(got {self.peg_radius_mm:g})")
        return self


class Search(Section):
    uncertainty_half_mm: StrictFloat = num(5.59, gt=0, le=1000, unit="mm")
    k: PairOf(gt=0, le=10) = pair([0.5, 1.5], gt=0, le=10)
    theta_deg: PairOf(ge=-360, le=360) = pair([0.0, 180.0], ge=-360, le=360, unit="deg")
    omega_rad_s: PairOf(gt=0, le=1000) = pair([0.5, 20.0], gt=0, le=1000, unit="rad/s")
    omega_fraction: StrictFloat = num(1.0, gt=0, le=1)
    delay_s: StrictFloat = num(0.19, gt=0, le=100, unit="s")
    natural_frequency_rad_s: Opt[Real(gt=0, le=1e6)] = Field(
        None, description="a number in (0, 1e6] rad/s (omit it: not limiting)")
    t_max_s: StrictFloat = num(60.0, gt=0, le=3600, unit="s")
    resolution_div: StrictInt = integer(40, ge=4, le=400)
    safety_factor: StrictFloat = num(1.0, ge=1, le=10)
    statistic: Literal["p95", "mean", "median", "worst"] = choice(
        "p95", ("p95", "mean", "median", "worst"))


class Impact(Section):
    e: StrictFloat = num(0.3, ge=0, le=1)
    mu: StrictFloat = num(0.2, ge=0, le=2)
    mu_prime: Opt[Real(ge=0, le=2)] = Field(None, description="a number in [0, 2] "
                                            "(omit it to use mu)")
    insertion_speed_m_s: StrictFloat = num(0.05, gt=0, le=10, unit="m/s")
    dx_m: StrictFloat = num(0.0, ge=-1, le=1, unit="m")
    dy_m: StrictFloat = num(0.0, ge=-1, le=1, unit="m")
    phi_nominal_deg: StrictFloat = num(45.0, ge=-360, le=360, unit="deg")
    n_phi: StrictInt = integer(72, ge=4, le=3600)
    gamma_escape_deg: StrictFloat = num(90.0, gt=0, le=180, unit="deg")
    allow_energy_gain: StrictBool = Field(
        False, description="true or false: false (default) counts a φ sample whose impact "
        "would add kinetic energy (possible with the paper's friction law as printed) as "
        "invalid, so the design is infeasible; true keeps it in the worst case")
    impact_law: Literal["paper", "stronge"] = Field(
        "paper", description="one of 'paper' (Eqs 2.11-2.14 as printed) or 'stronge' (Stronge's "
        "energetic law with Coulomb stick-slip; mu_prime must be omitted or equal mu)")


class Placement(Section):
    x_range_m: PairOf(ge=-10, le=10) = pair([0.2, 0.85], ge=-10, le=10, unit="m")
    y_range_m: PairOf(ge=-10, le=10) = pair([-0.6, 0.6], ge=-10, le=10, unit="m")
    theta2_min_deg: StrictFloat = num(15.0, gt=0, lt=90, unit="deg")
    objective: Literal["Pn", "gamma", "weighted"] = choice("Pn", ("Pn", "gamma", "weighted"))
    n_phi: StrictInt = integer(24, ge=4, le=720)
    n_starts: StrictInt = integer(2, ge=1, le=100)


class Optuna(Section):
    n_trials: StrictInt = integer(400, ge=1, le=1_000_000)
    population_size: StrictInt = integer(40, ge=2, le=10_000)
    seed: StrictInt = seed(0)
    alpha_step_deg: StrictFloat = num(5.0, gt=0, le=90, unit="deg")
    width_step_mm: StrictFloat = num(0.1, gt=0, le=100, unit="mm")
    omega_mode: Literal["max_feasible", "search"] = choice("max_feasible",
                                                           ("max_feasible", "search"))
    polish_trials: StrictInt = integer(60, ge=0, le=100_000)
    polish_restarts: StrictInt = integer(3, ge=1, le=100)
    polish_nm_evals: StrictInt = integer(60, ge=0, le=100_000)
    storage: str = Field("", description="a string: empty for <out>/optuna.journal, or an "
                                         "Optuna storage URL")


class Grid(Section):
    alpha_deg: list[Real(gt=0, lt=90)] = Field(
        default_factory=lambda: [15.0, 75.0, 5.0], min_length=3, max_length=3,
        description="[start, stop, step] in degrees")
    chamfer_width_mm: list[Real(gt=0, le=100)] = Field(
        default_factory=lambda: [0.5, 4.0, 0.5], min_length=3, max_length=3,
        description="[start, stop, step] in mm")
    k: list[Real(gt=0, le=10)] = Field(default_factory=lambda: [0.5, 1.5, 0.1], min_length=3,
                                       max_length=3, description="[start, stop, step]")
    theta_deg: list[Real(ge=-360, le=360)] = Field(
        default_factory=lambda: [0.0, 180.0, 30.0], min_length=3, max_length=3,
        description="[start, stop, step] in degrees")
    n_xy: StrictInt = integer(21, ge=2, le=201)
    n_theta4: StrictInt = integer(4, ge=1, le=360)
    rtol: StrictFloat = num(0.02, ge=0, le=1)
    tie_rtol: StrictFloat = num(0.005, ge=0, le=1)

    @model_validator(mode="after")
    def _budget(self):
        n = 1
        for name in ("alpha_deg", "chamfer_width_mm", "k", "theta_deg"):
            a, b, st = getattr(self, name)
            if not (st > 0 and b >= a):
                raise ValueError(f"grid.{name} = [start, stop, step]: start must be <= stop "
                                 f"and step must be > 0 (got {[a, b, st]})")
            n *= int((b - a) / st + 1e-9) + 1
        if n > MAX_GRID_POINTS:
            raise ValueError(f"the grid has {n} search points; the work budget is "
                             f"{MAX_GRID_POINTS}")
        return self


class Paper(Section):
    alpha_deg: StrictFloat = num(45.0, gt=0, lt=90, unit="deg")
    chamfer_width_mm: StrictFloat = num(2.2, gt=0, le=100, unit="mm")
    omega_rad_s: StrictFloat = num(4.0, gt=0, le=1000, unit="rad/s")
    k: StrictFloat = num(1.1, gt=0, le=10)
    theta_deg: StrictFloat = num(0.0, ge=-360, le=360, unit="deg")
    hole_x_m: StrictFloat = num(0.5, ge=-10, le=10, unit="m")
    hole_y_m: StrictFloat = num(0.4, ge=-10, le=10, unit="m")
    elbow: IntChoice(1, -1) = Field(1, description="1 or -1 (an integer)")
    theta4_deg: StrictFloat = num(0.0, ge=-360, le=360, unit="deg")


class Run(Section):
    n_jobs: StrictInt = integer(2, ge=1, le=256)


class CodesignConfig(Section):
    """The whole study file; every section and key optional."""

    parts: Parts = Field(default_factory=Parts, description="a table")
    search: Search = Field(default_factory=Search, description="a table")
    impact: Impact = Field(default_factory=Impact, description="a table")
    robot: Robot = Field(default_factory=Robot, description="a table")
    placement: Placement = Field(default_factory=Placement, description="a table")
    optuna: Optuna = Field(default_factory=Optuna, description="a table")
    grid: Grid = Field(default_factory=Grid, description="a table")
    paper: Paper = Field(default_factory=Paper, description="a table")
    run: Run = Field(default_factory=Run, description="a table")

    def to_config(self) -> dict:
        out = self.model_dump()
        out["robot"] = self.robot.model_dump(exclude_none=True)
        return out


__all__ = ["CodesignConfig"]
