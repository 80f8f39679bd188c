"""Configuration of the frequency-ratio study (private): the study file validated and
completed by its schema (:mod:`pegvib_opt.schemas.frequency_ratio`, the single source of
every default) and parsed once, before any work, by :func:`settings`; the rest of the
workflow only sees :class:`Settings`.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from .. import _validate as _v
from ..config import axis
from ..geometry import PegHole, Uncertainty
from ..schemas import load_study_config
from ..search.frequency_search import SweepProblem
from ..search.sweep import PaperReading

__all__ = ["OptunaPlan", "Settings", "axis", "settings"]


class OptunaPlan(NamedTuple):
    """One Optuna study per ratio: its problem and name, and the keyword arguments of
    :func:`~pegvib_opt.search.optuna_search.optimise_k_theta_many` they share."""

    problems: list[SweepProblem]
    names: list[str]
    options: dict[str, Any]

@dataclass
class Settings:
    """The study's configuration, validated and completed by its schema, parsed once."""

    cfg: dict[str, dict[str, Any]]
    out: Path
    progress: bool
    parts: PegHole
    omega: float
    t_max: float
    criterion: str
    reading: PaperReading
    q: float
    res: float
    safety: float
    n_jobs: int
    rtol: float = 0.01

    @property
    def tol(self):
        return self.parts.tolerance_box()

    def problem(self, half_mm: float, criterion: str | None = None) -> SweepProblem:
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
                  theta_range_rad=tuple(math.radians(x) for x in oc["theta_deg_range"]))
        return OptunaPlan(probs, names, kw)

    def columns(self, prob: SweepProblem) -> dict[str, Any]:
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
