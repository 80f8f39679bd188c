"""Parameter sweeps of the SCARA impact model around a nominal point (paper Section 2.5,
Figs 2.9–2.26): 2-D grids, 1-D lines and random-configuration sensitivities.

A :class:`SweepSetting` holds everything a sweep needs — the nominal point (angles in
degrees, as in the study file), the robot (:class:`ScaraParameters`) and the [lo, hi]
range of every sweepable variable — so each function here is a pure function of its
arguments. Variables (:data:`SWEEP_VARIABLES`): ``e``, ``alpha_deg``, ``mu`` (= μ'),
``speed_m_s`` (ḋ3), ``theta1_deg``, ``theta2_deg``, ``d3_m``, ``theta4_deg``,
``mass_scale_1/2`` (all three parts of link 1/2 scaled), ``length_scale_1/2`` (a1/a2
scaled), ``m3_kg``, ``r3_m``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..errors import ParameterError
from ..units import DEG
from .nominal import D3_NOMINAL_M, NOMINAL_POINT
from .scara import PARAMETER_NAMES, ScaraParameters, scara_impact_model

__all__ = [
    "NOMINAL_POINT",
    "SWEEP_VARIABLES",
    "SweepSetting",
    "nominal_kwargs",
    "sweep_grid",
    "line_sweep",
    "random_configurations",
    "random_sensitivity",
    "grid_matrix",
    "axis_column",
]

SWEEP_VARIABLES = (
    "e", "alpha_deg", "mu", "speed_m_s", "theta1_deg", "theta2_deg", "d3_m", "theta4_deg",
    "mass_scale_1", "mass_scale_2", "length_scale_1", "length_scale_2", "m3_kg", "r3_m",
)
_JOINT = {"speed_m_s": 2, "theta1_deg": 0, "theta2_deg": 1, "d3_m": 2, "theta4_deg": 3}
_RANGE_KEY = {"length_scale_1": "length_scale", "length_scale_2": "length_scale",
              "mass_scale_1": "mass_scale", "mass_scale_2": "mass_scale"}
_AXIS_COLUMN = {"length_scale_1": "a1_m", "length_scale_2": "a2_m", "mass_scale_1": "m1_total_kg",
                "mass_scale_2": "m2_total_kg"}


@dataclass(frozen=True)
class SweepSetting:
    """Nominal point (keys of :data:`NOMINAL_POINT`), robot and variable ranges
    (``{range key: (lo, hi)}``, range keys as in the study file's ``[ranges]``).
    ``allow_energy_gain``: accept points where the paper's friction law adds kinetic
    energy (the sweeps mark them in an ``energy_gain`` column); by default such a point
    is a :class:`~pegvib_opt.errors.ModelError`. ``impact_law``: ``"paper"`` or
    ``"stronge"`` (:mod:`.laws`)."""

    nominal: Mapping[str, Any] = field(default_factory=lambda: dict(NOMINAL_POINT))
    robot: ScaraParameters = field(default_factory=ScaraParameters)
    ranges: Mapping[str, Any] = field(default_factory=dict)
    allow_energy_gain: bool = False
    impact_law: str = "paper"

    def range(self, var: str) -> tuple[float, float]:
        key = _RANGE_KEY.get(var, var)
        if key not in self.ranges:
            raise ParameterError(f"no range given for sweep variable {var!r} (ranges.{key})")
        lo, hi = self.ranges[key]
        return lo, hi

    def with_nominal(self, **over) -> SweepSetting:
        return replace(self, nominal={**self.nominal, **over})

    def with_robot(self, **over) -> SweepSetting:
        return replace(self, robot=self.robot.replace(**over))

    @property
    def mu_prime(self) -> float:
        n = self.nominal
        return n["mu"] if n["mu_prime"] is None else n["mu_prime"]


def nominal_kwargs(nominal: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword arguments of :meth:`ImpactModel.evaluate_batch` (plus ``q``, ``qd``) for
    a nominal point given in the study file's units (degrees)."""
    n = nominal
    q = np.array([n["theta1_deg"] * DEG, n["theta2_deg"] * DEG, n["d3_m"], n["theta4_deg"] * DEG])
    qd = np.array([n["theta1_dot_rad_s"], n["theta2_dot_rad_s"], n["insertion_speed_m_s"], n["theta4_dot_rad_s"]])
    mu = _v.nonnegative("nominal.mu", n["mu"])
    return {"q": q, "qd": qd, "alpha_rad": n["alpha_deg"] * DEG, "phi_rad": n["phi_deg"] * DEG,
            "e": n["e"], "mu": mu, "mu_prime": mu if n["mu_prime"] is None else n["mu_prime"],
            "dx_m": n["dx_m"], "dy_m": n["dy_m"]}


def _param_arrays(base: ScaraParameters, n: int) -> dict[str, np.ndarray]:
    return {k: np.full(n, v) for k, v in zip(PARAMETER_NAMES, base.vector(), strict=True)}


def _apply(var: str, vals: np.ndarray, kw: dict, params: dict, base: ScaraParameters) -> None:
    """Write the values of one swept variable into batch arguments (in place)."""
    N = vals.size
    if var == "alpha_deg":
        kw["alpha_rad"] = vals * DEG
    elif var == "e":
        kw["e"] = vals
    elif var == "mu":
        kw["mu"], kw["mu_prime"] = vals, vals
    elif var in _JOINT:
        key = "qd" if var == "speed_m_s" else "q"
        arr = (np.tile(np.asarray(kw[key], float).reshape(-1, 4)[0], (N, 1)) if np.ndim(kw[key]) == 1
               else kw[key].copy())
        arr[:, _JOINT[var]] = vals * (DEG if var.endswith("_deg") else 1.0)
        kw[key] = arr
    elif var.startswith("mass_scale_"):
        i = var[-1]
        for part in ("1", "2", "3"):
            name = f"m{i}{part}_kg"
            params[name] = vals * getattr(base, name)
    elif var.startswith("length_scale_"):
        name = f"a{var[-1]}_m"
        params[name] = vals * getattr(base, name)
    elif var in ("m3_kg", "r3_m"):
        params[var] = vals
    else:
        raise ParameterError(f"sweep variable must be one of {SWEEP_VARIABLES} (got {var!r})")


def _evaluate(setting: SweepSetting, kw: dict, params: dict, **extra) -> dict[str, np.ndarray]:
    q, qd = kw.pop("q"), kw.pop("qd")
    return scara_impact_model().evaluate_batch(q, qd, params=params, allow_energy_gain=setting.allow_energy_gain,
                                               impact_law=setting.impact_law, **kw, **extra)


def sweep_grid(setting: SweepSetting, xvar: str, yvar: str, n: int) -> pd.DataFrame:
    """The model on an n×n grid of (xvar, yvar) over their ranges around the nominal point.
    Columns: the two variables (plus a1_m / m1_total_kg etc. for scaled links), Pn_Ns,
    gamma_deg, vn_post_m_s, vt_post_m_s, energy_gain (True where the post-impact kinetic
    energy exceeds the pre-impact one; only with ``allow_energy_gain``)."""
    base = setting.robot
    xs = np.linspace(*setting.range(xvar), n)
    ys = np.linspace(*setting.range(yvar), n)
    X, Y = np.meshgrid(xs, ys)
    kw = nominal_kwargs(setting.nominal)
    params = _param_arrays(base, X.size)
    _apply(xvar, X.ravel(), kw, params, base)
    _apply(yvar, Y.ravel(), kw, params, base)
    out = _evaluate(setting, kw, params)
    df = pd.DataFrame({xvar: X.ravel(), yvar: Y.ravel()})
    for v, scale in (("length_scale_1", "a1_m"), ("length_scale_2", "a2_m")):
        if v in df:
            df[scale] = df[v] * getattr(base, scale)
    for v, i in (("mass_scale_1", 1), ("mass_scale_2", 2)):
        if v in df:
            df[f"m{i}_total_kg"] = df[v] * sum(getattr(base, f"m{i}{k}_kg") for k in (1, 2, 3))
    df["Pn_Ns"] = out["Pn"]
    df["gamma_deg"] = out["gamma"] / DEG
    df["vn_post_m_s"] = out["vn_post"]
    df["vt_post_m_s"] = out["vt_post"]
    df["energy_gain"] = out["energy_gain"]
    return df


def line_sweep(setting: SweepSetting, var: str, n: int = 61) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1-D sweep of one variable over its range at the nominal point: (values, Pn in N s,
    γ in degrees)."""
    base = setting.robot
    xs = np.linspace(*setting.range(var), n)
    kw = nominal_kwargs(setting.nominal)
    params = _param_arrays(base, n)
    _apply(var, xs, kw, params, base)
    out = _evaluate(setting, kw, params)
    return xs, out["Pn"], out["gamma"] / DEG


def random_configurations(rng: np.random.Generator, n: int, *, alpha_deg=(10.0, 80.0),
                          e=(0.05, 0.95)) -> dict[str, np.ndarray]:
    """``n`` random configurations: θ2 uniform in ±[10°, 170°] (both elbow branches),
    θ4, φ uniform, α and e uniform in the given ranges; θ1 = 0, d3 nominal. Draws in a
    fixed order (θ2, branch sign, θ4, α, φ, e) so a seed gives the same points."""
    th2 = rng.uniform(10, 170, n) * DEG * rng.choice([-1, 1], n)
    q = np.column_stack([np.zeros(n), th2, np.full(n, D3_NOMINAL_M), rng.uniform(-math.pi, math.pi, n)])
    return {"q": q, "alpha_rad": rng.uniform(*alpha_deg, n) * DEG,
            "phi_rad": rng.uniform(0, 2 * math.pi, n), "e": rng.uniform(*e, n)}


def random_sensitivity(setting: SweepSetting, var: str, rng: np.random.Generator,
                       n_random: int) -> tuple[float, float]:
    """Fraction of ``n_random`` random configurations (:func:`random_configurations`)
    where Pn and γ increase with ``var`` (central difference: ±0.01 for e and μ, ±0.5°
    for α, ±1 % of the nominal value or scale otherwise). Points where either side is
    invalid are left out."""
    base, nom, N = setting.robot, setting.nominal, n_random
    r = random_configurations(rng, N)
    kw0 = {"alpha_rad": r["alpha_rad"], "phi_rad": r["phi_rad"], "e": r["e"],
           "mu": np.full(N, nom["mu"]), "mu_prime": np.full(N, setting.mu_prime),
           "dx_m": nom["dx_m"], "dy_m": nom["dy_m"]}
    qd = np.array([0.0, 0.0, nom["insertion_speed_m_s"], 0.0])
    res = []
    for sgn in (-1, 1):
        kw = dict(kw0)
        kw["q"], kw["qd"] = r["q"].copy(), qd.copy()
        params = _param_arrays(base, N)
        if var == "e":
            kw["e"] = kw0["e"] + sgn * 0.01
        elif var == "alpha_deg":
            kw["alpha_rad"] = kw0["alpha_rad"] + sgn * 0.5 * DEG
        elif var == "mu":
            kw["mu"] = kw0["mu"] + sgn * 0.01 + 0.01
            kw["mu_prime"] = kw0["mu_prime"] + sgn * 0.01 + 0.01
        else:
            _apply(var, np.full(N, 1.0 + 0.01 * sgn) if "scale" in var else
                   np.full(N, getattr(base, var) * (1 + 0.01 * sgn)), kw, params, base)
        res.append(_evaluate(setting, kw, params, on_invalid="mask"))
    ok = (res[0]["status"] == 0) & (res[1]["status"] == 0)
    dP = res[1]["Pn"][ok] - res[0]["Pn"][ok]
    dg = res[1]["gamma"][ok] - res[0]["gamma"][ok]
    return float(np.mean(dP > 0)), float(np.mean(dg > 0))


def axis_column(var: str) -> str:
    """Column of a sweep table that holds the physical axis of ``var`` (a1_m for
    length_scale_1, …; the variable itself otherwise)."""
    return _AXIS_COLUMN.get(var, var)


def grid_matrix(df: pd.DataFrame, xvar: str, yvar: str, col: str):
    """(x values, y values, Z) with ``Z[i, j]`` the value of ``col`` at (x_j, y_i)."""
    xs, ys = np.unique(df[xvar]), np.unique(df[yvar])
    return xs, ys, df.sort_values([yvar, xvar])[col].to_numpy().reshape(ys.size, xs.size)
