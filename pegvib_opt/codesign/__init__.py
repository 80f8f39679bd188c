"""Co-design of chamfer, vibration and hole placement (issues 11, 23): the design problem
(impact with the table's velocity at first contact), one-design evaluation, the Optuna +
IPOPT + Nelder-Mead solver, the verification search, the chapter-4 bench of a design."""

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
