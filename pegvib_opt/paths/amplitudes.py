"""The amplitudes of the Lissajous sweep (paper 3.3, Eq 3.3): what a path must reach to
cover U. Here, below both the path families and chapter 3's search (which re-exports
them from :mod:`pegvib_opt.search.vibration`), so the paths import nothing from search."""

from __future__ import annotations

from dataclasses import dataclass

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import ToleranceBox, Uncertainty

__all__ = ["Amplitudes", "amplitudes"]


@dataclass(frozen=True)
class Amplitudes:
    """Vibration amplitudes A (x) and B (y) in metres, and the path centre offset
    (m) from C_t that makes an asymmetric U symmetric about the path."""

    a_m: float
    b_m: float
    x0_m: float = 0.0
    y0_m: float = 0.0


def amplitudes(
    uncertainty: Uncertainty, tolerance: ToleranceBox, *, safety_factor: float = 1.0
) -> Amplitudes:
    """Minimum amplitudes of Eq 3.3, times ``safety_factor`` (≥ 1).

    Eq 3.3: A ≥ max(U¹ₓ − Tₓ/2, U²ₓ − Tₓ/2), B likewise; the paper takes the equal
    sign. The path is centred on C_t (x0 = y0 = 0) as in the paper. When T ⊇ U
    along an axis the amplitude along it is 0 (no motion needed).
    """
    if not isinstance(uncertainty, Uncertainty):
        raise ParameterError(
            f"uncertainty must be an Uncertainty (got {type(uncertainty).__name__})"
        )
    if not isinstance(tolerance, ToleranceBox):
        raise ParameterError(f"tolerance must be a ToleranceBox (got {type(tolerance).__name__})")
    s = _v.in_range("safety_factor", safety_factor, 1.0, 10.0)
    a = max(uncertainty.ux1_m, uncertainty.ux2_m) - tolerance.tx_m / 2.0
    b = max(uncertainty.uy1_m, uncertainty.uy2_m) - tolerance.ty_m / 2.0
    return Amplitudes(max(a, 0.0) * s, max(b, 0.0) * s)
