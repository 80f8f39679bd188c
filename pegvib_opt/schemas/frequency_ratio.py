"""Schema of the chapter-3 frequency-ratio study file (``configs/frequency_ratio.toml``),
and what the workflow sees of it: :func:`settings` validates and completes the file
against the schema (the single source of every default) and parses it once, before
any work, into :class:`Settings`; the rest of the workflow only sees that.

Lengths in mm and angles in degrees, as in the paper. Work budgets (stated in
:data:`MAX_MAP_CELLS` and :data:`MAX_COVERAGE_CELLS`) are checked here, before any
computation, and the error gives the estimate. (The science modules are imported only
when :func:`settings` runs, so validating a file stays light.)
"""

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, NamedTuple, Union

from pydantic import (
    AfterValidator,
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    StrictStr,
    model_validator,
)

from ._base import Int, Name, PairOf, Real, Section, choice, flag, integer, num, nums, pair, seed

if TYPE_CHECKING:
    from ..geometry import PegHole
    from ..search.frequency_search import SweepProblem
    from ..search.sweep import PaperReading

#: largest (k, θ) or (k, ratio) grid one map may ask for
MAX_MAP_CELLS = 1_000_000
#: largest number of coverage-criterion cells (U / resolution)² one evaluation may ask for
MAX_COVERAGE_CELLS = 4_000_000
MAX_AXIS_POINTS = 100_000


def axis_len(spec: float | list[float]) -> int:
    """Number of points of an axis ``[start, stop, step]`` (1 for a scalar)."""
    if not isinstance(spec, list):
        return 1
    from .._validate import grid_points

    start, stop, step = spec
    return grid_points(start, stop, step)


def _check_axis(v: list[float]) -> list[float]:
    start, stop, step = v
    if not step > 0:
        raise ValueError(f"step must be > 0 (got {v})")
    if stop < start:
        raise ValueError(f"stop must be >= start (got {v})")
    n = axis_len(v)
    if n > MAX_AXIS_POINTS:
        raise ValueError(f"{v} has {n} points; must have <= {MAX_AXIS_POINTS}")
    return v


Axis = Union[Real(), Annotated[list[Real()], Field(min_length=3, max_length=3),  # noqa: UP007
                               AfterValidator(_check_axis)]]


def axis(default, unit: str, lo: str) -> object:
    return Field(default_factory=lambda: default if not isinstance(default, list) else list(default),
                 description=f"a number or [start, stop, step] with step > 0 and stop >= start "
                             f"(at most {MAX_AXIS_POINTS} points), {lo} {unit}".rstrip())


class Parts(Section):
    """Table 3.1 (mm)."""

    hole_radius_mm: StrictFloat = num(12.7, gt=0, le=1000, unit="mm")
    peg_radius_mm: StrictFloat = num(12.65, gt=0, le=1000, unit="mm")
    chamfer_width_mm: StrictFloat = num(2.2, gt=0, le=100, unit="mm")
    chamfer_height_mm: StrictFloat = num(2.2, gt=0, le=100, unit="mm")

    @model_validator(mode="after")
    def _peg_fits(self):
        if not self.peg_radius_mm < self.hole_radius_mm:
            raise ValueError(f"peg_radius_mm must be < hole_radius_mm = {self.hole_radius_mm:g} "
                             f"(got {self.peg_radius_mm:g})")
        return self

    def tolerance_side_mm(self) -> float:
        from ..geometry import PegHole

        tol = PegHole.from_mm(**self.model_dump()).tolerance_box()
        return min(tol.tx_m, tol.ty_m) * 1e3


class Sweep(Section):
    omega_rad_s: StrictFloat = num(4.0, gt=0, le=1000, unit="rad/s")
    t_max_s: StrictFloat = num(60.0, gt=0, le=3600, unit="s")
    criterion: Literal["paper", "coverage"] = choice("paper", ("paper", "coverage"))
    layout: Literal["centered", "aligned"] = choice("centered", ("centered", "aligned"))
    boundary: Literal["uncertainty", "path"] = choice("uncertainty", ("uncertainty", "path"))
    target_fraction: StrictFloat = num(0.999, gt=0, le=1)
    resolution_div: StrictInt = integer(40, ge=2, le=1000)
    rtol: StrictFloat = num(0.01, gt=0, le=0.5)
    safety_factor: StrictFloat = num(1.0, ge=1, le=10)


class Examples(Section):
    example1_half_mm: StrictFloat = num(5.59, gt=0, le=100, unit="mm")
    example2_half_mm: StrictFloat = num(4.59, gt=0, le=100, unit="mm")
    k: StrictFloat = num(1.1, gt=0, le=10)
    theta_deg: StrictFloat = num(0.0, ge=-360, le=360, unit="deg")
    exact_safety_factor: StrictFloat = num(1.05, ge=1, le=10)


class MapSpec(Section):
    half_mm: StrictFloat = num(5.59, gt=0, le=100, unit="mm")
    k: Axis = axis([0.5, 1.5, 0.005], "", "k > 0")
    theta_deg: Axis = axis([0.0, 180.0, 2.0], "deg", "finite")

    @model_validator(mode="after")
    def _budget(self):
        k = self.k if isinstance(self.k, list) else [self.k]
        if min(k[:2]) <= 0:
            raise ValueError(f"k must be > 0 (got {self.k})")
        n = axis_len(self.k) * axis_len(self.theta_deg)
        if n > MAX_MAP_CELLS:
            raise ValueError(f"the (k, theta) grid has {n} cells; the work budget is "
                             f"{MAX_MAP_CELLS}")
        return self


def _default_maps() -> dict[str, MapSpec]:
    return {
        "fig3_8": MapSpec(half_mm=5.59, k=[0.5, 1.5, 0.005], theta_deg=[0.0, 180.0, 2.0]),
        "fig3_9": MapSpec(half_mm=5.59, k=[0.7, 1.3, 0.005], theta_deg=[0.0, 90.0, 1.0]),
        "fig3_10": MapSpec(half_mm=5.59, k=[1.05, 1.25, 0.005], theta_deg=[0.0, 90.0, 1.0]),
        "fig3_11": MapSpec(half_mm=4.59, k=[0.7, 1.3, 0.005], theta_deg=[0.0, 90.0, 1.0]),
    }


class CoverageMap(MapSpec):
    enabled: StrictBool = flag(True)
    half_mm: StrictFloat = num(5.59, gt=0, le=100, unit="mm")
    k: Axis = axis([1.05, 1.25, 0.005], "", "k > 0")
    theta_deg: Axis = axis([0.0, 90.0, 3.0], "deg", "finite")


class Ratio(Section):
    enabled: StrictBool = flag(True)
    ratios: list[Real(gt=0, le=100)] = nums([1.5, 2.0, 2.5, 3.0, 3.516, 4.0, 4.5, 5.0],
                                           gt=0, le=100, max_length=1000)
    ratio_step: StrictFloat = num(0.05, gt=0, le=100)
    k: Axis = axis([0.5, 1.5, 0.005], "", "k > 0")
    theta_deg: StrictFloat = num(0.0, ge=-360, le=360, unit="deg")
    robust_k_range: PairOf(gt=0, le=10) = pair([1.0, 1.5], gt=0, le=10)

    @model_validator(mode="after")
    def _budget(self):
        lo, hi = min(self.ratios), max(self.ratios)
        from .._validate import grid_points

        n_r = grid_points(lo, hi, self.ratio_step) + len(self.ratios)
        n = axis_len(self.k) * n_r
        if n > MAX_MAP_CELLS:
            raise ValueError(f"the (k, ratio) grid has about {n} cells; the work budget is "
                             f"{MAX_MAP_CELLS}")
        return self


class Optuna(Section):
    ratios: list[Real(gt=0, le=100)] = nums([2.0, 3.0, 3.516, 4.0, 5.0], gt=0, le=100,
                                           min_length=0, max_length=100)
    n_trials: StrictInt = integer(60, ge=1, le=100_000)
    n_startup_trials: StrictInt = integer(15, ge=1, le=100_000)
    patch_k: StrictFloat = num(0.04, ge=0, le=10)
    patch_theta_deg: StrictFloat = num(8.0, ge=0, le=360, unit="deg")
    patch_points: StrictInt = integer(15, ge=1, le=101)
    seed: StrictInt = seed(20261213)
    storage: StrictStr = Field("", description="a string: empty (journal file "
                                                "<out>/optuna.journal), a path ending in "
                                                ".journal, or an RDB URL (postgresql://...)")
    k_range: PairOf(gt=0, le=10) = pair([0.5, 1.5], gt=0, le=10)
    theta_deg_range: PairOf(ge=-360, le=360) = pair([0.0, 180.0], ge=-360, le=360, unit="deg")
    grid_k_step: StrictFloat = num(0.005, gt=0, le=10)
    grid_theta_step_deg: StrictFloat = num(2.0, gt=0, le=360, unit="deg")

    @model_validator(mode="after")
    def _budget(self):
        nk = axis_len([*self.k_range, self.grid_k_step])
        nt = axis_len([*self.theta_deg_range, self.grid_theta_step_deg])
        if nk * nt > MAX_MAP_CELLS:
            raise ValueError(f"the comparison grid has {nk * nt} cells; the work budget is "
                             f"{MAX_MAP_CELLS}")
        return self


class Paths(Section):
    enabled: StrictBool = flag(True)
    k: list[Real(gt=0, le=10)] = nums([1.0, 1.1, 1.2, 0.8, 1.5, 2.0], gt=0, le=10,
                                      max_length=24)
    half_mm: StrictFloat = num(5.59, gt=0, le=100, unit="mm")
    t_end_s: StrictFloat = num(6.0, gt=0, le=3600, unit="s")


class Run(Section):
    n_jobs: Int(ge=1, le=256) = integer(2, ge=1, le=256)
    dask_scheduler: StrictStr = Field("", description="a string: empty (local processes) or "
                                                       "the address of an existing Dask "
                                                       "scheduler, e.g. tcp://host:8786")


class FrequencyRatioConfig(Section):
    """The whole study file; every section and key optional (defaults below).

    ``[maps]`` is a set of named maps: when a file gives it, it replaces the default
    set (Figs 3.8-3.11) as a whole.
    """

    parts: Parts = Field(default_factory=Parts, description="a table")
    sweep: Sweep = Field(default_factory=Sweep, description="a table")
    examples: Examples = Field(default_factory=Examples, description="a table")
    maps: dict[Name, MapSpec] = Field(default_factory=_default_maps,
                                     description="a table of named maps")
    coverage_map: CoverageMap = Field(default_factory=CoverageMap, description="a table")
    ratio: Ratio = Field(default_factory=Ratio, description="a table")
    optuna: Optuna = Field(default_factory=Optuna, description="a table")
    paths: Paths = Field(default_factory=Paths, description="a table")
    run: Run = Field(default_factory=Run, description="a table")

    @model_validator(mode="after")
    def _coverage_budget(self):
        """Coverage-criterion evaluations cut U into cells of tolerance/resolution_div."""
        res = self.parts.tolerance_side_mm() / self.sweep.resolution_div
        halves = {"examples.example1_half_mm": self.examples.example1_half_mm,
                  "examples.example2_half_mm": self.examples.example2_half_mm}
        if self.coverage_map.enabled:
            halves["coverage_map.half_mm"] = self.coverage_map.half_mm
        if self.sweep.criterion == "coverage":
            halves.update({f"maps.{n}.half_mm": m.half_mm for n, m in self.maps.items()})
        for key, h in halves.items():
            n = math.ceil(2 * h / res - 1e-9) ** 2
            if n > MAX_COVERAGE_CELLS:
                raise ValueError(f"{key} = {h:g} with sweep.resolution_div = "
                                 f"{self.sweep.resolution_div} gives {n} coverage cells; the "
                                 f"work budget is {MAX_COVERAGE_CELLS}")
        return self


# ---------------------------------------------------------------- the parsed settings
class OptunaPlan(NamedTuple):
    """One Optuna study per ratio: its problem and name, and the keyword arguments of
    :func:`~pegvib_opt.search.optuna_search.optimise_k_theta_many` they share."""

    problems: list  # of SweepProblem
    names: list[str]
    options: dict[str, Any]

@dataclass(frozen=True)
class Settings:
    """The study's configuration, validated and completed by its schema, parsed once
    (frozen: a variant is ``dataclasses.replace(s, ...)``)."""

    cfg: dict[str, dict[str, Any]]
    out: Path
    progress: bool
    parts: "PegHole"
    omega: float
    t_max: float
    criterion: str
    reading: "PaperReading"
    q: float
    res: float
    safety: float
    n_jobs: int
    rtol: float = 0.01

    @property
    def tol(self):
        return self.parts.tolerance_box()

    def problem(self, half_mm: float, criterion: str | None = None) -> "SweepProblem":
        from ..geometry import Uncertainty
        from ..search.frequency_search import SweepProblem

        return SweepProblem(
            self.tol, Uncertainty.symmetric_mm(half_mm), omega_rad_s=self.omega,
            t_max_s=self.t_max, criterion=criterion or self.criterion,
            target_fraction=self.q, resolution_m=self.res, safety_factor=self.safety,
            reading=self.reading)

    def optuna_plan(self) -> OptunaPlan | None:
        """The Optuna section's studies (``None``: no ratios, no section)."""
        oc = self.cfg["optuna"]
        if not oc["ratios"]:
            return None
        seed = int(oc["seed"])
        probs = [self.problem(1.0).with_ratio(float(rho)) for rho in oc["ratios"]]
        names = [f"k-theta-ratio-{rho:g}-{prob.criterion}-seed{seed}"
                 for rho, prob in zip(oc["ratios"], probs, strict=True)]
        kw = dict(n_trials=int(oc["n_trials"]), seed=seed,
                  storage=oc["storage"] or str(self.out / "optuna.journal"),
                  k_range=tuple(oc["k_range"]),
                  theta_range_rad=tuple(math.radians(x) for x in oc["theta_deg_range"]),
                  n_startup_trials=int(oc["n_startup_trials"]), local_patch=None)
        if oc["patch_points"] > 1 and oc["patch_k"] > 0 and oc["patch_theta_deg"] > 0:
            kw["local_patch"] = (float(oc["patch_k"]), math.radians(oc["patch_theta_deg"]),
                                 int(oc["patch_points"]))
        return OptunaPlan(probs, names, kw)

    def columns(self, prob: "SweepProblem") -> dict[str, Any]:
        """The input columns every table row repeats (units in the names)."""
        a, b = prob.amplitudes_m
        return {
            "ux_half_mm": _mm(prob.uncertainty.ux2_m), "uy_half_mm": _mm(prob.uncertainty.uy2_m),
            "tx_mm": _mm(self.tol.tx_m), "ty_mm": _mm(self.tol.ty_m),
            "a_mm": _mm(a), "b_mm": _mm(b), "omega_rad_s": self.omega,
            "t_max_s": self.t_max, "criterion": prob.criterion,
            "reading": self.reading.label if prob.criterion == "paper" else f"q={self.q:g}",
        }


def _mm(x_m: float) -> float:
    """m → mm for a table, without the conversion's round-off: 12 significant digits, so a
    U given as 5.59 mm is written 5.59 (not 5.590000000000001) and ``== 5.59`` finds it."""
    return float(f"{x_m * 1e3:.12g}")


def settings(raw: Mapping[str, Any], out: Path, progress: bool) -> Settings:
    """Validate ``raw`` (the parsed TOML) against the schema, fill every default, parse."""
    from .. import _validate as _v
    from ..geometry import PegHole
    from ..search.sweep import PaperReading
    from . import load_study_config

    cfg = load_study_config("frequency_ratio", raw)
    sw = cfg["sweep"]
    parts = PegHole.from_mm(**cfg["parts"])
    return Settings(
        cfg=cfg, out=out, progress=progress and sys.stderr.isatty(), parts=parts,
        omega=_v.positive("sweep.omega_rad_s", sw["omega_rad_s"]),
        t_max=_v.positive("sweep.t_max_s", sw["t_max_s"]), criterion=sw["criterion"],
        reading=PaperReading(sw["layout"], sw["boundary"]), q=sw["target_fraction"],
        res=parts.tolerance_box().tx_m / _v.positive("sweep.resolution_div",
                                                     sw["resolution_div"]),
        safety=sw["safety_factor"], n_jobs=int(cfg["run"]["n_jobs"]), rtol=sw["rtol"])
