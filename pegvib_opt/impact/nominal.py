"""The nominal point of chapter 2, defined once (no heavy imports, so the CLI can use it
for its defaults). See the README's "Defaults where the paper is silent".
"""

from __future__ import annotations

from typing import Any

__all__ = ["D3_NOMINAL_M", "NOMINAL_POINT"]

D3_NOMINAL_M = 0.2
"""Nominal joint-3 displacement d3 (m, Table 2.2), used by the studies, the
configuration and placement problems and the CLI (d3 enters neither Pn nor γ)."""

NOMINAL_POINT: dict[str, Any] = {
    "theta1_deg": 0.0, "theta2_deg": 90.0, "d3_m": D3_NOMINAL_M, "theta4_deg": 0.0,
    "theta1_dot_rad_s": 0.0, "theta2_dot_rad_s": 0.0, "insertion_speed_m_s": 0.05,
    "theta4_dot_rad_s": 0.0, "alpha_deg": 45.0, "phi_deg": 45.0, "e": 0.3, "mu": 0.2,
    "mu_prime": None, "dx_m": 0.0, "dy_m": 0.0,
}
"""The nominal point of the chapter-2 study, angles in degrees: θ1 = 0, θ2 = 90° (not in
the paper: elbow at a right angle), d3 = 0.2 m, θ4 = 0, the peg moving straight down at
ḋ3 = 0.05 m/s (the 50 mm/s of the chapter-4 bench) with the other joints at rest,
α = 45°, φ = 45°, e = 0.3, μ = μ' = 0.2 (μ' = None: equal to μ), contact on the joint-4
axis. Copy it before changing it."""
