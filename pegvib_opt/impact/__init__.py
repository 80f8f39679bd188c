"""Chapter 2: the impact model. Lagrange's equation for impact on a general serial
manipulator (:mod:`.manipulator`, :mod:`.model`), the SCARA instance
(:mod:`.scara`), parameter sweeps around the nominal point (:mod:`.sweeps`), the
Section 2.5 claims (:mod:`.claims_check`), configuration/chamfer optimisation
(:mod:`.configuration`), hole placement (:mod:`.placement`), plots (:mod:`.plots`) and
Stronge's energetic stick-slip law beside the paper's (:mod:`.stronge`, :mod:`.laws`,
:mod:`.law_comparison`).
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(
    __name__,
    submod_attrs={
        "manipulator": ["DHJoint", "LinkInertia", "SerialManipulator", "SymbolicManipulator", "dh_matrix", "pseudo_inertia"],
        "model": ["ImpactModel", "ImpactResult", "impact_frame"],
        "stronge": ["REGIMES", "stronge_impulse"],
        "law_comparison": ["claims_comparison", "law_comparison_table", "placement_radius_optimum"],
        "configuration": ["ConfigurationBounds", "ConfigurationOptimum", "ImpactConditions", "configuration_grid", "grid_best", "objective_value", "optimise_configuration", "pareto_front"],
        "placement": ["PlacementOptimum", "PlacementProblem", "inverse_kinematics", "optimise_placement", "placement_grid", "placement_map", "refine_placement", "worst_over_phi"],
        "placement_search": ["PlacementCheck", "search_placement", "verify_placement"],
        "nominal": ["D3_NOMINAL_M", "NOMINAL_POINT"],
        "scara": ["ScaraImpact", "ScaraParameters", "ScaraState", "scara_impact_model", "scara_manipulator"],
        "sweeps": ["SweepSetting", "line_sweep", "random_sensitivity", "sweep_grid"],
        "claims_check": ["impact_claims"],
    },
)
