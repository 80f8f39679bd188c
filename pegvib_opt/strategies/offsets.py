"""Distributions of the hole offset over U for the strategy objectives: uniform (the
project's default reading) or Gaussian with σ per axis, centred on C_t and truncated
to U (the hole lies in U by definition of U)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import erf

from .. import _validate as _v
from ..errors import ParameterError
from ..geometry import Uncertainty

__all__ = ["OffsetModel"]


@dataclass(frozen=True)
class OffsetModel:
    """``kind`` "uniform" or "gaussian"; ``sigma_x_m``, ``sigma_y_m`` (> 0) for Gaussian."""

    kind: str = "uniform"
    sigma_x_m: float | None = None
    sigma_y_m: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("uniform", "gaussian"):
            raise ParameterError(f"offsets kind must be 'uniform' or 'gaussian' (got {self.kind!r})")
        if self.kind == "gaussian":
            sx = _v.positive("sigma_x_m", self.sigma_x_m)
            sy = sx if self.sigma_y_m is None else _v.positive("sigma_y_m", self.sigma_y_m)
            object.__setattr__(self, "sigma_x_m", sx)
            object.__setattr__(self, "sigma_y_m", sy)

    @classmethod
    def gaussian_mm(cls, sigma_x_mm: float, sigma_y_mm: float | None = None) -> OffsetModel:
        sx = _v.positive("sigma_x_mm", sigma_x_mm) * 1e-3
        sy = sx if sigma_y_mm is None else _v.positive("sigma_y_mm", sigma_y_mm) * 1e-3
        return cls("gaussian", sx, sy)

    @property
    def sigma_m(self) -> tuple[float, float]:
        return float(self.sigma_x_m), float(self.sigma_y_m)

    @property
    def label(self) -> str:
        if self.kind == "uniform":
            return "uniform over U"
        return f"gaussian σ = ({self.sigma_x_m * 1e3:g}, {self.sigma_y_m * 1e3:g}) mm, in U"

    def _axis_cdf(self, z: np.ndarray, sigma: float) -> np.ndarray:
        return 0.5 * (1.0 + erf(np.asarray(z, float) / (sigma * math.sqrt(2.0))))

    def mass_in(self, u: Uncertainty) -> float:
        """Probability of U under the untruncated distribution (1 for uniform)."""
        if self.kind == "uniform":
            return 1.0
        x0, x1, y0, y1 = u.bounds_m
        sx, sy = self.sigma_m
        px = self._axis_cdf(x1, sx) - self._axis_cdf(x0, sx)
        py = self._axis_cdf(y1, sy) - self._axis_cdf(y0, sy)
        return float(px * py)

    def cell_weights(self, xs: np.ndarray, ys: np.ndarray, hx: float, hy: float) -> np.ndarray:
        """Exact probability of each grid cell (centres ``xs`` × ``ys``, sides hx, hy);
        sums to 1 over U."""
        nx, ny = len(xs), len(ys)
        if self.kind == "uniform":
            return np.full((nx, ny), 1.0 / (nx * ny))
        sx, sy = self.sigma_m
        ex = np.concatenate((xs - hx / 2.0, [xs[-1] + hx / 2.0]))
        ey = np.concatenate((ys - hy / 2.0, [ys[-1] + hy / 2.0]))
        wx = np.diff(self._axis_cdf(ex, sx))
        wy = np.diff(self._axis_cdf(ey, sy))
        w = np.outer(wx, wy)
        return w / w.sum()

    def sample(self, u: Uncertainty, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` offsets (n, 2) in m drawn from the model on U (rejection for Gaussian)."""
        n = _v.positive_int("n", n)
        x0, x1, y0, y1 = u.bounds_m
        if self.kind == "uniform":
            return np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)])
        out = np.empty((0, 2))
        sx, sy = self.sigma_m
        while len(out) < n:
            z = rng.standard_normal((2 * n, 2)) * np.array([sx, sy])
            ok = (z[:, 0] >= x0) & (z[:, 0] <= x1) & (z[:, 1] >= y0) & (z[:, 1] <= y1)
            out = np.vstack((out, z[ok]))
        return out[:n]
