"""Chapter 3: vibration-assisted search. Amplitudes and frequency limits
(:mod:`.vibration`), the Section 3.5 sweep-time criterion (:mod:`.sweep`), the
exact first-hit/coverage criterion (:mod:`.coverage`, numba kernels in
:mod:`._kernels`), k-theta grids and robust k (:mod:`.frequency_search`), Optuna
studies (:mod:`.optuna_search`) and plots (:mod:`.plots`).
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(
    __name__,
    submod_attrs={
        "coverage": ["CoverageResult", "EngagementTimeStats", "coverage_time", "engagement_time_stats", "first_hit_times", "summarise_engagement_times"],
        "frequency_search": ["RobustK", "SweepProblem", "grid_sweep_times", "robust_k", "uncertainty_for_ratio"],
        "optuna_search": ["KThetaOptimum", "SweepTimeObjective", "optimise_k_theta"],
        "sweep": ["PaperReading", "SweepResult", "paper_lines", "paper_sweep_time", "paper_sweep_time_map", "paper_sweep_time_stepping"],
        "vibration": ["Amplitudes", "FrequencyLimits", "amplitudes", "frequency_limits", "max_lateral_speed"],
    },
)
