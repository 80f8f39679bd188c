"""The outer search's own terms (shared by :mod:`.solve` and :mod:`.polish`, which
both import them from here, so neither imports the other for them): the solver
settings, the α and width lattices Optuna samples, the IPOPT placement record of one α,
and the full design of one candidate."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from ..units import DEG, MM
from .problem import CoDesignProblem, Design

__all__ = ["Placement", "SolverSettings", "alpha_lattice_deg", "design_from_search"]


@dataclass(frozen=True)
class Placement:
    """The rest placement for one chamfer angle (:mod:`.placement`): hole position (m),
    elbow branch, θ4 (rad), the verified worst case of the placement objective over φ
    with the hole at rest and the solve time (s). ``objective`` (the placement
    objective) is also what :func:`~.moving_placement.choose_rotation` minimises when a
    design with the hole moving turns this placement about the base axis."""

    alpha_rad: float
    hole_x_m: float
    hole_y_m: float
    elbow: int
    theta4_rad: float
    worst_objective: float
    solve_time_s: float
    objective: str = "Pn"


@dataclass(frozen=True)
class SolverSettings:
    """Optuna and inner-solver settings. ``n_trials`` completed trials in all (a resumed
    study runs only the rest); ``omega_mode`` ``"range"`` (default: the fraction u of the
    feasible ω range, see :mod:`.space`), ``"max_feasible"`` (closed form) or
    ``"search"``; ``width_step_mm`` 0 = continuous width; the rest placement
    (:mod:`.placement`) minimising ``placement_objective`` ("Pn", "gamma" or "weighted")
    over ``placement_n_phi`` φ samples (IPOPT fallback: ``placement_n_starts`` per
    branch); ``n_sample`` Sobol points of the space beside NSGA-II
    (:func:`~.solve.sample_stage`; 0 here, 512 in the study file); the polish:
    ``polish_trials`` front points per round, ``polish_restarts`` rounds,
    ``polish_nm_evals`` Nelder–Mead evaluations each after ``polish_k_scan`` values of k
    (the k multi-start, :func:`~.polish.polish_point`)."""

    n_trials: int = 600
    population_size: int = 40
    seed: int = 0
    alpha_step_deg: float = 2.5
    width_step_mm: float = 0.0
    omega_mode: str = "range"
    placement_objective: str = "Pn"
    placement_n_phi: int = 24
    placement_n_starts: int = 2
    enqueue_paper: bool = True
    polish_trials: int = 60
    polish_restarts: int = 3
    polish_nm_evals: int = 60
    polish_k_scan: int = 8
    n_sample: int = 0

    def __post_init__(self):
        _v.positive_int("n_trials", self.n_trials)
        p = _v.positive_int("population_size", self.population_size)
        if p < 2:
            raise ParameterError(f"population_size must be >= 2 (got {p})")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ParameterError(f"seed must be an integer (got {self.seed!r})")
        _v.positive("alpha_step_deg", self.alpha_step_deg)
        _v.nonnegative("width_step_mm", self.width_step_mm)
        if self.omega_mode not in ("range", "max_feasible", "search"):
            raise ParameterError("omega_mode must be 'range', 'max_feasible' or 'search' "
                                 f"(got {self.omega_mode!r})")
        if self.placement_objective not in ("Pn", "gamma", "weighted"):
            raise ParameterError("placement_objective must be 'Pn', 'gamma' or 'weighted' "
                                 f"(got {self.placement_objective!r})")
        if _v.positive_int("placement_n_phi", self.placement_n_phi) < 4:
            raise ParameterError(f"placement_n_phi must be >= 4 (got {self.placement_n_phi})")
        _v.positive_int("placement_n_starts", self.placement_n_starts)
        if isinstance(self.polish_trials, bool) or not isinstance(self.polish_trials, int) \
                or self.polish_trials < 0:
            raise ParameterError(f"polish_trials must be an integer >= 0 (got {self.polish_trials!r})")
        _v.positive_int("polish_restarts", self.polish_restarts)
        if isinstance(self.polish_nm_evals, bool) or not isinstance(self.polish_nm_evals, int) \
                or self.polish_nm_evals < 0:
            raise ParameterError(f"polish_nm_evals must be an integer >= 0 (got {self.polish_nm_evals!r})")
        if isinstance(self.n_sample, bool) or not isinstance(self.n_sample, int) \
                or self.n_sample < 0:
            raise ParameterError(f"n_sample must be an integer >= 0 (got {self.n_sample!r})")
        if isinstance(self.polish_k_scan, bool) or not isinstance(self.polish_k_scan, int) \
                or self.polish_k_scan < 0:
            raise ParameterError(f"polish_k_scan must be an integer >= 0 (got {self.polish_k_scan!r})")


def _lattice(name, lo, hi, step) -> np.ndarray:
    n = int(math.floor((hi - lo) / step + 1e-9))
    if n > 10_000:
        raise ParameterError(f"{name}: step gives {n + 1} values; must give <= 10001")
    return np.round(lo + step * np.arange(n + 1), 9)


def alpha_lattice_deg(problem: CoDesignProblem, settings: SolverSettings) -> np.ndarray:
    """The α values (deg) Optuna may sample: low, low + step, … ≤ high."""
    lo, hi = (round(a / DEG, 9) for a in problem.alpha_range_rad)
    return _lattice("alpha_step_deg", lo, hi, settings.alpha_step_deg)


def design_from_search(problem: CoDesignProblem, placement: Placement, *, alpha_deg: float,
                       chamfer_width_mm: float, k: float, theta_deg: float,
                       omega_rad_s: float | None = None) -> Design:
    """The full design of one outer candidate: its placement from the table and ω =
    ``omega_rad_s`` or, when None, the largest feasible ω (resolved by evaluate_design)."""
    return Design(alpha_deg * DEG, chamfer_width_mm * MM, omega_rad_s, k, theta_deg * DEG,
                  placement.hole_x_m, placement.hole_y_m, placement.elbow, placement.theta4_rad)
