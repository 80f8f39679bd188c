"""Chapter 3: vibration-assisted search. Amplitudes and frequency limits
(:mod:`.vibration`), the Section 3.5 sweep-time criterion (:mod:`.sweep`), the
exact first-hit/coverage criterion (:mod:`.coverage`, numba kernels in
:mod:`._kernels`), k-theta grids and robust k (:mod:`.frequency_search`), Optuna
studies (:mod:`.optuna_search`; run beside other work by :mod:`pegvib_opt.runs.optuna_background`), map analyses (:mod:`.analysis`: best and
near-optimal k, symmetry, repeat time, robust k), the reproduction table
(:mod:`.reproduction`) and plots (:mod:`.plots`). The search strategies moved to
:mod:`pegvib_opt.strategies`, the Optuna storages to :mod:`pegvib_opt.runs` (the old
names still import for one release).
"""

import lazy_loader as _lazy

_lazy_getattr, __dir__, __all__ = _lazy.attach(
    __name__,
    submod_attrs={
        "analysis": ["MapBest", "QUANTUM_REL", "RobustKStudy", "TieSet", "best_by_side", "best_point", "best_theta_at_best_k", "closure_time", "mirror_symmetry", "near_optimal_k", "nearest_repeat", "robust_k_study", "tie_set", "tie_sets_by_side", "trials_to_within"],
        "coverage": ["CoverageResult", "EngagementTimeStats", "bracket_precise", "coverage_time", "engagement_time_stats", "engagement_times", "first_hit_times", "summarise_engagement_times"],
        "frequency_search": ["RobustK", "SweepProblem", "grid_sweep_times", "robust_k", "uncertainty_for_ratio"],
        "optuna_search": ["KThetaOptimum", "SweepTimeObjective", "optimise_k_theta"],
        "reproduction": ["KThetaMap", "reproduction_table"],
        "sweep": ["PaperReading", "SweepResult", "paper_lines", "paper_sweep_time", "paper_sweep_time_map", "paper_sweep_time_stepping"],
        "vibration": ["Amplitudes", "FrequencyLimits", "amplitudes", "frequency_limits", "max_lateral_speed"],
    },
)


def __getattr__(name: str):
    try:
        return _lazy_getattr(name)
    except AttributeError:
        from .._compat import old_attribute

        mod = old_attribute(__name__, name)
        if mod is None:
            raise
        return mod
