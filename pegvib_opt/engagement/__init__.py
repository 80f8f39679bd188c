"""Chapter 4: force-based engagement.

- :mod:`.protocol`: what controller and bench exchange (Observation, Command, Event);
- :mod:`.strategy`: the Fig 4.4 search/insert controller (imports only the protocol);
- :mod:`.surface`, :mod:`.mount`, :mod:`.contact`: the hole piece, the compliant
  mount (Eq 4.1) and the contact solve;
- :mod:`.params`, :mod:`.bench`: the simulated bench and its results;
- :mod:`.compliance`: identification of C (cvxpy); :mod:`.calibration`: the calibration
  record and the press tests (Eq 4.3's effective compliance) as experiments;
- :mod:`.experiments`: the chapter's experiments as library functions;
- :mod:`.plots`: figures (``ax=`` in, ``ax`` out).
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(
    __name__,
    submod_attrs={
        "bench": ["SimulatedBench", "calibrate_slope"],
        "params": ["BenchParams", "ContactForceRecord", "TrialResult"],
        "protocol": ["Command", "Controller", "Event", "Observation", "TrialEvent"],
        "surface": ["Surface"],
        "mount": ["check_compliance", "mount_compliance", "DEFAULT_COMPLIANCE"],
        "compliance": ["ComplianceEstimate", "identify_compliance", "scaled_error"],
        "strategy": ["ForceStrategy", "StrategyParams", "move_up_h1", "verification_depth_h2"],
    },
)
