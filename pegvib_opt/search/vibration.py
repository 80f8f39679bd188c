"""Vibration amplitude and frequency selection (paper 3.3–3.4, Eqs 3.3–3.11)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import Chamfer, PegHole
from ..paths.amplitudes import Amplitudes, amplitudes  # the Eq 3.3 amplitudes live with the paths

__all__ = ["Amplitudes", "FrequencyLimits", "amplitudes", "frequency_limits", "max_lateral_speed"]


def max_lateral_speed(a_m: float, b_m: float, omega_rad_s: float, k: float) -> float:
    """Eq 3.5: v_l = ω √(A² + (kB)²) (m/s), the largest lateral speed of the sweep."""
    a = _v.nonnegative("a_m", a_m)
    b = _v.nonnegative("b_m", b_m)
    w = _v.positive("omega_rad_s", omega_rad_s)
    kk = _v.positive("k", k)
    return w * math.hypot(a, kk * b)


@dataclass(frozen=True)
class FrequencyLimits:
    """The three upper limits on the x-frequency ω (rad/s) and the choice of Eq 3.11.

    ``delay_rad_s`` Eq 3.7 (motion during the stop delay t_d must stay within
    2(w + cR)); ``chamfer_rad_s`` Eq 3.9 (no escape up the chamfer); ``resonance_rad_s``
    Eq 3.10 (ω_n/2, ``inf`` when ω_n is not given); ``omega_rad_s`` their minimum;
    ``binding`` names the limit that sets it.
    """

    delay_rad_s: float
    chamfer_rad_s: float
    resonance_rad_s: float
    omega_rad_s: float
    binding: str


def frequency_limits(
    *,
    a_m: float,
    b_m: float,
    k: float,
    delay_s: float,
    insertion_speed_m_s: float,
    chamfer: Chamfer | None = None,
    peg_hole: PegHole | None = None,
    natural_frequency_rad_s: float | None = None,
) -> FrequencyLimits:
    """Eqs 3.7, 3.9, 3.10 and 3.11.

    Eq 3.7: ω ≤ 2(w + cR) / (t_d √(A² + (kB)²)).
    Eq 3.9: ω < v_i tan α / √(A² + (kB)²) (from v_t = v_i sin α − v_l cos α ≥ 0,
    Eq 3.8 as corrected in PAPER-GUIDE.md).
    Eq 3.10: ω < ω_n / 2.

    ``chamfer`` (default: ``peg_hole``'s) gives α, its angle from the part face
    (:attr:`~pegvib_opt.geometry.Chamfer.angle_from_face_rad`); the capture diameter
    2(w + cR) uses ``peg_hole``'s chamfer width and clearance.
    """
    ph = peg_hole or PegHole()
    a = _v.nonnegative("a_m", a_m)
    b = _v.nonnegative("b_m", b_m)
    kk = _v.positive("k", k)
    td = _v.positive("delay_s", delay_s)
    vi = _v.positive("insertion_speed_m_s", insertion_speed_m_s)
    if chamfer is None:
        chamfer = ph.chamfer
    if not isinstance(chamfer, Chamfer):
        raise ParameterError(f"chamfer must be a Chamfer (got {chamfer!r})")
    if natural_frequency_rad_s is None:
        res = math.inf
    else:
        res = _v.positive("natural_frequency_rad_s", natural_frequency_rad_s) / 2.0
    norm = math.hypot(a, kk * b)
    if norm == 0.0:
        delay = chamfer_w = math.inf
    else:
        delay = 2.0 * (ph.chamfer_width_m + ph.clearance_m) / (td * norm)
        chamfer_w = chamfer.escape_speed_limit_m_s(vi) / norm
    limits = {"delay (Eq 3.7)": delay, "chamfer escape (Eq 3.9)": chamfer_w,
              "resonance (Eq 3.10)": res}
    binding = min(limits, key=limits.get)
    return FrequencyLimits(delay, chamfer_w, res, limits[binding], binding)
