"""Chapter 4: force-based engagement. The simulated bench (:mod:`.bench`), the
Fig 4.4 search/insert strategy (:mod:`.strategy`), compliance identification
(:mod:`.compliance`) and plots (:mod:`.plots`).
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(
    __name__,
    submod_attrs={
        "bench": ["BenchParams", "Command", "ContactForceRecord", "Observation", "SimulatedBench", "Surface", "TrialResult", "calibrate_slope", "check_compliance", "mount_compliance"],
        "compliance": ["ComplianceEstimate", "identify_compliance", "scaled_error"],
        "strategy": ["ForceStrategy", "StrategyParams", "move_up_h1", "verification_depth_h2"],
    },
)
