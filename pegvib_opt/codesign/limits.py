"""The ω limits of one chamfer and ratio k (Eqs 3.7, 3.9, 3.10 and the robot's range);
re-exported by :mod:`.problem`."""

from __future__ import annotations

from dataclasses import dataclass

from ..search.vibration import amplitudes, frequency_limits
from .definition import CoDesignProblem

__all__ = ["OmegaLimits", "omega_limits"]


@dataclass(frozen=True)
class OmegaLimits:
    """Upper limits on ω (rad/s) for one (α, w, k): Eq 3.7 (stop delay), Eq 3.9
    (chamfer escape), Eq 3.10 (resonance, ``inf`` without ω_n), the robot's maximum, their
    minimum ``upper_rad_s`` and its name ``binding``; ``lower_rad_s`` the robot's minimum."""

    delay_rad_s: float
    chamfer_rad_s: float
    resonance_rad_s: float
    robot_rad_s: float
    upper_rad_s: float
    lower_rad_s: float
    binding: str

    @property
    def empty(self) -> bool:
        return self.upper_rad_s < self.lower_rad_s


def omega_limits(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                 k: float) -> OmegaLimits:
    """Eqs 3.7, 3.9, 3.10 (through :func:`~pegvib_opt.search.vibration.frequency_limits`)
    and the robot's ω range for a chamfer (α, w) and ratio k."""
    ph = problem.peg_hole(alpha_rad, chamfer_width_m)
    amp = amplitudes(problem.uncertainty, ph.tolerance_box(), safety_factor=problem.safety_factor)
    lim = frequency_limits(a_m=amp.a_m, b_m=amp.b_m, k=k, delay_s=problem.delay_s,
                           insertion_speed_m_s=problem.cond.insertion_speed_m_s,
                           chamfer=ph.chamfer, peg_hole=ph,
                           natural_frequency_rad_s=problem.omega_n_rad_s)
    lo, hi = problem.omega_range_rad_s
    upper, binding = (lim.omega_rad_s, lim.binding) if lim.omega_rad_s < hi else (hi, "robot maximum")
    return OmegaLimits(lim.delay_rad_s, lim.chamfer_rad_s, lim.resonance_rad_s, hi, upper, lo,
                       binding)
