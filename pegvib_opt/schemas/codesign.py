"""Schema of the co-design study file (``configs/codesign.toml``, issue 11), and what
the workflow sees of it: :func:`settings` validates and completes the file against the
schema (the single source of every default) and parses it once into
:class:`CodesignSettings` (frozen): the design problem, the solver's and the
verification's settings and the paper's design (each also on its own:
:func:`problem`, :func:`solver_settings`, :func:`verify_settings`, :func:`paper_design`).

Lengths in mm and angles in degrees where the paper uses them; SI otherwise. The
library re-checks every value when it builds the design problem. (The science modules
are imported only when a builder runs, so validating a file stays light.)
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Optional

from pydantic import Field, StrictBool, StrictFloat, StrictInt, model_validator

from ._base import IntChoice, PairOf, Real, Section, choice, integer, num, pair, seed
from .impact import Robot

if TYPE_CHECKING:
    from pathlib import Path

    from ..codesign.problem import CoDesignProblem, Design
    from ..codesign.solve import SolverSettings
    from ..codesign.verify import VerifySettings

Opt = Optional  # noqa: UP045 - evaluated at runtime on py3.10

#: largest sample of the verification search
MAX_VERIFY_POINTS = 200_000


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
        None, description="a number in (0, 1e6] rad/s (omit it: sqrt(mount_stiffness_n_m / "
        "mount_mass_kg))")
    mount_stiffness_n_m: StrictFloat = num(40_000.0, gt=0, le=1e10, unit="N/m")
    mount_mass_kg: StrictFloat = num(5.0, gt=0, le=1e5, unit="kg")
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
    moving_hole: StrictBool = Field(
        True, description="true or false: true (default) evaluates the impact with the "
        "table's velocity at first contact (relative velocity); false with the hole at rest")
    contact_spread_deg: StrictFloat = num(180.0, ge=0, le=180, unit="deg")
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
    n_trials: StrictInt = integer(600, ge=1, le=1_000_000)
    population_size: StrictInt = integer(40, ge=2, le=10_000)
    seed: StrictInt = seed(0)
    alpha_step_deg: StrictFloat = num(2.5, gt=0, le=90, unit="deg")
    width_step_mm: StrictFloat = num(0.0, ge=0, le=100, unit="mm")
    omega_mode: Literal["range", "max_feasible", "search"] = choice(
        "range", ("range", "max_feasible", "search"))
    polish_trials: StrictInt = integer(30, ge=0, le=100_000)
    polish_restarts: StrictInt = integer(3, ge=1, le=100)
    polish_nm_evals: StrictInt = integer(30, ge=0, le=100_000)
    polish_k_scan: StrictInt = integer(8, ge=0, le=10_000)
    n_sample: StrictInt = integer(512, ge=0, le=1_000_000)
    storage: str = Field("", description="a string: empty for <out>/optuna.journal, or an "
                                         "Optuna storage URL")


class Verify(Section):
    grid_width_levels: StrictInt = integer(3, ge=1, le=50)
    grid_k: list[Real(gt=0, le=10)] = Field(default_factory=lambda: [0.8, 1.15, 1.45],
                                            min_length=1, max_length=50,
                                            description="1 to 50 numbers in (0, 10]")
    grid_theta_deg: list[Real(ge=-360, le=360)] = Field(
        default_factory=lambda: [0.0], min_length=1, max_length=50,
        description="1 to 50 numbers in [-360, 360] deg")
    grid_u: list[Real(ge=0, le=1)] = Field(default_factory=lambda: [0.0, 0.5, 1.0],
                                           min_length=1, max_length=50,
                                           description="1 to 50 numbers in [0, 1]")
    n_sobol: StrictInt = integer(512, ge=0, le=MAX_VERIFY_POINTS)
    n_random_placement: StrictInt = integer(256, ge=0, le=MAX_VERIFY_POINTS)
    seed: StrictInt = seed(1)
    margin_target: StrictFloat = num(0.005, ge=0, le=1)


class Bench(Section):
    n_trials: StrictInt = integer(500, ge=0, le=100_000)
    n_knees: StrictInt = integer(3, ge=0, le=10)
    seed: StrictInt = seed(23)
    batch: StrictInt = integer(25, ge=1, le=10_000)


class Law(Section):
    n_points: StrictInt = integer(12, ge=0, le=10_000)
    polish_nm_evals: StrictInt = integer(8, ge=0, le=10_000)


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
    verify: Verify = Field(default_factory=Verify, description="a table")
    bench: Bench = Field(default_factory=Bench, description="a table")
    law: Law = Field(default_factory=Law, description="a table")
    paper: Paper = Field(default_factory=Paper, description="a table")
    run: Run = Field(default_factory=Run, description="a table")

    def to_config(self) -> dict:
        out = self.model_dump()
        out["robot"] = self.robot.model_dump(exclude_none=True)
        return out


# ---------------------------------------------------------------- the parsed settings
def complete(raw: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The whole file validated through the schema, every default filled in; robot
    overrides checked against ScaraParameters."""
    from ..impact.scara import ScaraParameters
    from . import load_study_config

    out = load_study_config("codesign", raw)
    ScaraParameters().replace(**out["robot"])
    return out


def _pair(name, v) -> tuple[float, float]:
    from .. import _validate as _v
    from ..errors import ParameterError

    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ParameterError(f"{name} must be [low, high] (got {v!r})")
    return float(_v.finite(f"{name}[0]", v[0])), float(_v.finite(f"{name}[1]", v[1]))


def problem(c: Mapping[str, Any]) -> "CoDesignProblem":
    """The design problem of a completed study configuration (:func:`complete`)."""
    from .. import _validate as _v
    from ..codesign.problem import CoDesignProblem
    from ..geometry import Uncertainty
    from ..impact.placement import ImpactConditions
    from ..impact.scara import ScaraParameters
    from ..units import DEG, MM

    pa, se, im, pl = c["parts"], c["search"], c["impact"], c["placement"]
    a = _pair("parts.alpha_deg", pa["alpha_deg"])
    w = _pair("parts.chamfer_width_mm", pa["chamfer_width_mm"])
    cond = ImpactConditions(e=im["e"], mu=im["mu"], mu_prime=im["mu_prime"], dx_m=im["dx_m"],
                            dy_m=im["dy_m"], insertion_speed_m_s=im["insertion_speed_m_s"],
                            params=ScaraParameters().replace(**c["robot"]),
                            allow_energy_gain=im["allow_energy_gain"], impact_law=im["impact_law"])
    return CoDesignProblem(
        hole_radius_m=_v.positive("parts.hole_radius_mm", pa["hole_radius_mm"]) * MM,
        peg_radius_m=_v.positive("parts.peg_radius_mm", pa["peg_radius_mm"]) * MM,
        alpha_range_rad=(a[0] * DEG, a[1] * DEG), chamfer_width_range_m=(w[0] * MM, w[1] * MM),
        chamfer_height_max_m=_v.positive("parts.chamfer_height_max_mm",
                                         pa["chamfer_height_max_mm"]) * MM,
        uncertainty=Uncertainty.symmetric_mm(se["uncertainty_half_mm"]),
        k_range=_pair("search.k", se["k"]),
        theta_range_rad=tuple(x * DEG for x in _pair("search.theta_deg", se["theta_deg"])),
        omega_range_rad_s=_pair("search.omega_rad_s", se["omega_rad_s"]),
        omega_fraction=se["omega_fraction"], delay_s=se["delay_s"],
        natural_frequency_rad_s=se["natural_frequency_rad_s"],
        mount_stiffness_n_m=se["mount_stiffness_n_m"], mount_mass_kg=se["mount_mass_kg"],
        moving_hole=im["moving_hole"], contact_spread_deg=im["contact_spread_deg"],
        t_max_s=se["t_max_s"],
        resolution_div=se["resolution_div"], safety_factor=se["safety_factor"],
        statistic=se["statistic"], cond=cond,
        phi_nominal_rad=_v.finite("impact.phi_nominal_deg", im["phi_nominal_deg"]) * DEG,
        n_phi=im["n_phi"], gamma_escape_rad=_v.finite("impact.gamma_escape_deg",
                                                      im["gamma_escape_deg"]) * DEG,
        x_range_m=_pair("placement.x_range_m", pl["x_range_m"]),
        y_range_m=_pair("placement.y_range_m", pl["y_range_m"]),
        theta2_min_deg=pl["theta2_min_deg"])


def solver_settings(c: Mapping[str, Any]) -> "SolverSettings":
    """The outer search's settings of a completed study configuration."""
    from ..codesign.solve import SolverSettings

    o, pl = c["optuna"], c["placement"]
    return SolverSettings(n_trials=o["n_trials"], population_size=o["population_size"],
                          seed=o["seed"], alpha_step_deg=o["alpha_step_deg"],
                          width_step_mm=o["width_step_mm"], omega_mode=o["omega_mode"],
                          placement_objective=pl["objective"], placement_n_phi=pl["n_phi"],
                          placement_n_starts=pl["n_starts"], polish_trials=o["polish_trials"],
                          polish_restarts=o["polish_restarts"], polish_nm_evals=o["polish_nm_evals"],
                          polish_k_scan=o["polish_k_scan"], n_sample=o["n_sample"])


def paper_design(c: Mapping[str, Any]) -> "Design":
    """The paper's design (``[paper]``) of a completed study configuration."""
    from ..codesign.problem import Design

    return Design.from_units(**c["paper"])


def verify_settings(c: Mapping[str, Any]) -> "VerifySettings":
    """The verification search's settings of a completed study configuration."""
    from ..codesign.verify import VerifySettings

    v = c["verify"]
    return VerifySettings(grid_width_levels=v["grid_width_levels"], grid_k=tuple(v["grid_k"]),
                          grid_theta_deg=tuple(v["grid_theta_deg"]), grid_u=tuple(v["grid_u"]),
                          n_sobol=v["n_sobol"], n_random_placement=v["n_random_placement"],
                          seed=v["seed"], margin_target=v["margin_target"])


@dataclass(frozen=True)
class CodesignSettings:
    """The study, parsed once: the design problem, the solver's and the verification's
    settings, the paper's design and the worker count."""

    cfg: dict[str, dict[str, Any]]
    problem: "CoDesignProblem"
    solver: "SolverSettings"
    paper: "Design"
    verify: "VerifySettings"
    n_jobs: int

    @property
    def bench(self) -> "BenchPlan":
        """``[bench]``: the chapter-4 bench runs of the paper's design and the knees."""
        b = self.cfg["bench"]
        return BenchPlan(n_trials=b["n_trials"], n_knees=b["n_knees"], seed=b["seed"],
                         batch=b["batch"])

    @property
    def law_n_points(self) -> int:
        """``[law] n_points``: front points re-evaluated under the other impact law (0: none)."""
        return self.cfg["law"]["n_points"]

    @property
    def law_polish_nm_evals(self) -> int:
        """``[law] polish_nm_evals``: Nelder–Mead evaluations of the knee's polish under it."""
        return self.cfg["law"]["polish_nm_evals"]

    def optuna_storage(self, out: "Path") -> str:
        """``[optuna] storage``, or (empty) the journal file ``optuna.journal`` in ``out``."""
        return self.cfg["optuna"]["storage"] or str((out / "optuna.journal").resolve())


@dataclass(frozen=True)
class BenchPlan:
    """The bench section: ``n_trials`` random starts per design (0: no bench), the paper's
    design and up to ``n_knees`` knees, the Monte Carlo's ``seed`` and ``batch``."""

    n_trials: int
    n_knees: int
    seed: int
    batch: int


def settings(raw: Mapping[str, Any]) -> CodesignSettings:
    """Validate ``raw`` (the parsed TOML) against the schema, fill every default, parse."""
    from .. import _validate as _v

    c = complete(raw)
    return CodesignSettings(cfg=c, problem=problem(c), solver=solver_settings(c),
                            paper=paper_design(c), verify=verify_settings(c),
                            n_jobs=_v.positive_int("run.n_jobs", c["run"]["n_jobs"]))


__all__ = ["CodesignConfig", "CodesignSettings", "BenchPlan", "settings", "complete", "problem",
           "solver_settings", "paper_design", "verify_settings"]
