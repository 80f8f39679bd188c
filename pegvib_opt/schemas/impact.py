"""Schema of the chapter-2 impact study file (``configs/impact.toml``) and the pieces the
placement schema shares (robot overrides, impact conditions), and what the workflow
sees of it: :func:`settings` validates and completes the file against the schema (the
single source of every default) and parses it into :class:`ImpactSettings` (frozen):
the robot, the sweep setting of either impact law and the nominal point.

Angles in degrees; SI otherwise. (The science modules the settings need are imported
only when :func:`settings` runs, so validating a file stays light.)
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Optional

from pydantic import Field, StrictBool, StrictFloat, StrictInt, model_validator

from ..impact.nominal import NOMINAL_POINT as _N
from ._base import PairOf, Real, Section, flag, integer, num, pair, seed

if TYPE_CHECKING:
    from ..impact.scara import ScaraParameters
    from ..impact.sweeps import SweepSetting

Opt = Optional  # noqa: UP045 - pydantic evaluates these annotations at runtime on py3.10


def _opt(gt=None, ge=None, lt=None, le=None, unit: str = "") -> object:
    return num(None, gt=gt, ge=ge, lt=lt, le=le, unit=unit)


class Robot(Section):
    """Overrides of Table 2.2 / ``ScaraParameters`` (a missing key keeps the table's value).

    The keys must be the fields of :class:`~pegvib_opt.impact.scara.ScaraParameters`
    (checked by a test)."""

    a1_m: Opt[Real(gt=0, le=10)] = _opt(gt=0, le=10, unit="m")
    a2_m: Opt[Real(gt=0, le=10)] = _opt(gt=0, le=10, unit="m")
    a3_m: Opt[Real(gt=0, le=10)] = _opt(gt=0, le=10, unit="m")
    r1_m: Opt[Real(gt=0, le=10)] = _opt(gt=0, le=10, unit="m")
    r2_m: Opt[Real(gt=0, le=10)] = _opt(gt=0, le=10, unit="m")
    r3_m: Opt[Real(gt=0, le=10)] = _opt(gt=0, le=10, unit="m")
    d1_m: Opt[Real(ge=-10, le=10)] = _opt(ge=-10, le=10, unit="m")
    h1_m: Opt[Real(gt=0, le=10)] = _opt(gt=0, le=10, unit="m")
    h2_m: Opt[Real(gt=0, le=10)] = _opt(gt=0, le=10, unit="m")
    m11_kg: Opt[Real(gt=0, le=1000)] = _opt(gt=0, le=1000, unit="kg")
    m12_kg: Opt[Real(gt=0, le=1000)] = _opt(gt=0, le=1000, unit="kg")
    m13_kg: Opt[Real(gt=0, le=1000)] = _opt(gt=0, le=1000, unit="kg")
    m21_kg: Opt[Real(gt=0, le=1000)] = _opt(gt=0, le=1000, unit="kg")
    m22_kg: Opt[Real(gt=0, le=1000)] = _opt(gt=0, le=1000, unit="kg")
    m23_kg: Opt[Real(gt=0, le=1000)] = _opt(gt=0, le=1000, unit="kg")
    m3_kg: Opt[Real(gt=0, le=1000)] = _opt(gt=0, le=1000, unit="kg")
    I1_kgm2: Opt[Real(ge=0, le=1000)] = _opt(ge=0, le=1000, unit="kg m^2")
    I2_kgm2: Opt[Real(ge=0, le=1000)] = _opt(ge=0, le=1000, unit="kg m^2")
    I3_kg: Opt[Real(ge=0, le=1000)] = _opt(ge=0, le=1000, unit="kg")
    I4_kgm2: Opt[Real(ge=0, le=1000)] = _opt(ge=0, le=1000, unit="kg m^2")
    ag_m: Opt[Real(ge=-10, le=10)] = _opt(ge=-10, le=10, unit="m")


class Nominal(Section):
    """The point every sweep varies around; defaults from :data:`pegvib_opt.impact.nominal.NOMINAL_POINT`."""

    theta1_deg: StrictFloat = num(_N["theta1_deg"], ge=-360, le=360, unit="deg")
    theta2_deg: StrictFloat = num(_N["theta2_deg"], ge=-360, le=360, unit="deg")
    d3_m: StrictFloat = num(_N["d3_m"], ge=-10, le=10, unit="m")
    theta4_deg: StrictFloat = num(_N["theta4_deg"], ge=-360, le=360, unit="deg")
    theta1_dot_rad_s: StrictFloat = num(_N["theta1_dot_rad_s"], ge=-100, le=100, unit="rad/s")
    theta2_dot_rad_s: StrictFloat = num(_N["theta2_dot_rad_s"], ge=-100, le=100, unit="rad/s")
    insertion_speed_m_s: StrictFloat = num(_N["insertion_speed_m_s"], gt=0, le=10, unit="m/s")
    theta4_dot_rad_s: StrictFloat = num(_N["theta4_dot_rad_s"], ge=-100, le=100, unit="rad/s")
    alpha_deg: StrictFloat = num(_N["alpha_deg"], gt=0, lt=90, unit="deg")
    phi_deg: StrictFloat = num(_N["phi_deg"], ge=-360, le=360, unit="deg")
    e: StrictFloat = num(_N["e"], ge=0, le=1)
    mu: StrictFloat = num(_N["mu"], ge=0, le=2)
    mu_prime: Opt[Real(ge=0, le=2)] = Field(None, description="a number in [0, 2] "
                                            "(omit it to use mu)")
    dx_m: StrictFloat = num(_N["dx_m"], ge=-1, le=1, unit="m")
    dy_m: StrictFloat = num(_N["dy_m"], ge=-1, le=1, unit="m")

    @model_validator(mode="after")
    def _not_singular(self):
        if abs(self.theta2_deg) % 180.0 == 0.0:
            raise ValueError(f"theta2_deg = {self.theta2_deg:g} is a stretched or folded arm "
                             "(singular); use a value away from 0 and ±180")
        return self


class Grid(Section):
    n: StrictInt = integer(41, ge=3, le=401)


class Ranges(Section):
    """[lo, hi] of every swept variable."""

    alpha_deg: PairOf(gt=0, lt=90) = pair([5.0, 85.0], gt=0, lt=90, unit="deg")
    e: PairOf(ge=0, le=1) = pair([0.0, 1.0], ge=0, le=1)
    mu: PairOf(ge=0, le=2) = pair([0.0, 1.0], ge=0, le=2)
    speed_m_s: PairOf(gt=0, le=10) = pair([0.01, 0.2], gt=0, le=10, unit="m/s")
    theta1_deg: PairOf(ge=-360, le=360) = pair([-180.0, 180.0], ge=-360, le=360, unit="deg")
    theta2_deg: PairOf(gt=0, lt=180) = pair([5.0, 175.0], gt=0, lt=180, unit="deg")
    d3_m: PairOf(ge=-10, le=10) = pair([0.0, 0.3], ge=-10, le=10, unit="m")
    theta4_deg: PairOf(ge=-360, le=360) = pair([-180.0, 180.0], ge=-360, le=360, unit="deg")
    mass_scale: PairOf(gt=0, le=100) = pair([0.25, 2.0], gt=0, le=100)
    length_scale: PairOf(gt=0, le=100) = pair([0.5, 1.5], gt=0, le=100)
    m3_kg: PairOf(gt=0, le=1000) = pair([1.0, 10.0], gt=0, le=1000, unit="kg")
    r3_m: PairOf(gt=0, le=10) = pair([0.01, 0.08], gt=0, le=10, unit="m")


class Claims(Section):
    n_random: StrictInt = integer(300, ge=1, le=100_000)
    seed: StrictInt = seed(1)
    offset_m: StrictFloat = num(0.02, ge=-1, le=1, unit="m")
    theta1_dot_rad_s: StrictFloat = num(0.1, ge=-100, le=100, unit="rad/s")


class Model(Section):
    """Which friction law: ``allow_energy_gain = true`` takes the paper's Eqs 2.12-2.13 as
    printed (they can add kinetic energy; such points are marked ``energy_gain``),
    ``false`` makes the first such point an error. ``impact_law``: the law of the main
    figures and claims (``"paper"`` or ``"stronge"``); ``compare_laws``: also run the
    other law (figures and claims in ``<out>/<law>/``) and write ``law_comparison.csv``."""

    allow_energy_gain: StrictBool = flag(True)
    impact_law: Literal["paper", "stronge"] = Field(
        "paper", description="one of 'paper' (Eqs 2.11-2.14 as printed) or 'stronge' (Stronge's "
        "energetic law with Coulomb stick-slip; mu_prime must be omitted or equal mu)")
    compare_laws: StrictBool = flag(True)


class Comparison(Section):
    """The placement optimum under both laws (contact on the joint-4 axis, where only the
    hole's distance from the base axis matters): a radius scan with ``n_radius`` points per
    elbow branch, the worst case over ``n_phi`` φ samples, then a bounded 1-D refinement."""

    n_radius: StrictInt = integer(41, ge=5, le=2001)
    n_phi: StrictInt = integer(36, ge=4, le=3600)
    theta2_min_deg: StrictFloat = num(15.0, gt=0, lt=90, unit="deg")
    n_check: StrictInt = integer(360, ge=8, le=36_000)


class ImpactConfig(Section):
    """The whole study file; every section and key optional."""

    nominal: Nominal = Field(default_factory=Nominal, description="a table")
    robot: Robot = Field(default_factory=Robot, description="a table")
    grid: Grid = Field(default_factory=Grid, description="a table")
    ranges: Ranges = Field(default_factory=Ranges, description="a table")
    claims: Claims = Field(default_factory=Claims, description="a table")
    model: Model = Field(default_factory=Model, description="a table")
    comparison: Comparison = Field(default_factory=Comparison, description="a table")

    def to_config(self) -> dict:
        out = self.model_dump()
        out["robot"] = self.robot.model_dump(exclude_none=True)
        return out


# ---------------------------------------------------------------- the parsed settings
@dataclass(frozen=True)
class ImpactSettings:
    """The study, parsed once: the completed configuration and the robot (Table 2.2 with
    the file's overrides)."""

    cfg: dict[str, Any]
    robot: "ScaraParameters"

    @classmethod
    def from_config(cls, cfg: dict[str, Any]) -> "ImpactSettings":
        """The settings of a completed (validated) study configuration."""
        from ..impact.scara import ScaraParameters

        return cls(cfg=cfg, robot=ScaraParameters().replace(**cfg["robot"]))

    def setting(self, impact_law: str | None = None) -> "SweepSetting":
        """The :class:`~pegvib_opt.impact.sweeps.SweepSetting` of one law (``impact_law``
        defaults to ``[model] impact_law``; Stronge's law as the *other* law of a
        comparison runs with μ' = μ, its friction being isotropic)."""
        from ..impact.sweeps import SweepSetting

        cfg = self.cfg
        main = cfg["model"]["impact_law"]
        law = main if impact_law is None else impact_law
        nominal = dict(cfg["nominal"])
        if law == "stronge" and law != main:
            nominal["mu_prime"] = None
        return SweepSetting(nominal=nominal, robot=self.robot, ranges=dict(cfg["ranges"]),
                            allow_energy_gain=cfg["model"]["allow_energy_gain"], impact_law=law)

    def nominal_point(self) -> dict[str, Any]:
        """Keyword arguments of :meth:`ImpactModel.evaluate_batch` for the nominal point."""
        from ..impact.sweeps import nominal_kwargs

        return nominal_kwargs(self.cfg["nominal"])


def settings(raw: Mapping[str, Any]) -> ImpactSettings:
    """Validate ``raw`` (the parsed TOML) against the schema, fill every default, parse."""
    from . import load_study_config

    return ImpactSettings.from_config(load_study_config("impact", raw))


__all__ = ["ImpactConfig", "ImpactSettings", "settings", "Robot", "Nominal"]
