"""Searching the frequency ratio k and phase θ (paper 3.6): problem object, dense grids
(joblib) and the robust-k criterion. The Optuna objective and resumable studies are
in :mod:`.optuna_search`.

Style follows Optuna (objective as a callable class, seeded samplers, keyword-only
options) and pymoo/python-control (a problem object and a result object).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty
from ..paths.trajectories import LissajousPath
from .coverage import coverage_time
from .sweep import PaperReading, paper_sweep_time_map
from .vibration import amplitudes

__all__ = [
    "SweepProblem",
    "RobustK",
    "grid_sweep_times",
    "robust_k",
    "uncertainty_for_ratio",
]

Criterion = Literal["paper", "coverage"]


def uncertainty_for_ratio(ratio: float, tolerance: ToleranceBox) -> Uncertainty:
    """U as a box of the same shape as T, ``ratio`` times larger (paper 3.6, Fig 3.12)."""
    r = _v.positive("ratio", ratio)
    return Uncertainty.symmetric(r * tolerance.tx_m / 2.0, r * tolerance.ty_m / 2.0)


@dataclass(frozen=True)
class SweepProblem:
    """Sweep time as a function of (k, θ) for fixed T, U, ω.

    ``criterion="paper"``: the Section 3.5 algorithm (reading ``reading``);
    ``criterion="coverage"``: time for the swept box to cover ``target_fraction`` of U
    (midpoint estimate at ``resolution_m``, see :mod:`pegvib_opt.coverage`).
    Amplitudes come from Eq 3.3 with ``safety_factor``. Uncovered within ``t_max_s``
    is ``inf``.
    """

    tolerance: ToleranceBox
    uncertainty: Uncertainty
    omega_rad_s: float = 4.0
    t_max_s: float = 60.0
    criterion: Criterion = "paper"
    target_fraction: float = 0.999
    resolution_m: float | None = None
    safety_factor: float = 1.0
    reading: PaperReading = field(default_factory=PaperReading)

    def __post_init__(self) -> None:
        _v.positive("omega_rad_s", self.omega_rad_s)
        _v.positive("t_max_s", self.t_max_s)
        _v.in_range("target_fraction", self.target_fraction, 0.0, 1.0, lo_open=True)
        if self.criterion not in ("paper", "coverage"):
            raise ParameterError(
                f"criterion must be 'paper' or 'coverage' (got {self.criterion!r})"
            )
        if self.resolution_m is not None:
            _v.positive("resolution_m", self.resolution_m)

    @property
    def amplitudes_m(self) -> tuple[float, float]:
        amp = amplitudes(self.uncertainty, self.tolerance, safety_factor=self.safety_factor)
        return amp.a_m, amp.b_m

    def path(self, k: float, theta_rad: float) -> LissajousPath:
        a, b = self.amplitudes_m
        return LissajousPath(a, b, self.omega_rad_s, k, theta_rad)

    def sweep_time(self, k: float, theta_rad: float) -> float:
        """Sweep time (s) at one (k, θ); ``inf`` when not covered by ``t_max_s``."""
        return float(self.sweep_times(np.array([k]), np.array([theta_rad]))[0])

    def sweep_times(self, k: np.ndarray, theta_rad: np.ndarray) -> np.ndarray:
        """Sweep times (s) for broadcast arrays of k and θ."""
        kk = _v.positive_array("k", k)
        th = _v.finite_array("theta_rad", theta_rad)
        kk, th = np.broadcast_arrays(kk, th)
        if self.criterion == "paper":
            return paper_sweep_time_map(self.path(1.0, 0.0), self.tolerance, kk, th,
                                        t_max_s=self.t_max_s, reading=self.reading)
        out = np.empty(kk.shape)
        for idx in np.ndindex(kk.shape):
            r = coverage_time(self.path(float(kk[idx]), float(th[idx])), self.tolerance,
                              self.uncertainty, t_max_s=self.t_max_s,
                              target_fraction=self.target_fraction,
                              resolution_m=self.resolution_m, bracket=False)
            out[idx] = r.estimate_s
        return out

    def with_ratio(self, ratio: float) -> SweepProblem:
        """The same problem with U = ``ratio`` × T (same shape)."""
        return replace(self, uncertainty=uncertainty_for_ratio(ratio, self.tolerance))


_CHUNKING = {"paper": (4000, 2e-6), "coverage": (100, 2e-3)}
"""Per criterion: evaluations per grid chunk, and CPU time per evaluation (s) at t_max =
60 s, measured with margin (about 1 µs for the paper criterion, 1.4 ms for the coverage
criterion at the default resolution), which decides whether a grid is worth worker
processes (:func:`pegvib_opt.parallel.run_chunks`)."""


def _chunk_times(problem: SweepProblem, k: np.ndarray, theta: np.ndarray) -> np.ndarray:
    return problem.sweep_times(k, theta)


def grid_sweep_times(
    problem: SweepProblem,
    k_values: Sequence[float] | np.ndarray,
    theta_values_rad: Sequence[float] | np.ndarray,
    *,
    n_jobs: int = 1,
    progress: bool = False,
    memory=None,
    chunk_rows: int | None = None,
    desc: str = "grid",
) -> np.ndarray:
    """Sweep times on the grid k × θ, shape ``(len(k_values), len(theta_values_rad))``.

    Rows of k are evaluated in chunks through :func:`pegvib_opt.parallel.run_chunks`
    (``n_jobs`` local processes, or the Dask cluster of ``parallel.use_dask``). With
    ``memory`` (a cache folder, or a :class:`pegvib_opt.runs.parallel.DataCache` whose location is used) each
    finished chunk is stored under a key of the full problem, its k and θ values and
    the package's code hash, so an interrupted study loses nothing when rerun and a
    rerun after any edit of the code or the problem recomputes instead of reusing.
    Chunks do not depend on ``n_jobs`` or the backend, nor do the results.
    """
    from ..runs.parallel import run_chunks

    ks = _v.positive_array("k_values", k_values).ravel()
    ths = _v.finite_array("theta_values_rad", theta_values_rad).ravel()
    if ks.size == 0 or ths.size == 0:
        raise ParameterError("k_values and theta_values_rad must not be empty")
    jobs = _v.positive_int("n_jobs", n_jobs) if n_jobs != -1 else -1
    per_chunk, per_eval_s = _CHUNKING[problem.criterion]
    if chunk_rows is None:
        chunk_rows = max(1, min(ks.size, per_chunk // max(1, ths.size)))
    per_eval_s *= max(1.0, problem.t_max_s / 60)
    cache_dir = getattr(memory, "location", memory)
    chunks = [ks[i : i + chunk_rows] for i in range(0, ks.size, chunk_rows)]
    args = [(problem, c[:, None] * np.ones((1, ths.size)),
             np.broadcast_to(ths, (c.size, ths.size)).copy()) for c in chunks]
    rows = run_chunks(_chunk_times, args, cache_dir=cache_dir, n_jobs=jobs,
                      progress=progress, desc=desc,
                      chunk_cost_s=per_eval_s * chunk_rows * ths.size)
    return np.vstack(rows)


@dataclass(frozen=True)
class RobustK:
    """Robust frequency ratio when the uncertainty/tolerance ratio is unknown.

    Criterion (stated): over the ratios considered, at θ = ``theta_rad``, choose the k
    minimising the worst *relative regret* max_ρ t(k, ρ) / min_k' t(k', ρ)
    (``k_minimax``); ``k_mean`` minimises the mean of the same ratio instead. An
    uncovered case counts as regret ``inf``. ``regret`` holds the worst regret of
    every k (same order as ``k_values``).
    """

    k_minimax: float
    worst_regret_minimax: float
    k_mean: float
    mean_regret_at_k_mean: float
    theta_rad: float
    k_values: np.ndarray = field(repr=False)
    regret: np.ndarray = field(repr=False)


def robust_k(
    times: np.ndarray, k_values: np.ndarray, *, theta_rad: float = 0.0
) -> RobustK:
    """Apply the robust-k criterion to ``times[i_k, i_ratio]`` (s, ``inf`` = uncovered)."""
    t = np.asarray(times, dtype=float)
    ks = _v.positive_array("k_values", k_values).ravel()
    if t.ndim != 2 or t.shape[0] != ks.size:
        raise ParameterError("times must have shape (len(k_values), n_ratios)")
    best = np.min(t, axis=0)
    if not np.all(np.isfinite(best)):
        raise ParameterError("some ratio is not covered for any k: widen k_values or t_max_s")
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(best[None, :] > 0, t / np.where(best > 0, best, 1.0)[None, :],
                       np.where(t == 0, 1.0, np.inf))
    worst = rel.max(axis=1)
    mean = rel.mean(axis=1)
    i = int(np.argmin(worst))
    j = int(np.argmin(mean))
    return RobustK(float(ks[i]), float(worst[i]), float(ks[j]), float(mean[j]),
                   float(theta_rad), ks, worst)
