"""The paper's Lissajous sweep (Eq 3.1) behind the path protocol: a thin wrapper of
:class:`pegvib_opt.path.LissajousPath` (unchanged) that adds acceleration, jerk,
the sampled form and the Optuna space.

Amplitudes follow Eq 3.3 (times ``safety_factor``); ω defaults to the largest the
limits allow over the trial. For the Lissajous path the generalised limits of
:mod:`.limits` are implied by the paper's: |ċ| ≤ ω√(A² + (kB)²) (Eq 3.5), so Eq 3.7'
and 3.9' hold whenever Eqs 3.7 and 3.9 do — but that bound is reached only when both
cosines peak together, so the design ω is found by the same check every family
meets (speed, acceleration, jerk and windowed travel of the actual path over
[0, trial]), starting from the analytic ω. Like the paper's path it starts at full
speed at t = 0 (``starts_from_rest = False``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate as _v
from .amplitudes import amplitudes
from .base import ParamSpec, Scene, check_budget
from .trajectories import LissajousPath, SampledPath

__all__ = ["LissajousDesign", "LissajousTrajectory"]


class LissajousTrajectory:
    """A :class:`LissajousPath` with the protocol's extras (analytic throughout)."""

    family = "lissajous"
    starts_from_rest = False
    duration_s = math.inf
    has_jerk = True

    def __init__(self, path: LissajousPath, params: dict | None = None) -> None:
        self.path = path
        self.params = dict(params or {})

    def position(self, t_s):
        return self.path.position(t_s)

    def velocity(self, t_s):
        return self.path.velocity(t_s)

    def acceleration(self, t_s):
        p = self.path
        t = np.asarray(t_s, float)
        w, kw = p.omega_rad_s, p.k * p.omega_rad_s
        return (-p.a_m * w * w * np.sin(w * t), -p.b_m * kw * kw * np.sin(kw * t + p.theta_rad))

    def jerk(self, t_s):
        p = self.path
        t = np.asarray(t_s, float)
        w, kw = p.omega_rad_s, p.k * p.omega_rad_s
        return (-p.a_m * w ** 3 * np.cos(w * t), -p.b_m * kw ** 3 * np.cos(kw * t + p.theta_rad))

    @property
    def period_s(self) -> float:
        return 2.0 * math.pi / self.path.omega_rad_s

    @property
    def peak_speed_m_s(self) -> float:
        return self.path.max_lateral_speed_m_s

    def default_dt_s(self) -> float:
        return min(2e-3, self.period_s / 2000.0)

    def sampled(self, t_end_s: float | None = None, dt_s: float | None = None) -> SampledPath:
        t_end = 60.0 if t_end_s is None else _v.positive("t_end_s", t_end_s)
        dt = self.default_dt_s() if dt_s is None else _v.positive("dt_s", dt_s)
        n = check_budget(int(math.ceil(t_end / dt)) + 1, f"sampling {t_end:g} s at dt {dt:g} s")
        t = np.linspace(0.0, t_end, max(n, 2))
        x, y = self.path.position(t)
        return SampledPath(t, x, y)

    def chord_error_m(self, dt_s: float) -> float:
        p = self.path
        acc = p.omega_rad_s ** 2 * math.hypot(p.a_m, p.k ** 2 * p.b_m)
        return acc * dt_s * dt_s / 8.0

    def describe(self) -> dict:
        p = self.path
        return {"family": self.family, **self.params, "a_mm": p.a_m * 1e3, "b_mm": p.b_m * 1e3,
                "omega_rad_s": p.omega_rad_s, "k": p.k, "theta_deg": math.degrees(p.theta_rad),
                "duration_s": math.inf, "peak_speed_mm_s": self.peak_speed_m_s * 1e3,
                "starts_from_rest": False}


@dataclass(frozen=True)
class LissajousDesign:
    """``k``, ``theta_rad`` (Eq 3.1), ``omega_rad_s`` (default: the largest the limits
    allow over the scene's trial, :meth:`max_omega_rad_s`), ``safety_factor`` on the
    Eq 3.3 amplitudes."""

    k: float = 1.1
    theta_rad: float = 0.0
    omega_rad_s: float | None = None
    safety_factor: float = 1.0

    family = "lissajous"

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", _v.positive("k", self.k))
        object.__setattr__(self, "theta_rad", _v.finite("theta_rad", self.theta_rad))
        if self.omega_rad_s is not None:
            object.__setattr__(self, "omega_rad_s", _v.positive("omega_rad_s", self.omega_rad_s))
        object.__setattr__(self, "safety_factor",
                           _v.in_range("safety_factor", self.safety_factor, 1.0, 10.0))

    @staticmethod
    def space(scene: Scene) -> list[ParamSpec]:
        return [ParamSpec("k", 0.5, 1.5), ParamSpec("theta_rad", 0.0, math.pi),
                ParamSpec("safety_factor", 1.0, 1.2)]

    def analytic_omega_rad_s(self, scene: Scene) -> float:
        """The paper's rule: ω from the Eq 3.5-type bounds |ċ| ≤ ω√(A²+(kB)²),
        |c̈| ≤ ω²√(A²+k⁴B²), |c⃛| ≤ ω³√(A²+k⁶B²) (sufficient, often not reached)."""
        amp = amplitudes(scene.uncertainty, scene.tolerance, safety_factor=self.safety_factor)
        speed_norm = math.hypot(amp.a_m, self.k * amp.b_m)
        if speed_norm == 0.0:
            return 1.0
        lim = scene.limits
        out = min(lim.design_speed_m_s / speed_norm,
                  math.sqrt(lim.max_accel_m_s2 / math.hypot(amp.a_m, self.k ** 2 * amp.b_m)))
        if lim.max_jerk_m_s3 is not None:
            out = min(out, (lim.max_jerk_m_s3 / math.hypot(amp.a_m, self.k ** 3 * amp.b_m))
                      ** (1.0 / 3.0))
        return out

    def max_omega_rad_s(self, scene: Scene) -> float:
        """The largest ω whose path meets every limit over the trial [0, scene.trial_s]
        by the same check as every other family (:meth:`RobotLimits.report`), not by the
        Eq 3.5 bound: from the analytic ω (which passes), fixed-point steps
        ω ← ω·min_limit (limit/value)^(1/p) (p = 1 speed and travel, 2 acceleration,
        3 jerk), keeping the largest ω that passes."""
        w0 = self.analytic_omega_rad_s(scene)
        amp = amplitudes(scene.uncertainty, scene.tolerance, safety_factor=self.safety_factor)
        if math.hypot(amp.a_m, amp.b_m) == 0.0:
            return w0
        lim = scene.limits
        best, w = w0, w0
        for _ in range(12):
            rep = self._report(amp, w, scene)
            ratios = [lim.max_speed_m_s / rep.peak_speed_m_s,
                      lim.chamfer_speed_limit_m_s / rep.peak_speed_m_s,
                      lim.sensor_speed_limit_m_s / rep.peak_speed_m_s,
                      lim.stop_travel_limit_m / rep.stop_travel_m,
                      math.sqrt(lim.max_accel_m_s2 / rep.peak_accel_m_s2)]
            if lim.max_jerk_m_s3 is not None:
                ratios.append((lim.max_jerk_m_s3 / rep.peak_jerk_m_s3) ** (1.0 / 3.0))
            r = min(ratios)
            if rep.ok and w > best:
                best = w
            if abs(r - 1.0) < 1e-7 and rep.ok:
                break
            w = w * (r * (1.0 - 2e-7) if r < 1.0 else r)
        return best

    def _report(self, amp, w, scene: Scene):
        path = LissajousTrajectory(LissajousPath(amp.a_m, amp.b_m, w, self.k, self.theta_rad))
        # a grid of ≥ 200 steps per fastest period (peaks and windows are then refined)
        dt = min(scene.limits.stop_delay_s / 50.0, 2.0 * math.pi / (w * max(1.0, self.k)) / 200)
        return scene.limits.report(path, t_end_s=scene.trial_s, dt_s=dt)

    def build(self, scene: Scene) -> LissajousTrajectory:
        amp = amplitudes(scene.uncertainty, scene.tolerance, safety_factor=self.safety_factor)
        w = self.omega_rad_s if self.omega_rad_s is not None else self.max_omega_rad_s(scene)
        path = LissajousPath(amp.a_m, amp.b_m, w, self.k, self.theta_rad)
        return LissajousTrajectory(path, {"safety_factor": self.safety_factor})
