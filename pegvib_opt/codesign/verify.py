"""Verification of a co-design front by an independent search of the same space (issue 23).

The verification evaluates, with the same :func:`~pegvib_opt.codesign.space.evaluate_point`
as the solvers, three samples of the design space:

* a reduced dense grid: every α of the lattice × ``grid_width_levels`` widths spread
  over the widths whose height fits (w_lo … min(w_hi, h_max / tan α)) × the k values
  ``grid_k`` × θ = the ``grid_theta_deg`` values × the ω fractions ``grid_u``
  (u = 0: the robot minimum, 1: the upper limit), with the IPOPT placement of that α;
* ``n_sobol`` scrambled-Sobol points of (α lattice, width fraction, k, θ, u), with the
  IPOPT placement of their α;
* ``n_random_placement`` Sobol points of (α continuous, width fraction, k, θ, u) with a
  random placement (x, y uniform in the table rectangle, elbow ±1, θ4 uniform in
  [−180°, 180°)) — so the placement and α off the lattice are checked too.

:func:`dominance_table` reports, for every front point f, the verification designs that
dominate it (no worse in every objective, better in one) and the largest *margin* among
them, max_i (f_i − g_i)/f_i, the relative gain in the objective it improves most; the
target is no margin above 0.5 %. :func:`hypervolumes` compares the hypervolume of the
front with that of the verification's own non-dominated set (objectives scaled to [0, 1]
by the union's ideal and nadir points, reference point 1.1 in every objective).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..errors import ParameterError
from ..units import DEG
from .pareto import front_of, pareto_mask
from .problem import CoDesignProblem
from .space import PlacementPoint

__all__ = ["VerifySettings", "RandomPlacement", "verification_points", "evaluate_points",
           "dominance_table", "hypervolumes"]


@dataclass(frozen=True)
class VerifySettings:
    """Sizes of the verification samples (see the module docstring) and the margin target."""

    grid_width_levels: int = 3
    grid_k: tuple[float, ...] = (0.8, 1.15, 1.45)
    grid_theta_deg: tuple[float, ...] = (0.0,)
    grid_u: tuple[float, ...] = (0.0, 0.5, 1.0)
    n_sobol: int = 512
    n_random_placement: int = 256
    seed: int = 1
    margin_target: float = 0.005

    def __post_init__(self):
        _v.positive_int("grid_width_levels", self.grid_width_levels)
        for name in ("n_sobol", "n_random_placement"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
                raise ParameterError(f"{name} must be an integer >= 0 (got {v!r})")
        for name in ("grid_k", "grid_theta_deg", "grid_u"):
            object.__setattr__(self, name, tuple(float(_v.finite(name, x))
                                                 for x in getattr(self, name)))
        if any(not 0.0 <= u <= 1.0 for u in self.grid_u):
            raise ParameterError(f"grid_u must lie in [0, 1] (got {self.grid_u})")
        _v.in_range("margin_target", self.margin_target, 0.0, 1.0)


RandomPlacement = PlacementPoint
"""A placement drawn by the verification."""


def _width_of(problem, alpha_deg, s):
    wl, wh = (w * 1e3 for w in problem.chamfer_width_range_m)
    wh = min(wh, problem.chamfer_height_max_m * 1e3 / math.tan(alpha_deg * DEG))
    return wl + s * max(wh - wl, 0.0)


def verification_points(problem: CoDesignProblem, alphas_deg, settings: VerifySettings
                        ) -> list[dict]:
    """The points of the three samples (dicts: source, alpha_deg, chamfer_width_mm, k,
    theta_deg, u and, for random placements, the placement)."""
    from scipy.stats import qmc

    alphas = np.asarray(sorted(alphas_deg), float)
    kl, kh = problem.k_range
    tl, th = (t / DEG for t in problem.theta_range_rad)
    pts = []
    for a in alphas:
        for s in np.linspace(0.0, 1.0, settings.grid_width_levels):
            for k in settings.grid_k:
                for t in settings.grid_theta_deg:
                    for u in settings.grid_u:
                        if kl <= k <= kh and tl <= t <= th:
                            pts.append({"source": "grid", "alpha_deg": float(a),
                                        "chamfer_width_mm": _width_of(problem, a, s), "k": k,
                                        "theta_deg": t, "u": u})
    if settings.n_sobol:
        X = qmc.Sobol(5, seed=settings.seed).random(settings.n_sobol)
        for x in X:
            a = float(alphas[min(int(x[0] * len(alphas)), len(alphas) - 1)])
            pts.append({"source": "sobol", "alpha_deg": a,
                        "chamfer_width_mm": _width_of(problem, a, x[1]),
                        "k": kl + x[2] * (kh - kl), "theta_deg": tl + x[3] * (th - tl),
                        "u": float(x[4])})
    if settings.n_random_placement:
        X = qmc.Sobol(9, seed=settings.seed + 1).random(settings.n_random_placement)
        al, ah = (a / DEG for a in problem.alpha_range_rad)
        (xl, xh), (yl, yh) = problem.x_range_m, problem.y_range_m
        for x in X:
            a = al + x[0] * (ah - al)
            pts.append({"source": "random placement", "alpha_deg": float(a),
                        "chamfer_width_mm": _width_of(problem, a, x[1]),
                        "k": kl + x[2] * (kh - kl), "theta_deg": tl + x[3] * (th - tl),
                        "u": float(x[4]),
                        "placement": RandomPlacement(xl + x[5] * (xh - xl), yl + x[6] * (yh - yl),
                                                     1 if x[7] < 0.5 else -1,
                                                     (x[8] * 2 - 1) * math.pi)})
    return pts


def _evaluate_chunk(problem: CoDesignProblem, placements, pts) -> list[dict]:
    """Rows of a chunk of points (pure, for joblib and the cache)."""
    from .space import evaluate_point, point_row

    rows = []
    for p in pts:
        pl = p.get("placement") or placements.get(round(p["alpha_deg"], 9))
        extra = {"source": p["source"]}
        try:
            r = evaluate_point(problem, pl, alpha_deg=p["alpha_deg"],
                               chamfer_width_mm=p["chamfer_width_mm"], k=p["k"],
                               theta_deg=p["theta_deg"], u=p["u"])
        except ParameterError as e:  # e.g. a random placement out of reach
            rows.append({"stage": "verification", "feasible": False, "violations": str(e),
                         **extra})
            continue
        rows.append(point_row(problem, r, "verification", **extra))
    return rows


def evaluate_points(problem: CoDesignProblem, placements, pts, *, n_jobs: int = 1,
                    memory=None, chunk: int = 64) -> pd.DataFrame:
    """Every verification point evaluated (chunks through joblib, each cached)."""
    from joblib import Parallel, delayed

    fn = memory.cache(_evaluate_chunk) if memory is not None else _evaluate_chunk
    need = {round(p["alpha_deg"], 9) for p in pts if "placement" not in p}
    sub = {a: placements.get(a) for a in need}
    out = Parallel(n_jobs=n_jobs)(delayed(fn)(problem, sub, pts[i:i + chunk])
                                  for i in range(0, len(pts), chunk))
    df = pd.DataFrame([r for part in out for r in part])
    df["feasible"] = df["feasible"].fillna(False).astype(bool)
    return df


_DESIGN_COLS = ("alpha_deg", "chamfer_width_mm", "omega_rad_s", "k", "theta_deg", "hole_x_m",
                "hole_y_m", "elbow", "theta4_deg")


def dominance_table(front: pd.DataFrame, verif: pd.DataFrame, columns, *,
                    margin_target: float = 0.005) -> pd.DataFrame:
    """One row per front point: its design and objectives, how many feasible
    verification designs dominate it, the largest margin among them and that design
    (``best_*``), whether the margin exceeds ``margin_target``, and the ε-indicator
    ``eps_rel`` = min over the designs of max_i (g_i − f_i)/f_i (negative: a design
    better in every objective by at least −eps_rel)."""
    cols = list(columns)
    feas = verif[verif["feasible"]] if len(verif) else verif
    G = feas[cols].to_numpy(float) if len(feas) else np.zeros((0, len(cols)))
    ok = np.all(np.isfinite(G), axis=1)
    feas, G = feas[ok], G[ok]
    rows = []
    for i, (_, fr) in enumerate(front.iterrows()):
        f = fr[cols].to_numpy(float)
        r = {"front_index": i, **{c: fr[c] for c in _DESIGN_COLS if c in fr},
             **{c: f[n] for n, c in enumerate(cols)}}
        if len(G):
            dom = np.all(G <= f, axis=1) & np.any(G < f, axis=1)
            rel = (f - G) / np.abs(f)
            r["eps_rel"] = float((-rel).max(axis=1).min())
            r["n_dominating"] = int(dom.sum())
            if dom.any():
                gain = np.where(dom, rel.max(axis=1), -np.inf)
                j = int(np.argmax(gain))
                r["margin_rel"] = float(gain[j])
                b = feas.iloc[j]
                r.update({f"best_{c}": b[c] for c in ("source",) + _DESIGN_COLS if c in b})
                r.update({f"best_{c}": G[j, n] for n, c in enumerate(cols)})
            else:
                r["margin_rel"] = 0.0
        else:
            r.update(eps_rel=math.nan, n_dominating=0, margin_rel=0.0)
        r["margin_target"] = margin_target
        r["beyond_target"] = bool(r["margin_rel"] > margin_target)
        rows.append(r)
    return pd.DataFrame(rows)


def hypervolumes(front: pd.DataFrame, verif: pd.DataFrame, columns) -> dict:
    """Hypervolume of the front, of the verification's non-dominated set and of their
    union (scaled objectives, reference 1.1; see the module docstring)."""
    from optuna._hypervolume import compute_hypervolume

    cols = list(columns)
    vf = front_of(verif, cols) if len(verif) else verif
    F = front[cols].to_numpy(float) if len(front) else np.zeros((0, 3))
    V = vf[cols].to_numpy(float) if len(vf) else np.zeros((0, 3))
    both = np.vstack([F, V])
    if both.size == 0:
        return {"hv_front": math.nan, "hv_verification": math.nan, "hv_union": math.nan,
                "n_front": 0, "n_verification_front": 0}
    lo, hi = both.min(axis=0), both.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    ref = np.full(len(cols), 1.1)

    def hv(X):
        if len(X) == 0:
            return 0.0
        Z = (X - lo) / span
        Z = Z[pareto_mask(Z)]
        return float(compute_hypervolume(Z, ref))

    return {"hv_front": hv(F), "hv_verification": hv(V), "hv_union": hv(both),
            "n_front": len(F), "n_verification_front": len(V)}
