"""Schema of the chapter-2 placement-optimisation file (``configs/placement.toml``), and
what the workflow sees of it: :func:`settings` validates and completes the file against
the schema (the single source of every default) and parses it into
:class:`PlacementSettings` (frozen): the impact conditions of ``[conditions]`` and of
each scenario.

Angles in degrees; SI otherwise. ``[scenarios]`` is a set of named overrides of
``[conditions]``: when a file gives it, it replaces the default set as a whole. (The
science modules are imported only when :func:`settings` runs, so validating a file
stays light.)
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Optional

from pydantic import Field, StrictBool, StrictFloat, StrictInt, model_validator

from ._base import Int, Name, PairOf, Real, Section, integer, num, nums, pair, seed
from .impact import Robot

if TYPE_CHECKING:
    from ..impact.configuration import ImpactConditions

Opt = Optional  # noqa: UP045 - evaluated at runtime on py3.10

#: largest dense-grid check grid_n³ (per elbow branch) the configuration study may ask for
MAX_CONFIGURATION_GRID = 2_000_000
#: largest workspace map map_n_xy² × map_n_theta4 × n_phi evaluations per scenario
MAX_PLACEMENT_EVALUATIONS = 50_000_000


class Conditions(Section):
    e: StrictFloat = num(0.3, ge=0, le=1)
    mu: StrictFloat = num(0.2, ge=0, le=2)
    mu_prime: Opt[Real(ge=0, le=2)] = Field(None, description="a number in [0, 2] "
                                            "(omit it to use mu)")
    phi_deg: StrictFloat = num(45.0, ge=-360, le=360, unit="deg")
    alpha_deg: StrictFloat = num(45.0, gt=0, lt=90, unit="deg")
    insertion_speed_m_s: StrictFloat = num(0.05, gt=0, le=10, unit="m/s")
    dx_m: StrictFloat = num(0.0, ge=-1, le=1, unit="m")
    dy_m: StrictFloat = num(0.0, ge=-1, le=1, unit="m")
    allow_energy_gain: StrictBool = Field(True, description="true (the paper's friction law as "
                                          "printed, energy gains marked) or false (optimise over "
                                          "energy-conserving impacts only)")
    impact_law: Literal["paper", "stronge"] = Field(
        "paper", description="one of 'paper' (Eqs 2.11-2.14) or 'stronge' (Stronge's energetic "
        "stick-slip law: the study refuses it before any work, see study-impact's law_comparison)")


class Scenario(Section):
    """Overrides of [conditions] for one scenario (only the keys given)."""

    e: Opt[Real(ge=0, le=1)] = num(None, ge=0, le=1)
    mu: Opt[Real(ge=0, le=2)] = num(None, ge=0, le=2)
    mu_prime: Opt[Real(ge=0, le=2)] = num(None, ge=0, le=2)
    phi_deg: Opt[Real(ge=-360, le=360)] = num(None, ge=-360, le=360, unit="deg")
    alpha_deg: Opt[Real(gt=0, lt=90)] = num(None, gt=0, lt=90, unit="deg")
    insertion_speed_m_s: Opt[Real(gt=0, le=10)] = num(None, gt=0, le=10, unit="m/s")
    dx_m: Opt[Real(ge=-1, le=1)] = num(None, ge=-1, le=1, unit="m")
    dy_m: Opt[Real(ge=-1, le=1)] = num(None, ge=-1, le=1, unit="m")


class Configuration(Section):
    theta2_deg: PairOf(gt=0, lt=180) = pair([15.0, 165.0], gt=0, lt=180, unit="deg")
    theta4_deg: PairOf(ge=-360, le=360) = pair([-180.0, 180.0], ge=-360, le=360, unit="deg")
    alpha_deg: PairOf(gt=0, lt=90) = pair([15.0, 75.0], gt=0, lt=90, unit="deg")
    objectives: list[Literal["Pn", "gamma", "weighted"]] = nums(
        ["Pn", "gamma", "weighted"], max_length=3, kind="of 'Pn', 'gamma', 'weighted'")
    weight: StrictFloat = num(0.5, ge=0, le=1)
    Pn_ref_Ns: StrictFloat = num(0.6, gt=0, le=1000, unit="N s")
    gamma_ref_deg: StrictFloat = num(45.0, gt=0, le=90, unit="deg")
    n_starts: StrictInt = integer(6, ge=1, le=1000)
    seed: StrictInt = seed(0)
    pareto_points: StrictInt = integer(12, ge=2, le=1000)
    pareto_fixed_alpha_deg: StrictFloat = num(45.0, gt=0, lt=90, unit="deg")
    grid_n: StrictInt = integer(25, ge=2, le=125)


class Placement(Section):
    x_range_m: PairOf(ge=-10, le=10) = pair([0.2, 0.85], ge=-10, le=10, unit="m")
    y_range_m: PairOf(ge=-10, le=10) = pair([-0.6, 0.6], ge=-10, le=10, unit="m")
    theta2_min_deg: StrictFloat = num(15.0, gt=0, lt=90, unit="deg")
    n_phi: StrictInt = integer(24, ge=1, le=3600)
    objectives: list[Literal["Pn", "gamma"]] = nums(["Pn", "gamma"], max_length=2,
                                                   kind="of 'Pn', 'gamma'")
    n_starts: StrictInt = integer(6, ge=1, le=1000)
    seed: StrictInt = seed(0)
    map_n_xy: StrictInt = integer(41, ge=2, le=401)
    map_n_theta4: StrictInt = integer(24, ge=1, le=720)
    check_n_phi: StrictInt = integer(720, ge=8, le=36_000)
    refine: StrictBool = Field(True, description="true or false")

    @model_validator(mode="after")
    def _budget(self):
        n = self.map_n_xy**2 * self.map_n_theta4 * self.n_phi
        if n > MAX_PLACEMENT_EVALUATIONS:
            raise ValueError(f"the workspace map needs map_n_xy² × map_n_theta4 × n_phi = {n} "
                             f"impact evaluations per scenario; the work budget is "
                             f"{MAX_PLACEMENT_EVALUATIONS}")
        return self


def _default_scenarios() -> dict[str, Scenario]:
    return {"on_axis": Scenario(dx_m=0.0, dy_m=0.0),
            "offset_30mm": Scenario(dx_m=0.03, dy_m=0.0)}


class PlacementConfig(Section):
    """The whole study file; every section and key optional."""

    conditions: Conditions = Field(default_factory=Conditions, description="a table")
    robot: Robot = Field(default_factory=Robot, description="a table")
    configuration: Configuration = Field(default_factory=Configuration, description="a table")
    placement: Placement = Field(default_factory=Placement, description="a table")
    scenarios: dict[Name, Scenario] = Field(default_factory=_default_scenarios, min_length=1,
                                           description="a table of at least one named scenario")

    def to_config(self) -> dict:
        out = self.model_dump()
        out["robot"] = self.robot.model_dump(exclude_none=True)
        out["scenarios"] = {k: v.model_dump(exclude_none=True) for k, v in self.scenarios.items()}
        return out


# ---------------------------------------------------------------- the parsed settings
def conditions(c: Mapping[str, Any], robot: Mapping[str, Any]) -> "ImpactConditions":
    """The impact conditions of a ``[conditions]`` table (or a scenario merged into it)."""
    from .. import _validate as _v
    from ..impact.configuration import ImpactConditions
    from ..impact.scara import ScaraParameters
    from ..units import DEG

    return ImpactConditions(e=c["e"], mu=c["mu"], mu_prime=c["mu_prime"], phi_rad=c["phi_deg"] * DEG,
                            dx_m=c["dx_m"], dy_m=c["dy_m"], insertion_speed_m_s=c["insertion_speed_m_s"],
                            alpha_rad=_v.in_range("conditions.alpha_deg", c["alpha_deg"], 0, 90,
                                                  lo_open=True, hi_open=True) * DEG,
                            params=ScaraParameters().replace(**robot),
                            allow_energy_gain=c["allow_energy_gain"], impact_law=c["impact_law"])


@dataclass(frozen=True)
class PlacementSettings:
    """The study, parsed once: the completed configuration and the impact conditions of
    ``[conditions]`` (the configuration study's)."""

    cfg: dict[str, Any]
    cond: "ImpactConditions"

    def scenario(self, overrides: Mapping[str, Any]) -> "ImpactConditions":
        """The conditions of one scenario: ``[conditions]`` with its overrides."""
        cc = dict(self.cfg["conditions"])
        cc.update(overrides)
        return conditions(cc, self.cfg["robot"])


def settings(raw: Mapping[str, Any]) -> PlacementSettings:
    """Validate ``raw`` (the parsed TOML) against the schema, fill every default, parse.
    Stronge's law is refused here, before any work: the min-max placement NLP and its
    workspace maps (millions of impacts) need the paper's smooth, closed-form law."""
    from ..errors import ParameterError
    from . import load_study_config

    cfg = load_study_config("placement", raw)
    if cfg["conditions"]["impact_law"] != "paper":
        raise ParameterError(
            "conditions.impact_law = 'stronge' is not available in optimise-placement (its min-max "
            "placement NLP needs the paper's smooth law and its maps ~10^6 impacts); the placement under "
            "both laws is in study-impact's law_comparison.csv, and optimise_configuration and the "
            "co-design run under either law")
    return PlacementSettings(cfg=cfg, cond=conditions(cfg["conditions"], cfg["robot"]))


__all__ = ["PlacementConfig", "PlacementSettings", "settings", "conditions", "Int"]
