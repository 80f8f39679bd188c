"""The hole's placement with the hole moving (issue 23): the directions the rest placement
leaves free, chosen for each design's own table velocities.

With the hole at rest the worst case over the circle of contact locations φ depends on
the elbow angle θ2 only (:mod:`.placement`): θ1 rotates the whole arm about the base axis
and θ4 turns the axisymmetric peg about its own axis (a relabelling of φ). With the hole
*moving* the table's velocities at first contact are fixed in the base frame, so turning
the arm by δ about the base axis changes the impact: the rotated arm meets the velocity v
as the original arm meets R(−δ)v (the whole system rotated back; exact for any law). So,
for one design (its search, hence its velocity set V and contact directions, is fixed —
the search does not depend on the placement), the worst case at every hole position of
the circle r(θ2) is the worst case at the rest placement with V rotated by −δ, and all
rotations are one vectorised evaluation of the exact affine response
(:func:`~pegvib_opt.codesign.impact.impact_over_velocities`, paper's law).

:func:`choose_rotation` scans δ over the positions of that circle inside the table
rectangle (``n_rotations`` steps on both elbow branches at the same position, then two
finer scans about the best, to 1/16 of a step; the scans on at most 40 of the velocities,
spread along the hull) and returns the position that minimises the placement
objective of the *moving-hole* worst case (``"Pn"``: worst Pn; ``"gamma"``;
``"weighted"`` as in :class:`~pegvib_opt.impact.placement.PlacementProblem` with the
co-design's references 0.6 N s and 45°); a position where some reached φ gives an invalid
impact is never chosen over a valid one, and the turned position is kept only when, over
*every* velocity, it beats the given one (so the choice is never worse than δ = 0). The rest placement's θ2 is kept (the moving-hole
optimum over θ2 as well is left to the verification's random placements, which sample
every position, θ2 included). Under a law that is not affine in the hole's velocity
(Stronge's) the same choice is made with the paper's law (a smooth surrogate, as for the
rest placement) and the design is then evaluated under its own law.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..units import DEG
from .definition import CoDesignProblem

__all__ = ["choose_rotation", "rotation_scan"]

_N_ROT = 16
_N_FINE = 9
_N_SCAN_V = 40


def _rot(V: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """R(−δ) V for every δ: (nδ, H, 2)."""
    c, s = np.cos(delta)[:, None], np.sin(delta)[:, None]
    x, y = V[None, :, 0], V[None, :, 1]
    return np.stack([c * x + s * y, -s * x + c * y], axis=-1)


def rotation_scan(problem: CoDesignProblem, alpha_rad: float, q, velocities_m_s,
                  contact_dirs_rad, deltas_rad, *, with_gamma: bool = True) -> dict:
    """The moving-hole worst case at configuration ``q`` turned by every δ of
    ``deltas_rad`` about the base axis: arrays (nδ) ``worst_Pn_Ns``, ``worst_gamma_rad``
    (NaN unless ``with_gamma``) and ``n_invalid`` (reached φ samples with an invalid
    impact), as :func:`~pegvib_opt.codesign.impact.worst_case_impact` computes them from
    the same affine response (paper's law), only the quantities the scan needs."""
    from ..impact.validity import ENERGY_RTOL
    from .impact import _impact_response

    qa = tuple(float(x) for x in np.asarray(q, float).reshape(-1))
    r = _impact_response(problem, float(alpha_rad), qa)
    V = np.asarray(velocities_m_s, float).reshape(-1, 2)
    D = np.asarray(deltas_rad, float).reshape(-1)
    nd, H, n = D.size, V.shape[0], problem.n_phi
    Vr = _rot(V, D).reshape(nd * H, 2)
    vx, vy = Vr[None, :, 0], Vr[None, :, 1]

    def X(k):  # elementwise, not BLAS (a 2-long inner dimension)
        sl = r.slope[k][:n]
        return r.base[k][:n, None] + sl[:, 0:1] * vx + sl[:, 1:2] * vy

    c = problem.cond
    Pn, vn = X("Pn"), X("vn_pre")
    valid = r.static_ok[:n, None] & (vn > 0) & (Pn > 0)
    if not c.allow_energy_gain:
        mup = c.mu if c.mup is None else c.mup
        w = vn + c.mu * X("vt_pre") + mup * X("vtp_pre")
        with np.errstate(invalid="ignore"):
            dK = -Pn * w + 0.5 * r.S[:n, None] * Pn ** 2
        valid &= ~(dK > ENERGY_RTOL * r.K_rest_J[:n, None])
    valid = valid.reshape(n, nd, H)
    if contact_dirs_rad is not None and problem.contact_spread_deg < 180.0:
        side = np.arctan2(r.slope["vt_pre"][:n, 1], r.slope["vt_pre"][:n, 0])
        d = (np.asarray(contact_dirs_rad, float)[None, None, :] - D[None, :, None]
             - side[:, None, None])
        d = np.abs((d + math.pi) % (2 * math.pi) - math.pi)
        pair = d <= problem.contact_spread_deg * DEG + math.pi / n + 1e-12
        reached = pair.any(axis=2)
        bad = reached & (pair & ~valid).any(axis=2)
        ok = pair & valid
    else:
        bad = ~valid.all(axis=2)
        ok = valid
    Pw = np.where(ok, Pn.reshape(n, nd, H), -np.inf).max(axis=(0, 2))
    if with_gamma:
        with np.errstate(invalid="ignore"):
            g = np.arctan2(c.e * vn, X("vt_post")).reshape(n, nd, H)
        gw = np.where(ok, g, -np.inf).max(axis=(0, 2))
    else:
        gw = np.full(nd, np.nan)
    return {"worst_Pn_Ns": Pw, "worst_gamma_rad": gw, "n_invalid": bad.sum(axis=0)}


def _score(scan: dict, objective: str) -> np.ndarray:
    P, g = scan["worst_Pn_Ns"], scan["worst_gamma_rad"]
    if objective == "Pn":
        s = P.copy()
    elif objective == "gamma":
        s = g.copy()
    else:
        s = 0.5 * P / 0.6 + 0.5 * g / (45 * DEG)
    s = np.where(np.isfinite(s), s, np.inf)
    return s + np.where(scan["n_invalid"] > 0, 1e6, 0.0)


def choose_rotation(problem: CoDesignProblem, alpha_rad: float, hole_x_m: float,
                    hole_y_m: float, elbow: int, theta4_rad: float, velocities_m_s,
                    contact_dirs_rad, *, objective: str = "Pn",
                    n_rotations: int = _N_ROT) -> tuple[float, float, int]:
    """The hole position (x, y) and elbow branch on the circle of the given position's
    radius (inside the table rectangle) with the least moving-hole worst case of
    ``objective`` for the velocities ``velocities_m_s`` (see the module docstring). The
    given position is always a candidate (δ = 0), so the choice is never worse than it."""
    from ..impact.placement import inverse_kinematics

    V = np.asarray(velocities_m_s, float).reshape(-1, 2)
    if not problem.moving_hole or V.size == 0 or not np.any(V):
        return float(hole_x_m), float(hole_y_m), int(elbow)
    dirs = None if contact_dirs_rad is None else np.asarray(contact_dirs_rad, float)
    Vs, ds = V, dirs
    if len(V) > _N_SCAN_V:  # the scans on evenly spread velocities, the choice on all
        idx = np.unique(np.linspace(0, len(V) - 1, _N_SCAN_V).round().astype(int))
        Vs, ds = V[idx], None if dirs is None else dirs[idx]
    p = problem if problem.cond.impact_law == "paper" else replace(
        problem, cond=replace(problem.cond, impact_law="paper", mu_prime=None))
    prm = problem.cond.params
    r, psi0 = math.hypot(hole_x_m, hole_y_m), math.atan2(hole_y_m, hole_x_m)
    (x0, x1), (y0, y1) = problem.x_range_m, problem.y_range_m

    def inside(D):
        X, Y = r * np.cos(psi0 + D), r * np.sin(psi0 + D)
        return (X >= x0) & (X <= x1) & (Y >= y0) & (Y <= y1)

    D = np.linspace(-math.pi, math.pi, int(n_rotations), endpoint=False)
    D = np.concatenate([[0.0], D[inside(D) & (D != 0.0)]])
    gam = objective != "Pn"
    qs = {}
    best = (math.inf, 0.0, int(elbow))
    for br in (int(elbow), -int(elbow)):  # the coarse scan on both elbow branches
        t1, t2 = inverse_kinematics(hole_x_m, hole_y_m, prm, branch=br)
        qs[br] = (float(t1), float(t2), problem.d3_m, float(theta4_rad))
        sc = _score(rotation_scan(p, alpha_rad, qs[br], Vs, ds, D, with_gamma=gam),
                    objective)
        i = int(np.argmin(sc))
        if sc[i] < best[0] - 1e-15:
            best = (float(sc[i]), float(D[i]), br)
    s, d_i, br = best
    step = 2 * math.pi / n_rotations
    for _ in range(2):  # two finer scans about the best, on its branch
        F = d_i + np.linspace(-step, step, _N_FINE)
        F = F[inside(F)]
        if F.size and math.isfinite(s):
            sf = _score(rotation_scan(p, alpha_rad, qs[br], Vs, ds, F, with_gamma=gam),
                        objective)
            j = int(np.argmin(sf))
            if sf[j] < s:
                s, d_i = float(sf[j]), float(F[j])
        step /= 4
    # the choice on every velocity: the turned position against the given one
    s_full = _score(rotation_scan(p, alpha_rad, qs[br], V, dirs, np.array([d_i]),
                                  with_gamma=gam), objective)[0]
    s_zero = _score(rotation_scan(p, alpha_rad, qs[int(elbow)], V, dirs, np.zeros(1),
                                  with_gamma=gam), objective)[0]
    best = (s_full, d_i, br) if s_full < s_zero else (s_zero, 0.0, int(elbow))
    _, d, br = best
    if not math.isfinite(best[0]):
        return float(hole_x_m), float(hole_y_m), int(elbow)
    return r * math.cos(psi0 + d), r * math.sin(psi0 + d), br
