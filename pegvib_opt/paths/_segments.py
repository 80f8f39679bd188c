"""Time-parameterisation of a polyline of straight moves under speed, acceleration and
jerk limits with ruckig (private).

Each straight move P_i → P_{i+1} is a one-degree-of-freedom, rest-to-rest,
time-optimal, jerk-limited trajectory of the arc length s along the unit vector
u_i (ruckig's offline solution). The direction is constant along a move, so the
planar speed, acceleration and jerk are |ṡ|, |s̈| and |s⃛| and the lateral
(magnitude) limits are met exactly. Stopping at every vertex is what makes any
corner respect the acceleration limit; at the speeds the capture physics allows
(≈ 24 mm/s at t_d = 0.19 s) a stop costs about v/a + a/j (≈ 0.05 s).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..errors import ParameterError
from .base import TabulatedPath, check_budget

#: Nodes closer than this (s) are merged (see :func:`_move`).
_MIN_NODE_GAP_S = 1e-9


@lru_cache(maxsize=256)
def _move(length_m: float, v_max: float, a_max: float, j_max: float, dt_node: float):
    """Sampled rest-to-rest move of ``length_m``: (t, s, v, a, j) node arrays."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    otg = Ruckig(1)
    inp = InputParameter(1)
    inp.current_position = [0.0]
    inp.current_velocity = [0.0]
    inp.current_acceleration = [0.0]
    inp.target_position = [length_m]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_velocity = [v_max]
    inp.max_acceleration = [a_max]
    inp.max_jerk = [j_max]
    traj = Trajectory(1)
    res = otg.calculate(inp, traj)
    if res not in (Result.Working, Result.Finished):
        raise ParameterError(f"ruckig could not time a {length_m:g} m move ({res})")
    dur = float(traj.duration)
    n = max(3, int(math.ceil(dur / dt_node)) + 1)
    # nodes: a uniform grid plus the section boundaries (where a or j switch)
    bounds = [0.0]
    for prof in traj.profiles[0]:
        acc = np.cumsum(prof.t)
        bounds.extend(float(x) for x in acc)
    t = np.unique(np.clip(np.concatenate((np.linspace(0.0, dur, n), bounds)), 0.0, dur))
    # a section boundary within 1e-9 s of a grid node (or of another boundary) is the
    # same node: two nodes that close collapse to one time once the move is offset by
    # the path's clock, which made ~3 % of random designs fail ("t_s must be a strictly
    # increasing array"); the end node is kept
    keep = np.append(np.diff(t) > _MIN_NODE_GAP_S, True)
    keep[0] = True
    t = t[keep]
    if t.size >= 2 and t[-1] - t[-2] <= _MIN_NODE_GAP_S:
        t = np.delete(t, -2)
    s = np.empty(t.size)
    v = np.empty(t.size)
    a = np.empty(t.size)
    for i, ti in enumerate(t):
        p_, v_, a_ = traj.at_time(float(ti))
        s[i], v[i], a[i] = p_[0], v_[0], a_[0]
    s[-1], v[-1], a[-1] = length_m, 0.0, 0.0
    j = np.zeros(t.size)
    if t.size > 2:
        dj = np.diff(a) / np.diff(t)
        j[:-1] = dj  # jerk on each node's following interval (piecewise constant)
    for arr in (t, s, v, a, j):
        arr.setflags(write=False)
    return t, s, v, a, j


def polyline_path(family: str, params: dict, points: np.ndarray, limits, *,
                  speed_m_s: float, dt_node_s: float = 1e-3) -> TabulatedPath:
    """A :class:`TabulatedPath` through ``points`` (n, 2) in m, at rest at every vertex,
    each move time-optimal under ``speed_m_s`` (≤ the limits' design speed),
    ``limits.max_accel_m_s2`` and ``limits.max_jerk_m_s3`` (ruckig)."""
    pts = np.asarray(points, float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
        raise ParameterError("points must be an (n, 2) array with n >= 2")
    j_max = math.inf if limits.max_jerk_m_s3 is None else float(limits.max_jerk_m_s3)
    a_max = float(limits.max_accel_m_s2)
    ts, xs, ys, vxs, vys, axs, ays, jxs, jys = ([] for _ in range(9))
    t_off = 0.0
    n_nodes = 0
    d = np.diff(pts, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    keep = lengths > 1e-12
    if not keep.any():
        raise ParameterError("points must contain at least two distinct positions")
    for (p0, dv, L) in zip(pts[:-1][keep], d[keep], lengths[keep], strict=True):
        u = dv / L
        t, s, v, a, j = _move(round(float(L), 12), float(speed_m_s), a_max, j_max, dt_node_s)
        first = 0 if not ts else 1  # drop the duplicate rest node at a vertex
        n_nodes += t.size - first
        check_budget(n_nodes, "the path's node table")
        ts.append(t[first:] + t_off)
        xs.append(p0[0] + s[first:] * u[0])
        ys.append(p0[1] + s[first:] * u[1])
        vxs.append(v[first:] * u[0])
        vys.append(v[first:] * u[1])
        axs.append(a[first:] * u[0])
        ays.append(a[first:] * u[1])
        jxs.append(j[first:] * u[0])
        jys.append(j[first:] * u[1])
        t_off += float(t[-1])
    cat = np.concatenate
    tt = cat(ts)
    bad = np.diff(tt) <= _MIN_NODE_GAP_S * 0.5  # offset rounding; never expected
    if bad.any():
        raise ParameterError(f"the {family} path's moves are too short to be timed "
                             f"(two nodes {np.diff(tt)[bad][0]:.3g} s apart)")
    return TabulatedPath(family, params, tt, cat(xs), cat(ys), cat(vxs), cat(vys),
                         cat(axs), cat(ays), jerk=(cat(jxs), cat(jys)),
                         accel_bound_m_s2=a_max)
