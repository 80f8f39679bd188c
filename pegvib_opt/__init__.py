"""pegvib_opt: optimisation and design-space exploration for vibration-assisted
robotic peg-in-hole assembly, after H.-T. Liao, *Vibration as an aid in robotic
peg-in-hole assembly* (NJIT, 1995).

Units: SI inside (m, s, rad, kg, N). Millimetres appear only at the edges where
the paper uses them (CLI options, study files and CSV columns whose names end in
``_mm``).
"""

from __future__ import annotations

__version__ = "0.1.0"

from .coverage import (
    CoverageResult,
    EngagementTimeStats,
    coverage_time,
    engagement_time_stats,
    first_hit_times,
)
from .errors import ModelError, ParameterError
from .frequency_search import (
    KThetaOptimum,
    RobustK,
    SweepProblem,
    SweepTimeObjective,
    grid_sweep_times,
    optimise_k_theta,
    robust_k,
    uncertainty_for_ratio,
)
from .geometry import PegHole, ToleranceBox, Uncertainty
from .path import LissajousPath, SampledPath
from .sweep import (
    PaperReading,
    SweepResult,
    paper_lines,
    paper_sweep_time,
    paper_sweep_time_map,
    paper_sweep_time_stepping,
)
from .vibration import (
    Amplitudes,
    FrequencyLimits,
    amplitudes,
    frequency_limits,
    max_lateral_speed,
)

__all__ = [
    "__version__",
    "ParameterError",
    "ModelError",
    # chapter 3: geometry, vibration parameters, paths, sweep criteria, search
    "PegHole",
    "ToleranceBox",
    "Uncertainty",
    "Amplitudes",
    "FrequencyLimits",
    "amplitudes",
    "frequency_limits",
    "max_lateral_speed",
    "LissajousPath",
    "SampledPath",
    "PaperReading",
    "SweepResult",
    "paper_lines",
    "paper_sweep_time",
    "paper_sweep_time_map",
    "paper_sweep_time_stepping",
    "CoverageResult",
    "EngagementTimeStats",
    "coverage_time",
    "engagement_time_stats",
    "first_hit_times",
    "SweepProblem",
    "SweepTimeObjective",
    "KThetaOptimum",
    "RobustK",
    "grid_sweep_times",
    "optimise_k_theta",
    "robust_k",
    "uncertainty_for_ratio",
]
