"""Co-design of chamfer, vibration and hole placement (issue 11): the design problem,
one-design evaluation, the Optuna + IPOPT solver, the exhaustive grid check."""

from .problem import (
    FEASIBILITY_TOL,
    STATISTICS,
    CoDesignProblem,
    Design,
    DesignResult,
    evaluate_design,
    omega_limits,
    paper_design,
    search_statistics,
    worst_case_impact,
)

__all__ = [
    "FEASIBILITY_TOL",
    "STATISTICS",
    "CoDesignProblem",
    "Design",
    "DesignResult",
    "evaluate_design",
    "omega_limits",
    "paper_design",
    "search_statistics",
    "worst_case_impact",
]
