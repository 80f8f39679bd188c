"""Chapter 2: the impact model. Lagrange's equation for impact on a general serial
manipulator (:mod:`.manipulator`, :mod:`.model`), the SCARA instance
(:mod:`.scara`), configuration/chamfer/placement optimisation (:mod:`.placement`)
and plots (:mod:`.plots`).
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(
    __name__,
    submod_attrs={
        "manipulator": ["DHJoint", "LinkInertia", "SerialManipulator", "SymbolicManipulator", "dh_matrix", "pseudo_inertia"],
        "model": ["ImpactModel", "ImpactResult", "impact_frame"],
        "placement": ["ConfigurationBounds", "ConfigurationOptimum", "ImpactConditions", "PlacementOptimum", "PlacementProblem", "configuration_grid", "inverse_kinematics", "optimise_configuration", "optimise_placement", "pareto_front", "placement_grid", "refine_placement"],
        "scara": ["ScaraImpact", "ScaraParameters", "ScaraState", "scara_impact_model", "scara_manipulator"],
    },
)
