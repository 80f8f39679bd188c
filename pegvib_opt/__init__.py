"""pegvib_opt: optimisation and design-space exploration for vibration-assisted
robotic peg-in-hole assembly, after H.-T. Liao, *Vibration as an aid in robotic
peg-in-hole assembly* (NJIT, 1995).

Units: SI inside (m, s, rad, kg, N). Millimetres appear only at the edges where
the paper uses them (CLI options, study files and CSV columns whose names end in
``_mm``).
"""

from __future__ import annotations

__version__ = "0.1.0"

from .compliance import ComplianceEstimate, identify_compliance, scaled_error
from .coverage import (
    CoverageResult,
    EngagementTimeStats,
    coverage_time,
    engagement_time_stats,
    first_hit_times,
    summarise_engagement_times,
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
from .impact import ImpactModel, ImpactResult, impact_frame
from .manipulator import (
    DHJoint,
    LinkInertia,
    SerialManipulator,
    SymbolicManipulator,
    dh_matrix,
    pseudo_inertia,
)
from .path import LissajousPath, SampledPath
from .placement import (
    ConfigurationBounds,
    ConfigurationOptimum,
    ImpactConditions,
    PlacementOptimum,
    PlacementProblem,
    configuration_grid,
    inverse_kinematics,
    optimise_configuration,
    optimise_placement,
    pareto_front,
    placement_grid,
    refine_placement,
)
from .scara import (
    ScaraImpact,
    ScaraParameters,
    ScaraState,
    scara_impact_model,
    scara_manipulator,
)
from .strategy import ForceStrategy, StrategyParams, move_up_h1, verification_depth_h2
from .sweep import (
    PaperReading,
    SweepResult,
    paper_lines,
    paper_sweep_time,
    paper_sweep_time_map,
    paper_sweep_time_stepping,
)
from .testbench import (
    BenchParams,
    Command,
    ContactForceRecord,
    Observation,
    SimulatedBench,
    Surface,
    TrialResult,
    calibrate_slope,
    check_compliance,
    mount_compliance,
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
    "summarise_engagement_times",
    "SweepProblem",
    "SweepTimeObjective",
    "KThetaOptimum",
    "RobustK",
    "grid_sweep_times",
    "optimise_k_theta",
    "robust_k",
    "uncertainty_for_ratio",
    # chapter 2: manipulator, impact model, SCARA, optimisation
    "LinkInertia",
    "DHJoint",
    "SerialManipulator",
    "SymbolicManipulator",
    "dh_matrix",
    "pseudo_inertia",
    "ImpactModel",
    "ImpactResult",
    "impact_frame",
    "ScaraParameters",
    "ScaraState",
    "ScaraImpact",
    "scara_manipulator",
    "scara_impact_model",
    "ImpactConditions",
    "ConfigurationBounds",
    "ConfigurationOptimum",
    "PlacementProblem",
    "PlacementOptimum",
    "optimise_configuration",
    "pareto_front",
    "configuration_grid",
    "optimise_placement",
    "refine_placement",
    "placement_grid",
    "inverse_kinematics",
    # chapter 4: simulated bench, force-based strategy, compliance identification
    "SimulatedBench",
    "BenchParams",
    "Surface",
    "mount_compliance",
    "check_compliance",
    "calibrate_slope",
    "TrialResult",
    "Observation",
    "Command",
    "ContactForceRecord",
    "ForceStrategy",
    "StrategyParams",
    "move_up_h1",
    "verification_depth_h2",
    "identify_compliance",
    "ComplianceEstimate",
    "scaled_error",
]
