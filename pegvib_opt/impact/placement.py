"""Min–max hole placement for the SCARA impact model (IPOPT through ``casadi.nlpsol``).

* :func:`optimise_placement` — choose the hole position ``(x, y)`` in a rectangle of the
  table (within the reachable annulus, inverse kinematics on both elbow branches) and
  ``θ4`` to minimise the *worst case* over the contact location φ: an epigraph variable
  ``s`` with ``f(φ_k) ≤ s`` for ``n_phi`` samples of φ ∈ [0, 2π); multistart.
  :func:`refine_placement` refines it by the exchange method towards the continuous
  worst case; :func:`worst_over_phi` evaluates the worst case over given φ samples and
  :func:`placement_grid` on a dense grid (for maps and to check the NLP).

The worst case over φ does not depend on θ1 (rotational symmetry about the base axis),
and with the contact on the joint-4 axis (``d_x = d_y = 0``) not on θ4 either: then
only the distance of the hole from the base axis matters. The configuration problem
(:mod:`.configuration`) is re-exported here for backward compatibility.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np
import pandas as pd

from .. import _validate as _v
from ..errors import ModelError, ParameterError
from ..units import DEG
from .configuration import (  # noqa: F401  (re-exported)
    _IPOPT,
    ConfigurationBounds,
    ConfigurationOptimum,
    ImpactConditions,
    _eval,
    _objective_check,
    configuration_grid,
    objective_value,
    optimise_configuration,
    pareto_front,
)
from .nominal import D3_NOMINAL_M
from .scara import ScaraParameters, scara_impact_model

__all__ = [
    "ImpactConditions",
    "ConfigurationBounds",
    "ConfigurationOptimum",
    "PlacementProblem",
    "PlacementOptimum",
    "optimise_configuration",
    "pareto_front",
    "configuration_grid",
    "optimise_placement",
    "refine_placement",
    "placement_grid",
    "inverse_kinematics",
    "worst_over_phi",
    "placement_map",
]


# ---------------------------------------------------------------------------- placement
def inverse_kinematics(x_m, y_m, params: ScaraParameters | None = None, *, branch: int = 1):
    """SCARA planar IK for the tool axis at (x, y) in the base frame: (θ1, θ2) with
    ``θ2 = branch · acos((x² + y² − a1² − a2²) / (2 a1 a2))``. Raises ParameterError
    outside the reachable annulus."""
    if branch not in (1, -1):
        raise ParameterError(f"branch must be +1 or -1 (got {branch!r})")
    params = params or ScaraParameters()
    x, y = np.asarray(x_m, float), np.asarray(y_m, float)
    a1, a2 = params.a1_m, params.a2_m
    c = (x * x + y * y - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    if np.any(np.abs(c) > 1):
        raise ParameterError(f"hole position outside the reachable annulus {abs(a1 - a2):g} m <= r <= {a1 + a2:g} m")
    # with α2 = 180° the SCARA's planar position is the usual two-link arm in (θ1, θ2)
    t2 = branch * np.arccos(c)
    t1 = np.arctan2(y, x) - np.arctan2(a2 * np.sin(t2), a1 + a2 * np.cos(t2))
    return t1, t2


@dataclass(frozen=True)
class PlacementProblem:
    """Where to put the hole. ``x_range_m``/``y_range_m``: table rectangle (base frame);
    ``theta2_min_deg``: margin from the stretched/folded arm (|θ2| ∈ [m, 180° − m]);
    ``n_phi``: samples of φ in [0, 2π) for the worst case; ``objective`` "Pn", "gamma" or
    "weighted" (``weight`` on Pn/``Pn_ref_Ns`` + (1 − w) γ/``gamma_ref_rad``)."""

    cond: ImpactConditions = field(default_factory=ImpactConditions)
    x_range_m: tuple[float, float] = (0.2, 0.85)
    y_range_m: tuple[float, float] = (-0.6, 0.6)
    theta2_min_deg: float = 15.0
    n_phi: int = 24
    objective: str = "Pn"
    weight: float = 0.5
    Pn_ref_Ns: float = 1.0
    gamma_ref_rad: float = 1.0

    def __post_init__(self):
        for k in ("x_range_m", "y_range_m"):
            lo, hi = getattr(self, k)
            if not _v.finite(f"{k}[0]", lo) < _v.finite(f"{k}[1]", hi):
                raise ParameterError(f"{k} must be (lo, hi) with lo < hi (got {getattr(self, k)})")
        _v.in_range("theta2_min_deg", self.theta2_min_deg, 0.0, 90.0, lo_open=True, hi_open=True)
        n = _v.positive_int("n_phi", self.n_phi)
        if n < 4:
            raise ParameterError(f"n_phi must be >= 4 (got {n})")
        _objective_check(self.objective, self.weight)
        _v.positive("Pn_ref_Ns", self.Pn_ref_Ns)
        _v.positive("gamma_ref_rad", self.gamma_ref_rad)

    @property
    def phis(self) -> np.ndarray:
        return np.arange(self.n_phi) * 2 * math.pi / self.n_phi

    def combine(self, Pn, gamma):
        """This problem's objective (:func:`~.configuration.objective_value`)."""
        return objective_value(self.objective, Pn, gamma, weight=self.weight, Pn_ref_Ns=self.Pn_ref_Ns,
                               gamma_ref_rad=self.gamma_ref_rad)


@dataclass(frozen=True)
class PlacementOptimum:
    """Best hole placement: position (m), joint angles (rad), elbow branch (+1/−1),
    worst case over φ of the objective, of Pn and of γ, solve times."""

    x_m: float
    y_m: float
    theta1_rad: float
    theta2_rad: float
    theta4_rad: float
    branch: int
    worst_objective: float
    worst_Pn_Ns: float
    worst_gamma_rad: float
    solve_time_s: float
    mean_solve_time_s: float
    n_solves: int
    starts: pd.DataFrame = field(repr=False, compare=False, default=None)
    n_phi_used: int = 0

    def to_dict(self) -> dict:
        return {"x_m": self.x_m, "y_m": self.y_m, "theta1_deg": self.theta1_rad / DEG,
                "theta2_deg": self.theta2_rad / DEG, "theta4_deg": self.theta4_rad / DEG,
                "branch": self.branch, "worst_objective": self.worst_objective,
                "worst_Pn_Ns": self.worst_Pn_Ns, "worst_gamma_deg": self.worst_gamma_rad / DEG,
                "solve_time_s": self.solve_time_s, "mean_solve_time_s": self.mean_solve_time_s,
                "n_solves": self.n_solves, "n_phi_used": self.n_phi_used}


def worst_over_phi(problem: PlacementProblem, t2, t4, phis=None):
    """Worst case over the φ samples (default ``problem.phis``) at arrays of (θ2, θ4)
    in rad: the maxima (objective, Pn in N s, γ in rad); NaN where a sample is invalid."""
    cond = problem.cond
    phis = problem.phis if phis is None else np.asarray(phis, float)
    N, K = t2.size, phis.size
    q = np.column_stack([np.zeros(N), t2, np.full(N, D3_NOMINAL_M), t4])
    qq = np.repeat(q, K, axis=0)
    ph = np.tile(phis, N)
    out = _eval(qq, cond.alpha_rad, ph, cond)
    ok = (out["status"] == 0).reshape(N, K).all(axis=1)
    Pn, g = out["Pn"].reshape(N, K), out["gamma"].reshape(N, K)
    obj = problem.combine(Pn, g)
    with np.errstate(invalid="ignore"):
        res = obj.max(axis=1), Pn.max(axis=1), g.max(axis=1)
    return tuple(np.where(ok, r, np.nan) for r in res)


_worst = worst_over_phi


def placement_grid(problem: PlacementProblem = PlacementProblem(), *, n_xy: int = 41,
                   n_theta4: int = 24) -> pd.DataFrame:
    """Worst case over φ on a grid of hole positions (reachable, within the θ2 margin) ×
    θ4 × both branches. Columns x_m, y_m, branch, theta4_deg, theta1_deg, theta2_deg,
    worst_objective, worst_Pn_Ns, worst_gamma_deg."""
    prm = problem.cond.params
    xs = np.linspace(*problem.x_range_m, _v.positive_int("n_xy", n_xy))
    ys = np.linspace(*problem.y_range_m, n_xy)
    t4s = np.linspace(-math.pi, math.pi, _v.positive_int("n_theta4", n_theta4), endpoint=False)
    X, Y = (a.ravel() for a in np.meshgrid(xs, ys))
    c = (X * X + Y * Y - prm.a1_m ** 2 - prm.a2_m ** 2) / (2 * prm.a1_m * prm.a2_m)
    cmax = math.cos(problem.theta2_min_deg * DEG)
    inside = np.abs(c) <= cmax
    X, Y = X[inside], Y[inside]
    frames = []
    for branch in (1, -1):
        t1, t2 = inverse_kinematics(X, Y, prm, branch=branch)
        T2, T4 = np.repeat(t2, t4s.size), np.tile(t4s, t2.size)
        w, wP, wg = _worst(problem, T2, T4)
        frames.append(pd.DataFrame({
            "x_m": np.repeat(X, t4s.size), "y_m": np.repeat(Y, t4s.size), "branch": branch,
            "theta4_deg": T4 / DEG, "theta1_deg": np.repeat(t1, t4s.size) / DEG, "theta2_deg": T2 / DEG,
            "worst_objective": w, "worst_Pn_Ns": wP, "worst_gamma_deg": wg / DEG}))
    df = pd.concat(frames, ignore_index=True)
    return df[np.isfinite(df.worst_objective)].reset_index(drop=True)


def placement_map(grid: pd.DataFrame, column: str = "worst_objective"):
    """Best achievable worst case (over θ4 and elbow branch) at each hole position of a
    :func:`placement_grid`: (x values, y values, Z) with ``Z[i, j]`` at (x_j, y_i), NaN
    where the position is unreachable or too close to the stretched/folded arm."""
    best = grid.groupby(["x_m", "y_m"])[column].min().reset_index()
    xs, ys = np.unique(grid.x_m), np.unique(grid.y_m)
    Z = np.full((ys.size, xs.size), np.nan)
    ix, iy = np.searchsorted(xs, best.x_m), np.searchsorted(ys, best.y_m)
    Z[iy, ix] = best[column]
    return xs, ys, Z


def _placement_solver(problem: PlacementProblem, branch: int, phis: np.ndarray):
    """IPOPT solver of the epigraph NLP on one elbow branch for the given φ samples."""
    cond, prm = problem.cond, problem.cond.params
    a1, a2 = prm.a1_m, prm.a2_m
    cmax = math.cos(problem.theta2_min_deg * DEG)
    z = ca.SX.sym("z", 4)  # x, y, θ4, s
    X, Y, T4, S = z[0], z[1], z[2], z[3]
    c = (X * X + Y * Y - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    m = scara_impact_model()
    K = phis.size
    t2 = branch * ca.acos(ca.fmin(ca.fmax(c, -1 + 1e-12), 1 - 1e-12))
    t1 = ca.atan2(Y, X) - ca.atan2(a2 * ca.sin(t2), a1 + a2 * ca.cos(t2))
    q = ca.vertcat(t1, t2, D3_NOMINAL_M, T4)
    res = m.function.map(K)(ca.repmat(q, 1, K), ca.repmat(ca.DM(cond.qd), 1, K), cond.alpha_rad,
                            ca.DM(phis).T, cond.dx_m, cond.dy_m, cond.e, cond.mu, cond.mup,
                            ca.repmat(ca.DM(prm.vector()), 1, K))
    out = dict(zip(m.output_names, res, strict=True))
    f = problem.combine(out["Pn"], out["gamma"])
    g = ca.vertcat(c, (f - S).T, out["den"].T)
    lbg = [-cmax] + [-ca.inf] * K + [1e-12] * K
    ubg = [cmax] + [0.0] * K + [ca.inf] * K
    solver = ca.nlpsol("place", "ipopt", {"x": z, "f": S, "g": g}, _IPOPT)
    lbx = [problem.x_range_m[0], problem.y_range_m[0], -2 * math.pi, -ca.inf]
    ubx = [problem.x_range_m[1], problem.y_range_m[1], 2 * math.pi, ca.inf]

    def solve(z0):
        t0 = time.perf_counter()
        r = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        dt = time.perf_counter() - t0
        st = solver.stats()
        zv = np.array(r["x"]).ravel()
        zv[:2] = np.clip(zv[:2], lbx[:2], ubx[:2])  # IPOPT relaxes bounds by ~1e-8
        return zv, bool(st["success"]), st["return_status"], int(st["iter_count"]), dt

    return solve


def _optimum(problem, zv, branch, phis, dt, starts, n_phi_used):
    prm = problem.cond.params
    t1, t2 = inverse_kinematics(zv[0], zv[1], prm, branch=branch)
    t4 = (zv[2] + math.pi) % (2 * math.pi) - math.pi
    w, wP, wg = _worst(problem, np.array([float(t2)]), np.array([t4]), phis)
    return PlacementOptimum(float(zv[0]), float(zv[1]), float(t1), float(t2), t4, int(branch),
                            float(w[0]), float(wP[0]), float(wg[0]), dt, float(starts.solve_time_s.mean()),
                            len(starts), starts, n_phi_used)


def optimise_placement(problem: PlacementProblem = PlacementProblem(), *, n_starts: int = 6,
                       seed: int = 0) -> PlacementOptimum:
    """Min–max placement by IPOPT: variables (x, y, θ4, s), minimise s subject to
    f(x, y, θ4; φ_k) ≤ s for every φ sample, |cos θ2| ≤ cos(θ2_min) (reachable, away from
    singularities) and the table rectangle; θ2 from IK on each elbow branch. ``n_starts``
    seeded random starts per branch; returns the best converged solution (worst case over
    the ``n_phi`` samples; see :func:`refine_placement` for the continuous φ)."""
    n_starts = _v.positive_int("n_starts", n_starts)
    prm = problem.cond.params
    a1, a2 = prm.a1_m, prm.a2_m
    cmax = math.cos(problem.theta2_min_deg * DEG)
    rng = np.random.default_rng(seed)
    rows, best = [], None
    for branch in (1, -1):
        solve = _placement_solver(problem, branch, problem.phis)
        n_done = 0
        while n_done < n_starts:
            x0, y0 = rng.uniform(*problem.x_range_m), rng.uniform(*problem.y_range_m)
            c0 = (x0 * x0 + y0 * y0 - a1 * a1 - a2 * a2) / (2 * a1 * a2)
            if abs(c0) > cmax:
                continue  # start inside the feasible region
            t40 = rng.uniform(-math.pi, math.pi)
            _, t20 = inverse_kinematics(x0, y0, prm, branch=branch)
            w0, _, _ = _worst(problem, np.array([t20]), np.array([t40]))
            if not np.isfinite(w0[0]):
                continue
            zv, ok, status, iters, dt = solve([x0, y0, t40, float(w0[0])])
            n_done += 1
            rows.append({"branch": branch, "x0_m": x0, "y0_m": y0, "theta4_0_deg": t40 / DEG,
                         "x_m": zv[0], "y_m": zv[1], "theta4_deg": zv[2] / DEG, "s": zv[3],
                         "success": ok, "status": status, "iterations": iters, "solve_time_s": dt})
            if ok and (best is None or zv[3] < best[0] - 1e-12):
                best = (zv[3], branch, zv, dt)
    starts = pd.DataFrame(rows)
    if best is None:
        raise ModelError("placement optimisation: IPOPT converged from no start")
    _, branch, zv, dt = best
    return _optimum(problem, zv, branch, problem.phis, dt, starts, problem.n_phi)


def refine_placement(problem: PlacementProblem, optimum: PlacementOptimum, *, n_check: int = 720,
                     max_iter: int = 10, rtol: float = 1e-6) -> PlacementOptimum:
    """Exchange (cutting-plane) refinement of a sampled min–max optimum towards the
    continuous worst case over φ: evaluate the optimum on ``n_check`` values of φ, add
    the worst one to the samples and re-solve from the current optimum on its branch,
    until the dense worst case is within ``rtol`` of the epigraph value. The returned
    worst case is over the dense check plus the samples used."""
    n_check = _v.positive_int("n_check", n_check)
    max_iter = _v.positive_int("max_iter", max_iter)
    dense = np.arange(n_check) * 2 * math.pi / n_check
    phis = problem.phis.copy()
    zv = np.array([optimum.x_m, optimum.y_m, optimum.theta4_rad, optimum.worst_objective])
    branch, rows = optimum.branch, [optimum.starts] if optimum.starts is not None else []
    prm = problem.cond.params
    for _ in range(max_iter):
        _, t2 = inverse_kinematics(zv[0], zv[1], prm, branch=branch)
        q = np.column_stack([[0.0], [float(t2)], [D3_NOMINAL_M], [zv[2]]])
        out = _eval(np.repeat(q, n_check, axis=0), problem.cond.alpha_rad, dense, problem.cond)
        fd = problem.combine(out["Pn"], out["gamma"])
        k = int(np.nanargmax(fd))
        ws, _, _ = _worst(problem, np.array([float(t2)]), np.array([zv[2]]), phis)
        if fd[k] <= ws[0] * (1 + rtol):
            break
        phis = np.append(phis, dense[k])
        solve = _placement_solver(problem, branch, phis)
        zn, ok, status, iters, dt = solve([zv[0], zv[1], zv[2], float(fd[k])])
        rows.append(pd.DataFrame([{"branch": branch, "x0_m": zv[0], "y0_m": zv[1], "theta4_0_deg": zv[2] / DEG,
                                   "x_m": zn[0], "y_m": zn[1], "theta4_deg": zn[2] / DEG, "s": zn[3],
                                   "success": ok, "status": f"refine {phis.size} phi: {status}",
                                   "iterations": iters, "solve_time_s": dt}]))
        if not ok:
            break
        zv = zn
    starts = pd.concat(rows, ignore_index=True)
    return _optimum(problem, zv, branch, np.concatenate([dense, phis]), float(starts.solve_time_s.iloc[-1]),
                    starts, phis.size)


def with_conditions(problem: PlacementProblem, **kw) -> PlacementProblem:
    """A copy of ``problem`` with some :class:`ImpactConditions` fields replaced."""
    return replace(problem, cond=replace(problem.cond, **kw))
