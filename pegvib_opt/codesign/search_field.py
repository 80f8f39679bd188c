"""The search of one design: the exact first-hit field over U, its statistics and
guaranteed upper bracket, and the table's velocities at first contact reduced for the
impact's worst case; re-exported by :mod:`.problem`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..paths.trajectories import LissajousPath
from ..search.coverage import (
    EngagementTimeStats,
    _check_inputs,
    _corner_times,
    _first_hit,
    _grid,
    _quantile_time,
    summarise_engagement_times,
)
from ..search.vibration import amplitudes
from .definition import STATISTICS, CoDesignProblem

__all__ = ["SearchOutcome", "search_outcome", "search_statistics"]


def search_statistics(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                      omega_rad_s: float, k: float, theta_rad: float) -> EngagementTimeStats:
    """Engagement-time statistics of a hole offset uniform over U for one chamfer and
    path, from the exact first-hit field (cell side Tx / ``resolution_div``)."""
    return search_outcome(problem, alpha_rad, chamfer_width_m, omega_rad_s, k, theta_rad).stats


@dataclass(frozen=True)
class SearchOutcome:
    """The search of one design. ``stats``: the statistics at the cell centres (the
    estimate, with the worst-case bracket); ``upper_s``: the guaranteed upper bracket of
    the problem's statistic over the continuous U — the same statistic of the field of
    the box shrunk by half a cell, which is hit at a cell centre only once every point of
    that cell is engaged, so for every offset x of a cell F(x) ≤ F_up(cell) and the
    ceil(qN)-th smallest F_up bounds the q-quantile of F over U from above;
    ``fraction_engaged_upper`` the share of cells with F_up ≤ t_max.

    The velocity distribution of the impact (see :func:`worst_case_impact`): every cell
    engaged by t_max (offsets uniform over U) contributes one first contact, at its
    first-hit time t_c. The peg's offset from the hole's axis is then d = P(t_c) − o_c (P
    the path, o_c the cell; the box is centred on o_c) and moves with P'(t_c); the peg is
    held laterally, so the hole (the table) moves at v_h = −P'(t_c) (m/s, base-frame x, y;
    the table's axes are taken parallel to the robot base's; 0 for the offsets engaged at
    t = 0, where the search has not started the table yet). The peg's rim meets the
    chamfer on the side d points to (direction ``contact_dirs_rad`` = atan2(d_y, d_x)),
    where the chamfer recedes (v_h · d ≥ 0: the box catches the peg). The distribution is
    reduced exactly for the worst case: the cells are grouped by contact direction in
    ``n_phi`` bins and only the vertices of each bin's convex hull of velocities are kept
    (Pn, v_n, the energy test are affine in v_h and γ quasi-linear, so their maxima over
    a bin are at those vertices). ``hole_speed_max_m_s`` the largest speed, ``n_contacts``
    the number of engaged cells. With ``moving_hole = False`` one velocity, zero, and no
    directions (the impact at rest, as before issue 23)."""

    stats: EngagementTimeStats
    upper_s: float
    fraction_engaged_upper: float
    hole_velocities_m_s: np.ndarray = field(repr=False)
    hole_speed_max_m_s: float
    n_contacts: int
    contact_dirs_rad: np.ndarray | None = field(default=None, repr=False)


def _upper_statistic(fu: np.ndarray, statistic: str) -> float:
    flat = fu.ravel()
    if statistic == "mean":
        return float(flat.mean()) if np.isfinite(flat).all() else math.inf
    if statistic == "worst":
        return float(flat.max())
    return _quantile_time(flat, STATISTICS[statistic])


def _hull_vertices(V: np.ndarray) -> np.ndarray:  # noqa: N803
    """The vertices of the convex hull of the points ``V`` (N×2); for a degenerate set
    (fewer than 3 points, collinear) the points extreme in x, y, x ± y (which contain the
    extremes of any linear function on a segment)."""
    from scipy.spatial import ConvexHull, QhullError

    if len(V) == 0:
        return V
    if len(V) > 64:  # Akl-Toussaint: drop the points inside the octagon of 8 extremes
        x, y = V[:, 0], V[:, 1]
        c = math.sqrt(0.5)
        ext = V[np.unique([int(np.argmax(p)) for p in (x, -x, y, -y, c * (x + y), c * (x - y),
                                                       c * (y - x), -c * (x + y))])]
        if len(ext) >= 3:
            try:
                eq = ConvexHull(ext).equations  # a·x + b ≤ 0 inside
                tol = -1e-12 * (1.0 + float(np.abs(ext).max()))
                inside = np.ones(len(V), bool)
                for a0, a1, b0 in eq:  # elementwise, not BLAS (tiny inner dimension)
                    inside &= a0 * x + a1 * y + b0 < tol
                V = V[~inside]
            except QhullError:
                pass
    try:
        if len(V) >= 3:
            return V[ConvexHull(V).vertices]
    except QhullError:
        pass
    idx = {int(np.argmin(c)) for c in (V[:, 0], V[:, 1], V.sum(1), V[:, 0] - V[:, 1])}
    idx |= {int(np.argmax(c)) for c in (V[:, 0], V[:, 1], V.sum(1), V[:, 0] - V[:, 1])}
    return V[sorted(idx)]


def search_outcome(problem: CoDesignProblem, alpha_rad: float, chamfer_width_m: float,
                   omega_rad_s: float, k: float, theta_rad: float) -> SearchOutcome:
    """The search of one design (:class:`SearchOutcome`): the first-hit field, its
    statistics and guaranteed upper bracket, and the table's velocity at first contact."""
    ph = problem.peg_hole(alpha_rad, chamfer_width_m)
    tol = ph.tolerance_box()
    amp = amplitudes(problem.uncertainty, tol, safety_factor=problem.safety_factor)
    path = LissajousPath(amp.a_m, amp.b_m, omega_rad_s, k, theta_rad)
    t_max, res = _check_inputs(path, tol, problem.uncertainty, problem.t_max_s,
                               tol.tx_m / problem.resolution_div)
    grid = _grid(problem.uncertainty, res)
    f = _first_hit(path, tol, grid, t_max)
    fu = _first_hit(path, tol, grid, t_max, (-grid.hx / 2.0, -grid.hy / 2.0))
    stats = summarise_engagement_times(f, t_max_s=t_max, f_upper=fu,
                                       f_corners=_corner_times(path, tol, problem.uncertainty,
                                                               grid, t_max))
    fin = np.isfinite(f)
    t = f[fin]
    upper = _upper_statistic(fu, problem.statistic)
    frac = float(np.isfinite(fu).mean())
    if not problem.moving_hole:
        return SearchOutcome(stats, upper, frac, np.zeros((1, 2)), 0.0, int(t.size), None)
    vx, vy = path.velocity(t)
    V = -np.column_stack([vx, vy])
    V[t == 0.0] = 0.0  # engaged where the search starts: the table is still at rest
    if problem.contact_spread_deg >= 180.0:  # independent pairing: one hull
        V, beta = _hull_vertices(V), None
    else:
        ox, oy = np.meshgrid(grid.xs, grid.ys, indexing="ij")
        px, py = path.position(t)
        V, beta = _reduce_contacts(V, np.arctan2(py - oy[fin], px - ox[fin]), problem.n_phi)
    speed = float(np.hypot(V[:, 0], V[:, 1]).max()) if len(V) else 0.0
    return SearchOutcome(stats, upper, frac, V, speed, int(t.size), beta)


def _reduce_contacts(V: np.ndarray, beta: np.ndarray, n_bins: int):
    """Per contact-direction bin (``n_bins`` equal bins of [−π, π)), the vertices of the
    convex hull of its velocities; every kept point gets its bin's centre direction."""
    if len(V) == 0:
        return V, beta
    width = 2 * math.pi / n_bins
    b = np.floor((beta + math.pi) / width).astype(int) % n_bins
    order = np.argsort(b, kind="stable")
    b, V = b[order], V[order]
    cuts = np.flatnonzero(np.diff(b)) + 1
    outV, outB = [], []
    for part, bb in zip(np.split(V, cuts), np.split(b, cuts), strict=True):
        h = _hull_vertices(part)
        outV.append(h)
        outB.append(np.full(len(h), -math.pi + (bb[0] + 0.5) * width))
    return np.concatenate(outV), np.concatenate(outB)
