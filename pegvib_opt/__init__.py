"""pegvib_opt: optimisation and design-space exploration for vibration-assisted
robotic peg-in-hole assembly, after H.-T. Liao, *Vibration as an aid in robotic
peg-in-hole assembly* (NJIT, 1995).

Layout (docs/architecture.md): one subpackage per concept — :mod:`.impact`
(chapter 2), :mod:`.search` (chapter 3), :mod:`.engagement` (chapter 4),
:mod:`.paths` (every search path), :mod:`.strategies` (search strategies under robot
limits), :mod:`.codesign` — plus :mod:`.runs` (how a run is recorded and run),
:mod:`.schemas` (what a study file means), :mod:`.workflows` and :mod:`.cli`; shared
pieces (errors, units, validation, TOML loading, claims, geometry, figure and table
style) sit at the top. Old module paths (``pegvib_opt.path``,
``pegvib_opt.search.strategy_*``, ``pegvib_opt.provenance``, ...) still import, with a
DeprecationWarning, for one release (:mod:`._compat`).

Units: SI inside (m, s, rad, kg, N). Millimetres appear only at the edges where
the paper uses them (CLI options, study files and CSV columns whose names end in
``_mm``).

The public names below are loaded on first use (``lazy_loader``), so
``import pegvib_opt`` stays light; ``from pegvib_opt import X`` works for each.
"""

from __future__ import annotations

import lazy_loader as _lazy

from . import _compat

__version__ = "0.1.0"

_compat.install()

_lazy_getattr, __dir__, _all = _lazy.attach(
    __name__,
    submodules=["impact", "search", "engagement", "paths", "strategies", "codesign", "runs",
                "schemas", "cli", "workflows"],
    submod_attrs={
        "codesign.problem": ["CoDesignProblem", "Design", "DesignResult", "evaluate_design", "paper_design"],
        "codesign.solve": ["SolverSettings", "optimise_codesign", "placement_table"],
        "engagement.bench": ["BenchParams", "Command", "ContactForceRecord", "Observation", "SimulatedBench", "Surface", "TrialResult", "calibrate_slope", "check_compliance", "mount_compliance"],
        "engagement.compliance": ["ComplianceEstimate", "identify_compliance", "scaled_error"],
        "engagement.strategy": ["ForceStrategy", "StrategyParams", "move_up_h1", "verification_depth_h2"],
        "errors": ["ModelError", "ParameterError"],
        "geometry": ["Chamfer", "PegHole", "ToleranceBox", "Uncertainty"],
        "impact.manipulator": ["DHJoint", "LinkInertia", "SerialManipulator", "SymbolicManipulator", "dh_matrix", "pseudo_inertia"],
        "impact.configuration": ["objective_value"],
        "impact.energy": ["EnergyGainSurvey", "energy_gain_survey"],
        "impact.model": ["ImpactModel", "ImpactResult", "impact_frame"],
        "impact.stronge": ["stronge_impulse"],
        "impact.phi_worst": ["PhiWorstCase", "verified_worst"],
        "impact.placement": ["ConfigurationBounds", "ConfigurationOptimum", "ImpactConditions", "PlacementOptimum", "PlacementProblem", "configuration_grid", "inverse_kinematics", "optimise_configuration", "optimise_placement", "pareto_front", "placement_grid", "refine_placement"],
        "impact.scara": ["ScaraImpact", "ScaraParameters", "ScaraState", "scara_impact_model", "scara_manipulator"],
        "paths.trajectories": ["LissajousPath", "SampledPath"],
        "paths": ["LissajousDesign", "RasterDesign", "RobotLimits", "Scene", "SpiralDesign", "WaypointDesign", "LimitViolation"],
        "strategies.evaluate": ["OffsetModel", "StrategyFigures", "StrategyObjective", "evaluate_path", "lower_bound", "optimise_strategy"],
        "schemas": ["load_study_config", "study_defaults"],
        "workflows._entry": ["run_study"],
        "runs.results": ["StudyResults", "load_results"],
        "runs.log": ["configure_logging"],
        "search.coverage": ["CoverageResult", "EngagementTimeStats", "coverage_time", "engagement_time_stats", "engagement_times", "first_hit_times", "summarise_engagement_times"],
        "search.frequency_search": ["RobustK", "SweepProblem", "grid_sweep_times", "robust_k", "uncertainty_for_ratio"],
        "search.optuna_search": ["KThetaOptimum", "SweepTimeObjective", "optimise_k_theta"],
        "search.sweep": ["PaperReading", "SweepResult", "paper_lines", "paper_sweep_time", "paper_sweep_time_map", "paper_sweep_time_stepping"],
        "search.vibration": ["Amplitudes", "FrequencyLimits", "amplitudes", "frequency_limits", "max_lateral_speed"],
    },
)



def __getattr__(name: str):
    """Public names and subpackages on first use; old module names (``pegvib_opt.path``,
    ``pegvib_opt.provenance``, ...) as their new modules, with a DeprecationWarning."""
    try:
        return _lazy_getattr(name)
    except AttributeError:
        mod = _compat.old_attribute(__name__, name)
        if mod is None:
            raise
        return mod


__all__ = [
    "__version__",
    "ParameterError",
    "ModelError",
    # study files: the validated, complete configuration of a study and its defaults
    "load_study_config",
    "study_defaults",
    # running a study from Python and reading any results folder back
    "run_study",
    "load_results",
    "StudyResults",
    "configure_logging",
    # chapter 3: geometry, vibration parameters, paths, sweep criteria, search
    "Chamfer",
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
    "engagement_times",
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
    # search strategies (chapters 3 and 4): path families, robot limits, objectives
    "RobotLimits",
    "LimitViolation",
    "Scene",
    "LissajousDesign",
    "SpiralDesign",
    "RasterDesign",
    "WaypointDesign",
    "OffsetModel",
    "StrategyFigures",
    "StrategyObjective",
    "evaluate_path",
    "lower_bound",
    "optimise_strategy",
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
    "stronge_impulse",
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
    "objective_value",
    "verified_worst",
    "PhiWorstCase",
    "energy_gain_survey",
    "EnergyGainSurvey",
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
    # co-design of chamfer, vibration and placement (issue 11)
    "CoDesignProblem",
    "Design",
    "DesignResult",
    "evaluate_design",
    "paper_design",
    "SolverSettings",
    "optimise_codesign",
    "placement_table",
]


def _guard() -> None:  # worker processes of a study command exit when it is killed
    import os

    if os.environ.get("PEGVIB_OPT_STUDY_PID"):
        from .runs.parallel import _watch_parent

        _watch_parent()


_guard()
