"""pegvib_opt: optimisation and design-space exploration for vibration-assisted
robotic peg-in-hole assembly, after H.-T. Liao, *Vibration as an aid in robotic
peg-in-hole assembly* (NJIT, 1995).

Units: SI inside (m, s, rad, kg, N). Millimetres appear only at the edges where
the paper uses them (CLI options, study files and CSV columns whose names end in
``_mm``).
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import ModelError, ParameterError

__all__ = ["__version__", "ParameterError", "ModelError"]
