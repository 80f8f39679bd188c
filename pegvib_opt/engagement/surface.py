"""The hole piece's top surface (paper 4.6: the unlevel plate whose tilt makes the
contact force swing during the sweep)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v

__all__ = ["Surface"]


@dataclass(frozen=True)
class Surface:
    """The hole piece's top surface in the hole frame (m).

    z_s = slope_x·x + slope_y·y + a_w·sin(2πx/λ + φ_x)·sin(2πy/λ + φ_y).

    Defaults and why:
    * ``slope_y`` = 0.00849 (0.49°), ``slope_x`` = 0: the tilt is the input
      calibration the issue asks for. It was chosen (``calibrate_slope`` in the
      engagement workflow reproduces it) so that the noise-free 25 Hz peak-to-valley
      f_z of the paper's contact-force experiment (A = B = 4 mm, ω = 4 rad/s, 0.2 mm
      deep, 10 s) is 42 N. It runs along y because the paper finds the largest f_z
      swing together with the largest f_y swing ("the peg is moving more in the y
      direction", 4.6). The A = 8 mm and ω results are then predictions.
    * waviness amplitude 3 µm, wavelength 25 mm (about one peg diameter): the
      flatness of a milled plate, small next to the tilt.
    """

    slope_x: float = 0.0
    slope_y: float = 0.00849
    waviness_amplitude_m: float = 3e-6
    waviness_wavelength_m: float = 25e-3
    waviness_phase_x_rad: float = 0.3
    waviness_phase_y_rad: float = 1.1

    def __post_init__(self) -> None:
        for name in ("slope_x", "slope_y"):
            object.__setattr__(self, name, _v.in_range(name, getattr(self, name), -0.2, 0.2))
        object.__setattr__(self, "waviness_amplitude_m",
                           _v.in_range("waviness_amplitude_m", self.waviness_amplitude_m, 0.0,
                                       1e-3, unit="m"))
        object.__setattr__(self, "waviness_wavelength_m",
                           _v.positive("waviness_wavelength_m", self.waviness_wavelength_m))
        for name in ("waviness_phase_x_rad", "waviness_phase_y_rad"):
            object.__setattr__(self, name, _v.finite(name, getattr(self, name)))

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface height (m) at hole-frame points (m)."""
        z = self.slope_x * x + self.slope_y * y
        if self.waviness_amplitude_m > 0.0:
            kw = 2.0 * math.pi / self.waviness_wavelength_m
            z = z + self.waviness_amplitude_m * np.sin(kw * x + self.waviness_phase_x_rad) \
                * np.sin(kw * y + self.waviness_phase_y_rad)
        return z

    def with_slope(self, slope_x: float, slope_y: float) -> Surface:
        return Surface(slope_x, slope_y, self.waviness_amplitude_m, self.waviness_wavelength_m,
                       self.waviness_phase_x_rad, self.waviness_phase_y_rad)

