"""Search strategies under robot limits (chapters 3 and 4): engagement-time figures of
any path family with guaranteed brackets (:mod:`.evaluate`, the exact polyline field in
:mod:`.field`), the physical lower bound (:mod:`.bound`), offset models
(:mod:`.offsets`), the chapter-4 bench of the best paths (:mod:`.bench`), the claims
(:mod:`.claims`), table rows and CSV form (:mod:`.rows`, :mod:`.tables`), plots
(:mod:`.plots`), and the study's figure, bench and Pareto sections (:mod:`.figure_section`,
:mod:`.bench_section`, :mod:`.pareto_section`; their settings object, :class:`pegvib_opt.schemas.strategies.Ctx`,
comes from the study file's schema).
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(
    __name__,
    submod_attrs={
        "bench": ["BenchSummary", "bench_trials", "predicted_times", "summarise_bench"],
        "bound": ["LowerBound", "lower_bound"],
        "evaluate": ["Bracket", "StrategyFigures", "StrategyObjective", "StrategyOptimum",
                     "evaluate_path", "first_hit_field", "optimise_strategy"],
        "field": ["grid_centres", "polyline_first_hit"],
        "offsets": ["OffsetModel"],
    },
)
