"""Schema of the search-strategies study file (``configs/strategies.toml``, issue 10),
and what the workflow sees of it: :func:`settings` validates and completes the file
against the schema (the single source of every default) and parses it into
:class:`Ctx`, which a worker rebuilds from the completed config.

Lengths in mm, speeds in mm/s, angles in degrees at this edge; the library re-checks
every value (paths, limits) when it builds them. (The science modules are imported
only when a :class:`Ctx` is built, so validating a file stays light.)
"""

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Optional, Union

from pydantic import Field, StrictBool, StrictFloat, StrictInt, StrictStr, model_validator

from ._base import Int, Name, Real, Section, choice, flag, integer, num, seed

if TYPE_CHECKING:
    import numpy as np

    from ..paths import Scene

Opt = Optional  # noqa: UP045 - evaluated at runtime on py3.10

_FAMILIES = ("lissajous", "spiral", "raster", "waypoints")


class Parts(Section):
    hole_radius_mm: StrictFloat = num(12.7, gt=0, le=1000, unit="mm")
    peg_radius_mm: StrictFloat = num(12.65, gt=0, le=1000, unit="mm")
    chamfer_width_mm: StrictFloat = num(2.2, gt=0, le=100, unit="mm")
    chamfer_height_mm: StrictFloat = num(2.2, gt=0, le=100, unit="mm")


class Study(Section):
    families: list[Literal[_FAMILIES]] = Field(  # type: ignore[valid-type]
        default_factory=lambda: list(_FAMILIES), min_length=1,
        description="a list of " + ", ".join(repr(f) for f in _FAMILIES))
    ratios: list[Real(gt=0, le=100)] = Field(default_factory=lambda: [2.5, 3.516, 5.0],
                                             min_length=1, max_length=50,
                                             description="numbers in (0, 100]")
    main_ratio: StrictFloat = num(3.516, gt=0, le=100)
    objective: Literal["p95", "mean", "median", "coverage", "p95_partial",
                       "median_partial"] = choice(
        "p95", ("p95", "mean", "median", "coverage", "p95_partial", "median_partial"))
    target_fraction: StrictFloat = num(0.999, gt=0, le=1)
    t_max_s: StrictFloat = num(30.0, gt=0, le=600, unit="s")
    resolution_div: StrictInt = integer(40, ge=4, le=400)
    gaussian_sigma_mm: StrictFloat = num(2.0, ge=0, le=1000, unit="mm")


class Limits(Section):
    max_speed_mm_s: Opt[Real(gt=0, le=1e5)] = Field(None, description="a number in (0, 1e5] mm/s")
    max_accel_mm_s2: Opt[Real(gt=0, le=1e7)] = Field(None, description="a number in (0, 1e7]")
    max_jerk_mm_s3: Opt[Real(gt=0, le=1e9)] = Field(None, description="a number in (0, 1e9]")
    stop_delay_s: Opt[Real(gt=0, le=100)] = Field(None, description="a number in (0, 100] s")
    sensor_rate_hz: Opt[Real(gt=0, le=1e6)] = Field(None, description="a number in (0, 1e6] Hz")
    insertion_speed_mm_s: Opt[Real(gt=0, le=1e5)] = Field(None, description="a number in (0, 1e5]")
    stop_rule: Opt[Literal["paper", "capture", "capture_strict"]] = Field(
        None, description="'paper', 'capture' or 'capture_strict'")


class Optuna(Section):
    n_trials: StrictInt = integer(25, ge=1, le=100_000)
    seed: StrictInt = seed(0)
    storage: StrictStr = Field("", description="a string: empty for <out>/optuna.db, or an "
                                               "Optuna storage URL")
    multi_objective: Literal["", "p95-mean", "p95-peak_speed"] = choice(
        "p95-peak_speed", ("", "p95-mean", "p95-peak_speed"))
    verify_starts: StrictInt = integer(8, ge=0, le=10_000)
    verify_local: StrictInt = integer(16, ge=0, le=10_000)


class Waypoints(Section):
    points_mm: list[list[Real(ge=-1000, le=1000)]] = Field(
        default_factory=lambda: [[0.0, 0.0], [1.5, 0.0], [1.5, 1.5], [-1.5, 1.5], [-1.5, -1.5],
                                 [4.0, -1.5], [4.0, 4.0], [-4.0, 4.0], [-4.0, -4.0],
                                 [4.0, -4.0], [4.0, -1.5]],
        min_length=1, max_length=100_000, description="a list of [x_mm, y_mm] pairs")
    csv: StrictStr = Field("", description="a CSV path with columns x_mm, y_mm, or empty")
    reference_ratio: StrictFloat = num(3.516, gt=0, le=100)
    scale_with_ratio: StrictBool = flag(True)


class Paper(Section):
    k: StrictFloat = num(1.1, gt=0, le=10)
    theta_deg: StrictFloat = num(0.0, ge=-360, le=360, unit="deg")
    omega_rad_s: StrictFloat = num(4.0, gt=0, le=1000, unit="rad/s")
    limits: StrictStr = Field("paper_bench", description="the name of a [limits] table")


class Bench(Section):
    enabled: StrictBool = flag(True)
    n_trials: Union[Int(ge=1, le=1_000_000), list[Int(ge=1, le=1_000_000)]] = Field(  # noqa: UP007
        default_factory=lambda: [1000, 100],
        description="an integer or one integer per bench.limits entry")
    paper_n_trials: StrictInt = integer(1000, ge=1, le=1_000_000)
    seed: StrictInt = seed(0)
    limits: Union[StrictStr, list[StrictStr]] = Field(  # noqa: UP007
        default_factory=lambda: ["capture_bench", "paper_bench"],
        description="a limit-set name or a list of them")
    t_max_s: StrictFloat = num(15.0, gt=0, le=600, unit="s")
    n_jobs: StrictInt = integer(2, ge=1, le=256)


class Run(Section):
    n_jobs: StrictInt = integer(2, ge=1, le=256)


def _default_limits() -> dict:
    return {"paper_bench": Limits(stop_delay_s=0.19, sensor_rate_hz=25.0, stop_rule="paper"),
            "capture_bench": Limits(stop_delay_s=0.19, sensor_rate_hz=25.0, stop_rule="capture"),
            "fast_cell": Limits(stop_delay_s=0.02, sensor_rate_hz=500.0, max_speed_mm_s=100.0,
                                max_accel_mm_s2=2000.0, max_jerk_mm_s3=50000.0,
                                stop_rule="capture")}


class StrategiesConfig(Section):
    parts: Parts = Field(default_factory=Parts)
    study: Study = Field(default_factory=Study)
    limits: dict[Name, Limits] = Field(default_factory=_default_limits, min_length=1,
                                            description="named limit sets")
    optuna: Optuna = Field(default_factory=Optuna)
    waypoints: Waypoints = Field(default_factory=Waypoints)
    paper: Paper = Field(default_factory=Paper)
    bench: Bench = Field(default_factory=Bench)
    run: Run = Field(default_factory=Run)

    @model_validator(mode="after")
    def _names_exist(self):
        names = set(self.limits)
        bl = self.bench.limits if isinstance(self.bench.limits, list) else [self.bench.limits]
        for n in bl:
            if n not in names:
                raise ValueError(f"bench.limits: {n!r} must name a [limits] table "
                                 f"({', '.join(sorted(names))})")
        if isinstance(self.bench.n_trials, list) and len(self.bench.n_trials) != len(bl):
            raise ValueError("bench.n_trials must be one integer or one per bench.limits entry "
                             f"(got {len(self.bench.n_trials)} for {len(bl)})")
        if self.paper.limits not in names:
            raise ValueError(f"paper.limits: {self.paper.limits!r} must name a [limits] table "
                             f"({', '.join(sorted(names))})")
        if self.study.main_ratio not in self.study.ratios:
            raise ValueError(f"study.main_ratio = {self.study.main_ratio:g} must be one of "
                             f"study.ratios {self.study.ratios}")
        return self


# ---------------------------------------------------------------- the parsed settings
def settings(raw: Mapping[str, Any], out: Path) -> "Ctx":
    """Validate ``raw`` (the parsed TOML) against the schema, fill every default, parse."""
    from . import load_study_config

    return Ctx(load_study_config("strategies", raw), Path(out))


class Ctx:
    """The parsed study: parts, tolerance, families, ratios, limit sets, offsets and
    Optuna settings, every value checked (a ParameterError names the bad key). Frozen
    once built (setting an attribute afterwards is an AttributeError)."""

    def __setattr__(self, name: str, value: Any) -> None:
        if getattr(self, "_Ctx__frozen", False):
            raise AttributeError(f"the strategies settings are frozen ({name!r} cannot be set)")
        object.__setattr__(self, name, value)

    def __init__(self, cfg: dict[str, Any], out: Path):
        from .. import _validate as _v
        from ..errors import ParameterError
        from ..geometry import PegHole
        from ..paths import RobotLimits
        from ..strategies.evaluate import OBJECTIVES, OffsetModel

        self.cfg = cfg
        self.out = out
        self.parts = PegHole.from_mm(**cfg["parts"])
        self.tol = self.parts.tolerance_box()
        st = cfg["study"]
        self.families = list(st["families"])
        for fam in self.families:
            if fam not in _FAMILIES:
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
        self.__frozen = True

    def scene(self, ratio: float, limits: str) -> "Scene":
        from ..paths import Scene
        from ..search.frequency_search import uncertainty_for_ratio

        return Scene(uncertainty_for_ratio(ratio, self.tol), self.tol, self.limits[limits],
                     trial_s=self.t_max)

    def waypoints(self, ratio: float) -> "np.ndarray":
        from .. import _validate as _v

        wc = self.cfg["waypoints"]
        if wc["csv"]:
            from ..paths import read_waypoints_csv

            pts = read_waypoints_csv(wc["csv"])
        else:
            pts = _v.finite_array("waypoints.points_mm", wc["points_mm"]) * 1e-3
        if wc["scale_with_ratio"]:
            pts = pts * ratio / _v.positive("waypoints.reference_ratio", wc["reference_ratio"])
        return pts


#: the settings object under the name every study's schema uses
StrategiesSettings = Ctx


def _limit_si(name: str, kw: Mapping[str, Any]) -> dict[str, Any]:
    from .. import _validate as _v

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
